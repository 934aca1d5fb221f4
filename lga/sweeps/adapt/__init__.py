"""Error-targeted sweeps: place runs where they shrink the CI of a critical value most.

A sweep file with an ``adapt:`` block names a target instead of a grid along one axis (usually
``density``): the half-width of the 95 % confidence interval of the critical value ``rho_c`` of
``P(jam | x) = 1 / (1 + exp(-(x - rho_c) / w))``. Every combination of the sweep's other axes is
a *slice*, adapted on its own:

1. round 0 runs a coarse *backbone* (``backbone: {step, seeds}``) over ``range``;
2. after each round the slice's runs are fitted (:func:`~lga.sweeps.adapt.fit.profile_ci`); a slice stops when its
   interval's half-width is at most ``halfwidth`` in ``confirm`` successive rounds (default 1),
   or when it has ``max_runs`` runs;
3. an open slice gets new runs, placed by :func:`~lga.sweeps.adapt.fit.draws`: draws of ``(rho_c, w)`` from the
   posterior on a grid (flat in ``rho_c``, flat in ``log w``), each run at ``rho_c + w * u``
   with ``u`` uniform in [-1, 1], rounded to ``resolution``. Round 1 (the pilot) has ``batch``
   runs; every later round has the runs the Fisher information predicts are needed to reach
   the target (:func:`~lga.sweeps.adapt.fit.runs_to_target`; a fraction of them while the interval is still more
   than twice the target, and at most as many again as the slice has), at least ``batch``.

The interval is the profile-likelihood interval of ``rho_c`` (the likelihood of a sequential
design is that of a fixed design with the same runs, so it stays valid when the design depends
on the data; a bootstrap within densities assumes the densities were fixed in advance). Every
random choice comes from ``numpy.random.SeedSequence`` keyed by the master seed, the slice's
parameters and the slice's round, and every new run gets the next replicate number of its slice,
so the rounds are a pure function of the data and the master seed.

The workflow (``workflow/rules/adapt.smk``) runs a sweep's rounds in one job
(``lga adapt drive``, :func:`lga.sweeps.adapt.driver.drive`), with a journal of the rounds for
recovery and continuation. :func:`lga.sweeps.adapt.fit.simulate_slice` runs the same placement
and stopping logic against a synthetic logistic truth (coverage study, benchmark).

The modules: :mod:`~lga.sweeps.adapt.fit` (the statistics: the interval, the placement of new
runs, the stopping rule), :mod:`~lga.sweeps.adapt.plan` (a round's plan: every slice's fits,
state and runs, split into tasks; the tables' rows) and :mod:`~lga.sweeps.adapt.driver` (running
the rounds with their journal, the tables, ``lga adapt drive``). The block's keys and checks are
:mod:`lga.sweeps.design`.
"""
