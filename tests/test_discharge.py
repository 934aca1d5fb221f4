"""Tests for lga.analysis.discharge: steady-discharge window, discharge rate, Beverloo fit.

Synthetic traces and rates with known answers and fixed seeds, so every test is deterministic.
Each stochastic tolerance is derived from the sampling error of the quantity checked (stated
next to it).
"""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import optimize, stats

from lga.analysis.discharge import (
    BeverlooFit,
    BeverlooResult,
    DischargeRate,
    Param,
    Plateau,
    discharge_rate,
    fit_beverloo,
    plateau_window,
)

T = 2000
RAMP, DECAY, TAU, Q = 200, 1400, 150.0, 2.0


def rate_profile(T=T):
    """Expected outflow per step: linear ramp to Q over RAMP steps, plateau, decay after DECAY."""
    t = np.arange(T)
    return np.where(t < RAMP, Q * t / RAMP, np.where(t < DECAY, Q, Q * np.exp(-(t - DECAY) / TAU)))


def expected_window(lam, w, tol):
    """Window the rule gives on the noise-free profile, computed independently of the module.

    Centred running mean of length w (centre i + (w - 1) // 2), then the steps where it is within
    tol of the plateau level Q: from the ramp's crossing of (1 - tol) Q to the decay's.
    """
    q = np.convolve(lam, np.ones(w) / w, mode="valid")
    centre = np.arange(q.size) + (w - 1) // 2
    inside = centre[np.abs(q - Q) <= tol * Q]
    return int(inside[0]), int(inside[-1]) + 1


def test_plateau_window_ramp_plateau_decay():
    # 40 Poisson runs; running mean of 40 steps: noise s.d. of q = sqrt(Q / (40 * 40)) = 0.035,
    # 1.8 % of Q, so the +-10 % band is ~5.7 s.d. wide either way and no noise excursion breaks
    # the plateau. Near the ends q changes by Q / 200 = 0.010 (ramp) and ~0.012 (decay) per step:
    # noise moves the crossings by ~3 s.d. / slope < 11 steps; 12 is allowed. Mapping the smoothed
    # values to their first step instead of the central one would shift both ends by 19 steps.
    lam = rate_profile()
    x = np.random.default_rng(1).poisson(lam, size=(40, T))
    win = plateau_window(x, tol=0.1)
    assert isinstance(win, Plateau) and win.status == "ok"
    assert win.smooth == T // 50 == 40
    start, stop = expected_window(lam, 40, 0.1)
    assert abs(win.start - start) <= 12 and abs(win.stop - stop) <= 12
    assert win.n_steps == win.stop - win.start
    assert win.level == pytest.approx(x[:, win.start : win.stop].mean())
    # the window lies in the steady part up to the band: transients leave it within ~tol
    assert RAMP - 0.1 * RAMP - 20 <= win.start and win.stop <= DECAY + TAU * math.log(1 / 0.9) + 20


def test_plateau_window_tolerance_moves_the_ends():
    # a tighter band cuts deeper into ramp and decay (same noise-free rule, 400 runs so that the
    # 4 % band is still > 5 s.d. of q); the ends follow the independent computation
    lam = rate_profile()
    x = np.random.default_rng(2).poisson(lam, size=(400, T))
    wide, tight = plateau_window(x, tol=0.1), plateau_window(x, tol=0.04)
    assert tight.start > wide.start and tight.stop < wide.stop
    start, stop = expected_window(lam, 40, 0.04)
    assert abs(tight.start - start) <= 8 and abs(tight.stop - stop) <= 8


def test_plateau_window_ignores_empty_tail_and_flat_traces():
    # a hopper that empties after 600 steps and then shows zeros for 1400: zeros never form a
    # plateau (the band needs positive outflow)
    rng = np.random.default_rng(3)
    lam = np.concatenate([np.full(600, 1.5), np.zeros(1400)])
    win = plateau_window(rng.poisson(lam, size=(30, 2000)), smooth=20)
    assert win.status == "ok" and win.stop <= 600 + 10 and win.start <= 10
    # a constant trace: every smoothed value is in the band, so all central steps
    w = plateau_window(np.full((2, 500), 3.0), smooth=10)
    assert (w.start, w.stop, w.level) == (4, 4 + 491, 3.0)


