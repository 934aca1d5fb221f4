"""Statistics of silo clogging: jam probability against outlet width and the time to clog.

The questions follow the clogging literature (To, Lai & Pak, PRL 86, 71, 2001; Zuriguel et al.,
PRE 71, 051303, 2005; Janda et al., EPL 84, 44002, 2008; Thomas & Durian, PRL 114, 178001,
2015):

* :func:`critical_width`: the outlet width ``D_c`` at which a run jams with probability 1/2,
  from a maximum-likelihood logistic fit of ``P(jam | D)``, decreasing in ``D``, with a
  bootstrap CI (resampling runs within each width) and labelled brackets for degenerate data;
* :func:`first_clog`: the step of the first clog of each run from its per-step trace, with
  right-censoring of runs that never clogged;
* :func:`kaplan_meier`, :func:`clog_time` and :func:`exponential_gof`: the survival function
  of the time to the first clog with right-censoring (runs that never clogged), the
  maximum-likelihood mean time to clog ``tau`` with an exact chi-square interval, and a
  likelihood-ratio test of the exponential law against a Weibull.

The avalanches between clogs (their sizes, tail, mean and its law in ``D``) are in
:mod:`lga.analysis.avalanches`.

Results are NamedTuples (and :func:`first_clog` a DataFrame) whose ``status`` / ``method``
fields say how each number was made, as are :class:`lga.analysis.stats.CI` and
:class:`~lga.analysis.transition.LogisticFit`; :func:`lga.analysis.transition.critical_density`, which
:func:`critical_width` builds on, returns a dict. Bootstraps are reproducible from ``seed``;
degenerate data give finite, labelled bounds (``inf`` only where a bound is genuinely open, and
said so), never NaN.

Only numpy, scipy and pandas are imported.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pandas as pd
from scipy import optimize, stats

from lga.analysis.stats import as_bool_1d, as_finite_1d, check_confidence, check_same_length
from lga.analysis.transition import critical_density

__all__ = [
    "critical_width_table",
    "ClogTime",
    "CriticalWidth",
    "ExponentialGoF",
    "Survival",
    "clog_time",
    "critical_width",
    "exponential_gof",
    "first_clog",
    "kaplan_meier",
]


# --------------------------------------------------------------------------------------------
# 1. jam probability against outlet width


class CriticalWidth(NamedTuple):
    """Result of :func:`critical_width`.

    Attributes
    ----------
    d_c : float
        Outlet width at which ``P(jam) = 1/2``; always finite.
    low, high : float
        The confidence interval (``status == "ok"``) or the bracket hulled with the bootstrap
        interval (other statuses); always finite, ``low <= d_c <= high``.
    width : float
        Transition width ``w`` of ``P(jam | D) = 1 / (1 + exp((D - d_c) / w))`` for ``"ok"``;
        otherwise the bracket width, a placeholder scale (as in
        :func:`lga.analysis.transition.fit_logistic`).
    status : str
        ``"ok"``, ``"separated"``, ``"quasi-separated"``, ``"all-jammed"``, ``"never-jammed"``,
        ``"single-width"`` or ``"no-trend"``; see :func:`critical_width`.
    method : str
        How ``low`` and ``high`` were made (from :func:`lga.analysis.transition.critical_density`).
    n_runs, n_widths : int
        Runs and distinct widths.
    separated_fraction : float
        Fraction of bootstrap replicates whose refit was not ``"ok"``.
    d_upper : float
        The physical upper limit of the width used to close open brackets.
    gof_deviance, gof_p : float
        Goodness of fit of the logistic in width (:func:`lga.analysis.transition.logistic_gof`): its
        deviance and parametric-bootstrap p (NaN without a finite fit); a small p rejects the
        shape.
    """

    d_c: float
    low: float
    high: float
    width: float
    status: str
    method: str
    n_runs: int
    n_widths: int
    separated_fraction: float
    d_upper: float
    gof_deviance: float = float("nan")
    gof_p: float = float("nan")


def _snap(v: float, anchors: np.ndarray, scale: float) -> float:
    """Return the anchor nearest ``v`` if it is within rounding error, else ``v``."""
    j = int(np.argmin(np.abs(anchors - v)))
    return float(anchors[j]) if abs(anchors[j] - v) <= 1e-9 * scale else float(v)


def critical_width(
    width, jammed, d_upper=None, n_resamples=1000, confidence=0.95, seed=0
) -> CriticalWidth:
    """Critical outlet width of the jam probability, with a bootstrap confidence interval.

    Fits ``P(jam | D) = 1 / (1 + exp((D - d_c) / w))``, ``w > 0`` (jamming becomes rarer as the
    outlet widens), by maximum likelihood on the per-run outcomes. The fit is the one of
    :func:`lga.analysis.transition.critical_density` (logistic MLE along density with increasing
    probability, stratified bootstrap of runs within each width, labelled brackets), applied to the
    reflected and scaled coordinate ``x = 1 - D / d_upper``: the logistic family is closed
    under affine maps, so the MLE in ``x`` is the MLE in ``D`` (``d_c = d_upper (1 - x_c)``,
    ``w = d_upper w_x``), and the physical range ``0 <= x <= 1`` of the density fit is the
    physical range ``0 <= D <= d_upper`` of the width.

    Parameters
    ----------
    width : array_like of float
        Outlet width ``D`` of each run (> 0).
    jammed : array_like of bool
        Whether each run jammed (bools or 0/1).
    d_upper : float, optional
        Largest physically possible width (e.g. the container width), at least ``max(D)``. It
        only closes brackets that the data leave open (all jammed: ``d_c >= max(D)``; a single
        width; no trend). Default ``2 * max(D)``.
    n_resamples : int, optional
        Bootstrap replicates.
    confidence : float, optional
        Confidence level in (0, 1).
    seed : int, numpy.random.Generator or numpy.random.SeedSequence, optional
        Seed of the bootstrap; the same seed gives the same interval.

    Returns
    -------
    CriticalWidth
        ``status`` (the fit on all runs; brackets before hulling with the bootstrap):

        ``"ok"``
            Overlapping outcomes with a decreasing trend: interior MLE; ``low``/``high`` the
            percentile bootstrap interval.
        ``"separated"``
            Every jammed run is at a smaller width than every flowing one: ``d_c`` lies between
            the largest width that always jammed and the smallest that never did (bracket),
            ``d_c`` their midpoint.
        ``"quasi-separated"``
            Mixed outcomes at one width ``D*`` only: ``d_c = D*``, bracket the neighbouring
            widths (``0`` / ``d_upper`` at the ends).
        ``"all-jammed"``
            ``d_c = max(D)``, bracket ``[max(D), d_upper]``: ``d_c`` is at or above the largest
            width; the upper end is the physical cap, not an estimate.
        ``"never-jammed"``
            ``d_c = min(D)``, bracket ``[0, min(D)]``.
        ``"single-width"``
            Mixed outcomes at one width ``D0``: ``d_c = D0``, bracket ``[0, d_upper]``.
        ``"no-trend"``
            The jam probability does not decrease with ``D`` over the sampled widths: ``d_c``
            the middle of the sampled range, bracket ``[0, d_upper]``.

    Raises
    ------
    ValueError
        If the inputs are empty, of different lengths, non-finite, not boolean, if a width is
        not positive or ``d_upper < max(D)``.
    """
    d = as_finite_1d(width, "width")
    y = as_bool_1d(jammed, "jammed")
    check_same_length(d, y, "width", "jammed")
    if np.any(d <= 0):
        raise ValueError("width must be > 0 (outlet widths)")
    d_max = float(d.max())
    d_up = 2.0 * d_max if d_upper is None else float(d_upper)
    if not (np.isfinite(d_up) and d_up >= d_max):
        raise ValueError(f"d_upper must be finite and >= max(width) = {d_max}; got {d_upper!r}")
    x = 1.0 - d / d_up
    res = critical_density(
        pd.DataFrame({"density": x, "jammed": y}),
        n_resamples=n_resamples,
        confidence=confidence,
        seed=seed,
    )

    anchors = np.concatenate(([0.0, d_up], np.unique(d)))

    def to_d(v):
        return _snap(d_up * (1.0 - v), anchors, d_up)

    status = "single-width" if res["status"] == "single-density" else res["status"]
    d_c = to_d(res["rho_c"])
    low, high = to_d(res["high"]), to_d(res["low"])
    low, high = min(low, d_c), max(high, d_c)
    return CriticalWidth(
        d_c=float(d_c),
        low=float(low),
        high=float(high),
        width=float(d_up * res["width"]),
        status=status,
        method=res["method"],
        n_runs=int(res["n_runs"]),
        n_widths=int(res["n_densities"]),
        separated_fraction=float(res["separated_fraction"]),
        d_upper=float(d_up),
        gof_deviance=float(res["gof_deviance"]),
        gof_p=float(res["gof_p"]),
    )


# --------------------------------------------------------------------------------------------
# 2. time to clog


def critical_width_table(summary, by, confidence: float, n_resamples: int, seed) -> pd.DataFrame:
    """:func:`critical_width` of each group of a sweep's runs, as the workflow's table.

    ``summary`` holds one row per run with ``outlet_width``, ``jammed`` and ``W``; ``by`` names
    the other axes (one row per combination, in sorted order; all runs in one row when empty).
    The physical cap of the width (``d_upper``, which closes brackets the data leave open) is
    the container's inner width ``W - 2``. Columns: the ``by`` columns, then the fields of
    :class:`CriticalWidth` prefixed ``d_c_`` except ``d_c`` itself (``d_upper`` is
    ``d_c_upper``), then ``confidence`` and ``n_resamples``.
    """
    groups = summary.groupby(by, sort=True) if by else [((), summary)]
    rows = []
    for key, group in groups:
        key = key if isinstance(key, tuple) else (key,)
        res = critical_width(
            group["outlet_width"],
            group["jammed"],
            d_upper=float((group["W"] - 2).max()),
            n_resamples=n_resamples,
            confidence=confidence,
            seed=seed,
        )
        row = dict(zip(by, key, strict=True))
        for name, value in res._asdict().items():
            row["d_c" if name == "d_c" else f"d_c_{name.removeprefix('d_')}"] = value
        row.update(confidence=confidence, n_resamples=n_resamples)
        rows.append(row)
    return pd.DataFrame(rows)


def first_clog(trace, steps, quiet_steps=500) -> pd.DataFrame:
    """Step of the first clog of each run, from its per-step trace (``record_every`` 1).

    A run is *jammed* (:mod:`lga.sim`) when particles remain and none has left in its last
    ``quiet_steps`` steps. The first clog is the same event at its first occurrence: the first
    step ``t`` such that no particle leaves in ``[t, t + quiet_steps)`` while particles remain
    (at least one particle in the container after step ``t - 1``), with the whole window inside
    the run (``t + quiet_steps - 1 <= steps``). So ``t`` is one plus the step of the last exit
    before the quiet window (``t = 1``: nothing ever left in the first ``quiet_steps``
    steps). A run that stopped early (``stop_step < steps``: a jam that can no longer unlock)
    has no exits after its last trace row. For a run that ends jammed with no earlier pause of
    ``quiet_steps`` steps, ``t = last_exit_step + 1`` of its summary; a run that paused that
    long and flowed again clogged at the start of the pause.

    Runs that never clog are right-censored (``clogged`` false) at the last step up to which
    a clog is excluded by the data:

    * ``"emptied"``: the container emptied at step ``E`` (its last exit) before any clog; it is
      no longer at risk after ``E``, censored at ``E`` (a competing end, not a clog);
    * ``"end"``: particles remain and the flow did not stop for ``quiet_steps`` steps up to the
      end: censored at ``steps - quiet_steps + 1``, the last start of a window that fits in
      the run (a later start cannot be checked).

    Parameters
    ----------
    trace : pandas.DataFrame
        Columns ``seed``, ``step``, ``outflow``, ``particles`` (``lga run --out`` with
        ``--record-every 1``): per seed, steps ``1, 2, ...`` without gaps.
    steps : int
        Steps requested per run (the run length; a trace may end earlier).
    quiet_steps : int, optional
        Length of the quiet window (``lga run --quiet-steps``), at least 1.

    Returns
    -------
    pandas.DataFrame
        One row per seed (sorted): ``seed``, ``time`` (the first-clog step if ``clogged``,
        else the censoring step; >= 1), ``clogged`` (bool), ``end`` (``"clogged"``,
        ``"emptied"``, ``"end"`` or ``"empty-start"``: no particle at the start, never at risk,
        ``time`` 0; leave such runs out of the survival statistics), ``initial_particles``,
        ``exits_before`` (particles that left before ``time``; all exits if censored).

    Raises
    ------
    ValueError
        If columns are missing, ``steps`` or ``quiet_steps`` is not positive, ``steps <
        quiet_steps``, or a seed's
        steps are not ``1, 2, ..., n`` with ``n <= steps`` (a coarser trace cannot date a
        clog to the step).
    """
    missing = [c for c in ("seed", "step", "outflow", "particles") if c not in trace.columns]
    if missing:
        raise ValueError(f"trace lacks columns {missing}")
    steps, quiet = int(steps), int(quiet_steps)
    if steps < 1:
        raise ValueError(f"steps must be >= 1; got {steps}")
    if quiet < 1:
        raise ValueError(f"quiet_steps must be >= 1; got {quiet_steps}")
    if steps < quiet:
        raise ValueError(
            f"steps = {steps} < quiet_steps = {quiet}: no quiet window fits in the run, so no "
            "clog can be seen"
        )
    rows = []
    for seed, run in trace.groupby("seed", sort=True):
        run = run.sort_values("step")
        step = run["step"].to_numpy(dtype=np.int64)
        n = step.size
        if n > steps or not np.array_equal(step, np.arange(1, n + 1)):
            raise ValueError(
                f"seed {seed}: steps must run 1, 2, ..., n <= {steps} without gaps "
                "(record the trace with --record-every 1)"
            )
        out = run["outflow"].to_numpy(dtype=np.int64)
        part = run["particles"].to_numpy(dtype=np.int64)
        initial = int(part[0] + out[0]) if n else 0
        exits = step[out > 0]
        # particles after each exit step, and after "step 0" (the initial fill)
        starts = np.concatenate(([0], exits))
        after = np.concatenate(([initial], part[out > 0]))
        nxt = np.concatenate((exits, [np.iinfo(np.int64).max]))
        row = {"seed": int(seed), "initial_particles": initial}
        if initial == 0:
            rows.append(
                {**row, "time": 0, "clogged": False, "end": "empty-start", "exits_before": 0}
            )
            continue
        fits = starts + quiet <= steps
        quiet_after = (nxt - starts > quiet) & (after > 0) & fits
        emptied = after == 0
        first_q = int(np.argmax(quiet_after)) if quiet_after.any() else None
        first_e = int(np.argmax(emptied)) if emptied.any() else None
        total = int(out.sum())
        if first_q is not None and (first_e is None or first_q < first_e):
            t = int(starts[first_q]) + 1
            before = int(out[: t - 1].sum())
            rows.append(
                {**row, "time": t, "clogged": True, "end": "clogged", "exits_before": before}
            )
        elif first_e is not None:
            rows.append(
                {
                    **row,
                    "time": int(starts[first_e]),
                    "clogged": False,
                    "end": "emptied",
                    "exits_before": total,
                }
            )
        else:
            rows.append(
                {
                    **row,
                    "time": steps - quiet + 1,
                    "clogged": False,
                    "end": "end",
                    "exits_before": total,
                }
            )
    columns = ["seed", "time", "clogged", "end", "initial_particles", "exits_before"]
    table = pd.DataFrame(rows, columns=columns)
    return table.astype(
        {
            "seed": np.int64,
            "time": np.int64,
            "clogged": bool,
            "initial_particles": np.int64,
            "exits_before": np.int64,
        }
    )


class Survival(NamedTuple):
    """Survival function of the time to clog (:func:`kaplan_meier`).

    ``S(t)`` is 1 before ``time[0]`` and equals ``survival[j]`` on ``[time[j], time[j + 1])``.

    Attributes
    ----------
    time : numpy.ndarray
        Distinct clog times, increasing.
    survival : numpy.ndarray
        ``S`` just after each of them (fraction of runs not yet clogged).
    low, high : numpy.ndarray
        Pointwise confidence interval of ``S``.
    at_risk, events : numpy.ndarray
        Runs still unclogged just before each time, and runs clogging at it.
    method : str
        ``"empirical"`` (no censoring: ``S`` is the empirical survival function and the
        interval is exact Clopper-Pearson), ``"kaplan-meier"`` (Greenwood variance on the
        ``log(-log S)`` scale) or ``"no-events"`` (no run clogged; arrays empty, ``S = 1``
        over the whole observed range).
    n_runs, n_censored : int
        Runs, and runs that never clogged.
    """

    time: np.ndarray
    survival: np.ndarray
    low: np.ndarray
    high: np.ndarray
    at_risk: np.ndarray
    events: np.ndarray
    method: str
    n_runs: int
    n_censored: int


def _times(times, clogged, positive=True):
    t = as_finite_1d(times, "times")
    e = as_bool_1d(clogged, "clogged")
    check_same_length(t, e, "times", "clogged")
    if positive and np.any(t <= 0):
        raise ValueError("times must be > 0 (first-clog steps, or run lengths if not clogged)")
    return t, e


def kaplan_meier(times, clogged, confidence=0.95) -> Survival:
    """Kaplan-Meier estimate of the survival function of the time to the first clog.

    Parameters
    ----------
    times : array_like of float
        Per run: the step of its first clog, or, if it never clogged, its length (the time at
        which it was censored).
    clogged : array_like of bool
        Whether the run clogged (``False`` = right-censored at ``times``).
    confidence : float, optional
        Level of the pointwise interval.

    Returns
    -------
    Survival
        ``S(t_j) = prod_{i <= j} (1 - d_i / n_i)`` over the distinct clog times, with ``n_i``
        the runs at risk (time ``>= t_i``: a run censored at ``t_i`` counts as at risk there)
        and ``d_i`` the clogs at ``t_i``. Without censoring this is exactly the empirical
        survival function, and the interval is Clopper-Pearson on the number of runs beyond
        ``t``. With censoring the interval is ``S^exp(+-z sqrt(V))`` with
        ``V = sum d / (n (n - d)) / log(S)^2`` (Greenwood, log-log scale, stays in [0, 1]).
        Where ``S = 0`` (the last run at risk clogs) the interval is ``[0, high_prev]``, the
        previous upper bound (valid since ``S`` does not increase), or the exact
        ``[0, 1 - (alpha/2)^(1/n)]`` if it is the first clog time.

    Raises
    ------
    ValueError
        If the inputs are empty, of different lengths, non-finite or a time is not positive.
    """
    t, e = _times(times, clogged)
    conf = check_confidence(confidence)
    alpha = 1.0 - conf
    n = t.size
    n_cens = int(np.count_nonzero(~e))
    u = np.unique(t[e])
    if u.size == 0:
        empty = np.array([], dtype=float)
        ints = np.array([], dtype=np.int64)
        return Survival(empty, empty, empty, empty, ints, ints, "no-events", n, n_cens)
    ts = np.sort(t)
    at_risk = n - np.searchsorted(ts, u, side="left")
    events = np.searchsorted(np.sort(t[e]), u, side="right") - np.searchsorted(
        np.sort(t[e]), u, side="left"
    )
    surv = np.cumprod(1.0 - events / at_risk)
    if n_cens == 0:
        beyond = np.rint(surv * n).astype(np.int64)
        low = np.where(beyond > 0, stats.beta.ppf(alpha / 2, beyond, n - beyond + 1), 0.0)
        high = np.where(beyond < n, stats.beta.ppf(1 - alpha / 2, beyond + 1, n - beyond), 1.0)
        low = np.nan_to_num(low, nan=0.0)
        high = np.nan_to_num(high, nan=1.0)
        method = "empirical"
    else:
        z = stats.norm.ppf(1 - alpha / 2)
        low = np.zeros(u.size)
        high = np.ones(u.size)
        gw = 0.0
        for j in range(u.size):
            nj, dj = at_risk[j], events[j]
            if surv[j] > 0:
                gw += dj / (nj * (nj - dj))
                ls = math.log(surv[j])
                if ls < 0:
                    s = z * math.sqrt(gw) / abs(ls)
                    low[j] = surv[j] ** math.exp(s)
                    high[j] = surv[j] ** math.exp(-s)
                else:  # pragma: no cover - S < 1 at every clog time
                    low[j] = high[j] = 1.0
            else:
                low[j] = 0.0
                high[j] = high[j - 1] if j > 0 else 1.0 - (alpha / 2) ** (1.0 / nj)
        method = "kaplan-meier"
    low = np.minimum(low, surv)
    high = np.maximum(high, surv)
    return Survival(
        u, surv, low, high, at_risk.astype(np.int64), events.astype(np.int64), method, n, n_cens
    )


class ClogTime(NamedTuple):
    """Mean time to clog under the exponential (memoryless) law (:func:`clog_time`).

    Attributes
    ----------
    tau : float
        Mean time to clog, ``exposure / n_clogs`` (the MLE); for ``status == "no-clog"`` the
        lower confidence bound (the MLE is infinite).
    low, high : float
        Confidence interval of ``tau`` (``high = inf`` for ``"no-clog"``: no upper bound).
    rate, rate_low, rate_high : float
        The clog rate ``1 / tau`` per unit time with its interval (``rate = 0`` for
        ``"no-clog"``, its MLE); always finite.
    n_runs, n_clogs : int
        Runs and runs that clogged.
    exposure : float
        Total time at risk: the sum of ``times`` over all runs.
    status : str
        ``"ok"``, ``"no-clog"`` (no run clogged: ``tau`` is a lower bound) or
        ``"all-first-step"`` (discrete steps, every run clogged at step 1).
    method : str
        ``"chi-square-exact"``, ``"chi-square-lower-bound"`` or
        ``"clopper-pearson-geometric"``; see :func:`clog_time`.
    """

    tau: float
    low: float
    high: float
    rate: float
    rate_low: float
    rate_high: float
    n_runs: int
    n_clogs: int
    exposure: float
    status: str
    method: str


def clog_time(times, clogged, confidence=0.95, discrete=True) -> ClogTime:
    """Maximum-likelihood mean time to clog with right-censoring, and its exact interval.

    Under the exponential law (clogging is memoryless, Thomas & Durian 2015) with ``d`` clogs
    among runs of total time at risk ``T`` (the sum of the first-clog times and of the lengths
    of the runs that never clogged), the log-likelihood is ``d log(r) - r T``, so the MLE is
    ``tau = T / d``. For discrete steps (clog probability ``q`` per step, geometric first-clog
    step) the MLE of the mean ``1 / q`` is the same ``T / d``.

    The interval is the exact chi-square (Garwood) interval of a Poisson count ``d`` in
    exposure ``T``::

        2 T / chi2_{1 - alpha/2}(2 d + 2)  <=  tau  <=  2 T / chi2_{alpha/2}(2 d)

    exact for failure-censored data and slightly conservative for time-censored data (runs of
    fixed length, the case here; the ``2 d + 2`` degrees of freedom account for the censored
    remainder). For ``discrete`` steps the lower end is clipped at 1 step.

    Parameters
    ----------
    times : array_like of float
        Per run: the first-clog step, or its length if it never clogged.
    clogged : array_like of bool
        Whether the run clogged.
    confidence : float, optional
        Confidence level in (0, 1).
    discrete : bool, optional
        ``times`` are steps (>= 1): clip the lower bound at 1 and treat "every run clogged at
        step 1" as its own case.

    Returns
    -------
    ClogTime
        Degenerate data:

        ``"no-clog"``
            ``d = 0``: ``tau = low = 2 T / chi2_{1 - alpha/2}(2)`` (= ``T / ln(2 / alpha)``),
            a lower bound; ``high = inf``; ``rate = 0`` with ``rate_high = 1 / low``.
        ``"all-first-step"``
            (``discrete``) every run clogged at its first step: ``tau = 1``; each run is one
            Bernoulli(``q``) trial with ``n`` successes in ``n``, so the exact Clopper-Pearson
            bound ``q >= (alpha/2)^(1/n)`` gives ``tau`` in ``[1, (alpha/2)^(-1/n)]``.

    Raises
    ------
    ValueError
        If the inputs are empty, of different lengths, non-finite or a time is not positive.
    """
    t, e = _times(times, clogged)
    conf = check_confidence(confidence)
    alpha = 1.0 - conf
    n = int(t.size)
    d = int(np.count_nonzero(e))
    T = float(t.sum())

    def result(tau, low, high, rate, rate_low, rate_high, status, method):
        return ClogTime(
            tau=float(tau),
            low=float(low),
            high=float(high),
            rate=float(rate),
            rate_low=float(rate_low),
            rate_high=float(rate_high),
            n_runs=n,
            n_clogs=d,
            exposure=T,
            status=status,
            method=method,
        )

    if d == 0:
        low = 2.0 * T / stats.chi2.ppf(1 - alpha / 2, 2)
        if discrete:
            low = max(low, 1.0)
        return result(low, low, math.inf, 0.0, 0.0, 1.0 / low, "no-clog", "chi-square-lower-bound")
    if discrete and d == n and np.all(t == 1.0):
        high = (alpha / 2) ** (-1.0 / n)
        return result(
            1.0, 1.0, high, 1.0, 1.0 / high, 1.0, "all-first-step", "clopper-pearson-geometric"
        )
    tau = T / d
    low = 2.0 * T / stats.chi2.ppf(1 - alpha / 2, 2 * d + 2)
    high = 2.0 * T / stats.chi2.ppf(alpha / 2, 2 * d)
    if discrete:
        low = max(low, 1.0)
    low, high = min(low, tau), max(high, tau)
    return result(tau, low, high, 1.0 / tau, 1.0 / high, 1.0 / low, "ok", "chi-square-exact")


class ExponentialGoF(NamedTuple):
    """Likelihood-ratio test of the exponential law against a Weibull (:func:`exponential_gof`).

    Attributes
    ----------
    statistic : float
        ``2 (l_Weibull - l_exponential) >= 0`` at the maximum-likelihood fits.
    p_value : float
        Asymptotic p-value, ``chi2(1)`` survival function of ``statistic``.
    shape, scale : float
        Maximum-likelihood Weibull shape ``k`` (1 = exponential; > 1 means the clog rate grows
        with time, < 1 that it decays) and scale.
    n_clogs : int
        Uncensored runs.
    status : str
        ``"ok"``, ``"shape-at-bound"`` (the MLE of ``k`` ran to the search bound
        ``[0.01, 100]``, e.g. all clog times equal) or ``"too-few-clogs"`` (fewer than 3
        clogs: no test; ``statistic = 0``, ``p_value = 1``, ``shape = 1`` and ``scale`` = the
        exponential MLE ``exposure / max(d, 1)`` are placeholders).
    method : str
        ``"lr-weibull-chi2"``.
    """

    statistic: float
    p_value: float
    shape: float
    scale: float
    n_clogs: int
    status: str
    method: str


_K_BOUNDS = (0.01, 100.0)


def exponential_gof(times, clogged) -> ExponentialGoF:
    """Goodness of fit of the exponential time-to-clog law: likelihood ratio against a Weibull.

    The Weibull law ``S(t) = exp(-(t / s)^k)`` contains the exponential (``k = 1``) as an
    interior point, and its censored log-likelihood is

        ``l(k, s) = sum_clogged [log k - k log s + (k - 1) log t] - sum_all (t / s)^k``.

    For fixed ``k`` the MLE of the scale is ``s^k = sum_all t^k / d``, which leaves the profile
    ``l(k) = d log k - d log(sum t^k / d) + (k - 1) sum_clogged log t - d``, maximised over
    ``log k`` with a bounded scalar search. The statistic ``2 (l(k_hat) - l(1))`` is
    asymptotically ``chi2(1)`` under the exponential law (Wilks), and censoring is handled by
    the likelihood itself, unlike a KS test on the clogged runs alone. Steps are treated as
    continuous times; when the mean time to clog is only a few steps the discreteness itself
    makes the data non-exponential and the test may reject.

    Parameters
    ----------
    times, clogged : array_like
        As for :func:`clog_time`.

    Returns
    -------
    ExponentialGoF

    Raises
    ------
    ValueError
        If the inputs are empty, of different lengths, non-finite or a time is not positive.
    """
    t, e = _times(times, clogged)
    d = int(np.count_nonzero(e))
    if d < 3:
        tau = float(t.sum() / max(d, 1))
        return ExponentialGoF(0.0, 1.0, 1.0, tau, d, "too-few-clogs", "lr-weibull-chi2")
    scale0 = float(t.max())
    u = t / scale0  # the LR statistic is scale invariant; u <= 1 keeps u^k from overflowing
    sum_log = float(np.log(u[e]).sum())

    def profile(k):
        return d * math.log(k) - d * math.log(np.sum(u**k) / d) + (k - 1.0) * sum_log - d

    lo, hi = math.log(_K_BOUNDS[0]), math.log(_K_BOUNDS[1])
    grid = np.linspace(lo, hi, 61)
    vals = np.array([profile(math.exp(g)) for g in grid])
    j = int(np.argmax(vals))
    a, b = grid[max(j - 1, 0)], grid[min(j + 1, grid.size - 1)]
    res = optimize.minimize_scalar(
        lambda g: -profile(math.exp(g)),
        bounds=(a, b),
        method="bounded",
        options={"xatol": 1e-10},
    )
    g_hat, l_hat = (res.x, -res.fun) if -res.fun >= vals[j] else (grid[j], vals[j])
    k_hat = math.exp(g_hat)
    stat = max(0.0, 2.0 * (l_hat - profile(1.0)))
    scale = scale0 * (np.sum(u**k_hat) / d) ** (1.0 / k_hat)
    at_bound = min(abs(g_hat - lo), abs(g_hat - hi)) < 1e-3
    return ExponentialGoF(
        statistic=float(stat),
        p_value=float(stats.chi2.sf(stat, 1)),
        shape=float(k_hat),
        scale=float(scale),
        n_clogs=d,
        status="shape-at-bound" if at_bound else "ok",
        method="lr-weibull-chi2",
    )