def test_plateau_window_degenerate():
    w = plateau_window(np.zeros((3, 300)))
    assert w.status == "no-flow" and (w.start, w.stop, w.level) == (0, 300, 0.0)
    w = plateau_window(np.ones(15), smooth=10)
    assert w.status == "too-short" and (w.start, w.stop) == (0, 15)
    for bad in ({"tol": 0.0}, {"tol": 1.0}, {"smooth": 0}, {"smooth": 2.5}):
        with pytest.raises(ValueError):
            plateau_window(np.ones(100), **bad)
    with pytest.raises(ValueError, match=">= 0"):
        plateau_window(-np.ones(100))
    with pytest.raises(ValueError, match="NaN"):
        plateau_window([1.0, np.nan, 1.0])


def test_discharge_rate_over_plateau():
    # 20 runs; each run's rate over ~1200 plateau steps has s.d. sqrt(2 / 1200) = 0.041, the mean
    # of 20 runs 0.009. The estimand is the mean expected outflow over the detected window (which
    # contains a few steps of transient, ~0.3 % low): within 4 s.e. of it, and the bootstrap
    # interval's width is 2 z s.e. to within 30 % (s.e. estimated from 20 runs: +-16 %).
    lam = rate_profile()
    x = np.random.default_rng(5).poisson(lam, size=(20, T))
    r = discharge_rate(x, seed=1)
    assert isinstance(r, DischargeRate) and r.method == "bootstrap-bca" and r.n_runs == 20
    truth = lam[r.plateau.start : r.plateau.stop].mean()
    se = math.sqrt(truth / (r.plateau.n_steps * 20))
    assert abs(r.Q - truth) < 4 * se
    assert abs(r.Q - Q) < 4 * se + 0.01 * Q
    assert r.low <= r.Q <= r.high
    assert abs((r.high - r.low) / (2 * 1.96 * se) - 1) < 0.3
    assert r.per_run.shape == (20,)
    assert r.per_run == pytest.approx(x[:, r.plateau.start : r.plateau.stop].mean(axis=1))


def test_discharge_rate_from_trace_table():
    # a trace table (seed, step, outflow) gives the same numbers as the array; a run whose rows
    # stop early (nothing could change any more) counts as zero outflow afterwards
    rng = np.random.default_rng(6)
    x = rng.poisson(rate_profile(), size=(4, T)).astype(float)
    x[3, 1500:] = 0.0
    rows = [
        (seed, step + 1, x[seed, step])
        for seed in range(4)
        for step in range(1500 if seed == 3 else T)
    ]
    table = pd.DataFrame(rows, columns=["seed", "step", "outflow"])
    a, b = discharge_rate(x), discharge_rate(table)
    assert a.plateau == b.plateau and a.Q == b.Q and (a.per_run == b.per_run).all()
    with pytest.raises(KeyError, match="outflow"):
        discharge_rate(table.drop(columns="outflow"))


# ---------------------------------------------------------------------------------------------
# Beverloo

WIDTHS = np.arange(3.0, 13.0)  # 10 widths


def beverloo_rates(C, k, beta, seeds=20, noise=0.05, seed=0, widths=WIDTHS):
    """Per-seed rates at each width: Q = C (D - k)^beta with relative Gaussian noise."""
    rng = np.random.default_rng(seed)
    q = C * (widths - k) ** beta
    return [qi * (1 + noise * rng.standard_normal(seeds)) for qi in q]


def check_param(p, truth, n_se=4.0, se_expected=None):
    """Estimate within n_se bootstrap s.e. of the truth; interval ordered and containing it.

    With ``se_expected`` (the s.e. of the weighted least-squares fit, :func:`expected_se`) the
    reported s.e. must agree with it within a third, so that an inflated s.e. cannot widen
    the tolerance above: the bootstrap over 20 seeds with 200 resamples has a Monte Carlo error
    of about 5 % on its s.e., and the fits here agree with the least-squares s.e. within 6 %.
    """
    assert isinstance(p, Param) and p.method == "bootstrap-percentile"
    assert p.low <= p.estimate <= p.high and p.se > 0
    assert abs(p.estimate - truth) < n_se * p.se
    if se_expected is not None:
        assert 0.75 * se_expected < p.se < 1.33 * se_expected, (p.se, se_expected)


def expected_se(widths, rates, beta=None):
    """S.e. of C, k (and beta if ``beta`` is None: free) of Q = C (D - k)^beta fitted by
    weighted least squares to the per-width mean rates, weights their standard errors
    (``scipy.optimize.curve_fit`` with ``absolute_sigma``): an estimate independent of the
    bootstrap of :func:`lga.analysis.discharge.fit_beverloo`."""
    d = np.asarray(widths, dtype=float)
    mean = np.array([np.mean(r) for r in rates])
    sem = np.array([np.std(r, ddof=1) / np.sqrt(len(r)) for r in rates])
    if beta is None:
        _, cov = optimize.curve_fit(
            lambda x, C, k, b: C * (x - k) ** b,
            d,
            mean,
            p0=(0.5, 1.0, 1.2),
            sigma=sem,
            absolute_sigma=True,
        )
        return dict(zip(("C", "k", "beta"), np.sqrt(np.diag(cov)), strict=True))
    _, cov = optimize.curve_fit(
        lambda x, C, k: C * (x - k) ** beta, d, mean, p0=(0.5, 1.0), sigma=sem, absolute_sigma=True
    )
    return dict(zip(("C", "k"), np.sqrt(np.diag(cov)), strict=True))


def test_fit_beverloo_beta_one():
    # Q = 0.5 (D - 1.2), 10 widths x 20 seeds, 5 % noise per seed. The bootstrap s.e. are
    # calibrated (40 simulated data sets: (estimate - truth) / s.e. has s.d. 1.0 for C, k, beta),
    # so each parameter is within 4 s.e. with probability > 0.9999. beta = 3/2 misfits these data
    # by chi2 ~ 190: AIC and the F-test reject it by a wide margin.
    r = fit_beverloo(WIDTHS, beverloo_rates(0.5, 1.2, 1.0), n_resamples=200, seed=1)
    assert isinstance(r, BeverlooResult) and isinstance(r.free, BeverlooFit)
    assert r.n_widths == 10 and r.weighting == "se"
    check_param(r.free.C, 0.5)
    check_param(r.free.k, 1.2)
    check_param(r.free.beta, 1.0)
    assert r.free.beta.se < 0.05  # informative: beta = 1.5 is > 10 s.e. away
    assert r.preferred == "free" and r.delta_aic > 50
    assert r.f_pvalue < 1e-4
    assert (r.free.n_params, r.fixed.n_params, r.free.dof, r.fixed.dof) == (3, 2, 7, 8)
    assert r.free.aic == pytest.approx(r.free.chi2 + 6)
    assert r.fixed.aic == pytest.approx(r.fixed.chi2 + 4)
    assert r.delta_aic == pytest.approx(r.fixed.aic - r.free.aic)
    assert r.fixed.beta == Param(1.5, 1.5, 1.5, 0.0, "fixed") and r.fixed.beta_fixed


def test_fit_beverloo_beta_three_halves():
    # Q = 0.5 (D - 1.2)^1.5: the free exponent is within 4 s.e. of 3/2 and the fixed fit
    # recovers C and k. Under beta = 3/2 the chi2 gain of the free fit is chi2(1), below 8.8
    # with probability 0.997, i.e. delta AIC = gain - 2 < 6.8.
    rates = beverloo_rates(0.5, 1.2, 1.5, seed=4)
    r = fit_beverloo(WIDTHS, rates, n_resamples=200, seed=2)
    free, fixed = expected_se(WIDTHS, rates), expected_se(WIDTHS, rates, beta=1.5)
    check_param(r.free.beta, 1.5, se_expected=free["beta"])
    check_param(r.fixed.C, 0.5, se_expected=fixed["C"])
    check_param(r.fixed.k, 1.2, se_expected=fixed["k"])
    assert r.delta_aic < 6.8
    assert r.fixed.chi2 >= r.free.chi2  # nested: the free fit is never worse
    assert r.f_stat is not None and r.f_pvalue > 0.003


def test_fit_beverloo_exact_data_and_minimal_widths():
    # noiseless rates (two seeds with +-1 % so the standard errors exist) at 3 widths: the free
    # fit is exact, the F-test has no residual degree of freedom
    q = 2.0 * (np.array([4.0, 6.0, 9.0]) - 1.5) ** 1.5
    per_seed = np.column_stack([q * 0.99, q * 1.01])
    r = fit_beverloo([4.0, 6.0, 9.0], per_seed, n_resamples=20)
    assert r.free.chi2 < 1e-10 and r.free.dof == 0
    assert r.free.C.estimate == pytest.approx(2.0, rel=1e-4)
    assert r.free.k.estimate == pytest.approx(1.5, rel=1e-4)
    assert r.free.beta.estimate == pytest.approx(1.5, rel=1e-4)
    assert r.f_stat is None and r.f_pvalue is None


def test_fit_beverloo_errors_and_reproducibility():
    with pytest.raises(ValueError, match="at least 3 distinct outlet widths"):
        fit_beverloo([3.0, 4.0], [[1.0, 1.1], [2.0, 2.1]])
    with pytest.raises(ValueError, match="at least 2 seeds per width"):
        fit_beverloo([3.0, 4.0, 5.0], [[1.0, 1.1], [2.0], [3.0, 3.1]])
    with pytest.raises(ValueError, match="distinct"):
        fit_beverloo([3.0, 3.0, 5.0], [[1.0, 1.1], [2.0, 2.1], [3.0, 3.1]])
    with pytest.raises(ValueError, match="k_bounds"):
        fit_beverloo([3.0, 4.0, 5.0], [[1.0, 1.1], [2.0, 2.1], [3.0, 3.1]], k_bounds=(0, 3.0))
    rates = beverloo_rates(0.5, 1.2, 1.5, seeds=5, seed=9, widths=WIDTHS[:5])
    a = fit_beverloo(WIDTHS[:5], rates, n_resamples=30, seed=3)
    b = fit_beverloo(WIDTHS[:5], rates, n_resamples=30, seed=3)
    assert a == b
    # identical seeds at one width: its s.e. is 0 and is floored, and said so
    rates[2] = np.full(5, rates[2].mean())
    assert fit_beverloo(WIDTHS[:5], rates, n_resamples=30).weighting == "se-floored"


def test_fit_beverloo_goodness_of_fit_and_wall_free_range():
    # Q = 0.5 (D - 1.2) up to D = 8, then the walls cap it (slope 0.1 beyond): the fit over
    # all widths is rejected by its chi-square test, the fit of D <= 8 is not and recovers the
    # truth. Under the true model the p-value is uniform, so a fixed seed passes at the 5 %
    # level with probability 0.95 (this one does); the capped points miss the line by
    # 0.4 (D - 8) per width against s.e. ~0.01 Q: chi2 in the thousands.
    rates = beverloo_rates(0.5, 1.2, 1.0, seed=5)
    for i, d in enumerate(WIDTHS):
        if d > 8:
            rates[i] = rates[i] * (0.5 * 6.8 + 0.1 * (d - 8)) / (0.5 * (d - 1.2))
    every = fit_beverloo(WIDTHS, rates, n_resamples=100, seed=1)
    assert every.free.rejected and every.free.pvalue < 1e-6
    assert every.free.pvalue == pytest.approx(stats.chi2.sf(every.free.chi2, every.free.dof))
    assert every.n_excluded == 0 and every.n_widths == 10
    wall_free = fit_beverloo(WIDTHS, rates, n_resamples=200, seed=1, max_width=8)
    assert wall_free.n_widths == 6 and wall_free.n_excluded == 4
    assert wall_free.free.dof == 3 and wall_free.fixed.dof == 4
    assert not wall_free.free.rejected and wall_free.free.pvalue > 0.05
    part = expected_se(WIDTHS[:6], rates[:6])  # the widths D <= 8
    check_param(wall_free.free.beta, 1.0, se_expected=part["beta"])
    check_param(wall_free.free.k, 1.2, se_expected=part["k"])
    # beta = 3/2 on linear data: rejected
    assert wall_free.fixed.rejected and wall_free.fixed.pvalue < 1e-6
    with pytest.raises(ValueError, match="max_width"):
        fit_beverloo(WIDTHS, rates, max_width=4.5)


def test_fit_beverloo_no_test_without_residual_freedom():
    q = 2.0 * (np.array([4.0, 6.0, 9.0]) - 1.5) ** 1.5
    r = fit_beverloo([4.0, 6.0, 9.0], np.column_stack([q * 0.99, q * 1.01]), n_resamples=20)
    assert np.isnan(r.free.pvalue) and not r.free.rejected
    assert np.isfinite(r.fixed.pvalue)
