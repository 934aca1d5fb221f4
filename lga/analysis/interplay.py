"""Jamming and density waves in one container: the analysis.

The container is a tall recirculating silo (``config/sweeps/interplay.yaml``): a flowing column
carries the upward density waves of the pipe down to an outlet that clogs; every clog is broken
after ``clog_steps`` steps without an exit and the flow restarts. The functions here take one
run's row densities ``rho[t, y]`` (every step, row 0 at the top, as in
:mod:`lga.analysis.waves`) and its clog records (:meth:`lga.sim.Result.avalanches`); nothing
here needs the simulator.

* :func:`flowing_intervals`: the steps in which the outlet flows (restart to last exit);
* :func:`trailing_mean`: the outlet-region density averaged over the preceding steps;
* :func:`event_windows` and :func:`triggered_test`: the event-triggered average of a series
  before each clog against random flowing times, with ``scipy.stats.permutation_test``;
* :func:`state_hazard` and :func:`hazard_ratio`: the clog rate with and without a dense shock
  at the outlet and their ratio, with a bootstrap interval over runs and the exact conditional
  (binomial) interval of the pooled counts;
* :func:`compaction_front`: the top of the dense packing that climbs from the arch of a clog,
  and its speed (``scipy.stats.linregress``);
* :func:`band_waves`: wave speed, amplitude, coherence and spectrum exponent in bands of rows
  at given distances from the outlet, on the flowing stretches of a run;
* :func:`logistic_gof`: goodness of fit of the logistic jam curve
  (:func:`lga.analysis.transition.fit_logistic`) to per-run outcomes: deviance and Pearson
  chi-square, with a parametric-bootstrap p-value (:func:`lga.analysis.transition.logistic_gof`'s
  numbers as a NamedTuple with the interplay tables' names).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy import ndimage, stats

from lga.analysis.spectra import power_spectrum, spectrum_exponent
from lga.analysis.stats import bootstrap_warnings_off
from lga.analysis.transition import logistic_gof as stats_logistic_gof
from lga.analysis.waves import ridge_coherence, wave_velocity

__all__ = [
    "Front",
    "HazardRatio",
    "LogisticGoF",
    "TriggeredTest",
    "band_waves",
    "compaction_front",
    "event_windows",
    "flowing_intervals",
    "hazard_ratio",
    "logistic_gof",
    "poisson_rate_ci",
    "random_flowing_times",
    "state_hazard",
    "trailing_mean",
    "triggered_test",
]


def flowing_intervals(last_exit, restart, steps: int) -> list[tuple[int, int, bool]]:
    """The flowing stretches of one recirculating run.

    Parameters
    ----------
    last_exit, restart : array_like of int
        Per clog, in order: the step of the last exit before it and the first exit after its
        break (-1 if none before the next clog or the end).
    steps : int
        Length of the run.

    Returns
    -------
    list of (start, end, clogged)
        Half-open step ranges ``[start, end)`` in which particles leave: from step 0 (or the
        previous clog's restart) to the clog's last exit (``clogged=True``), and the last one
        from the final restart to the end of the run (``clogged=False``: censored). After a
        clog without a restart (a failed pulse) nothing flows until the next restart.
    """
    le = np.asarray(last_exit, dtype=np.int64)
    rs = np.asarray(restart, dtype=np.int64)
    if le.shape != rs.shape:
        raise ValueError("last_exit and restart must have the same length")
    out = []
    start = 0  # None while clogged: a pulse that restarted nothing leaves the clog in place
    for a, b in zip(le, rs, strict=True):
        if start is not None and a > start:
            out.append((int(start), int(a) + 1, True))
        start = int(b) if b >= 0 else None
    if start is not None and steps > start:
        out.append((int(start), int(steps), False))
    return out


def trailing_mean(x, window: int) -> np.ndarray:
    """``m[t] = mean(x[t - window + 1 .. t])`` (the first ``window - 1`` values are NaN)."""
    x = np.asarray(x, dtype=float)
    if window < 1:
        raise ValueError("window must be >= 1")
    c = np.concatenate([[0.0], np.cumsum(x)])
    m = np.full(x.shape, np.nan)
    m[window - 1 :] = (c[window:] - c[:-window]) / window
    return m


def event_windows(x, events, before: int) -> np.ndarray:
    """Rows ``x[t - before .. t - 1]`` for each event step ``t`` (events closer than
    ``before`` to the start are left out); shape ``(n_events, before)``."""
    x = np.asarray(x, dtype=float)
    ev = np.asarray(events, dtype=np.int64)
    ev = ev[(ev >= before) & (ev <= x.size)]
    if ev.size == 0:
        return np.empty((0, before))
    idx = ev[:, None] - before + np.arange(before)[None, :]
    return x[idx]


def random_flowing_times(intervals, before: int, n: int, rng) -> np.ndarray:
    """``n`` steps drawn uniformly from the flowing steps that have at least ``before`` steps
    of the same flowing stretch behind them (the control times of :func:`triggered_test`)."""
    lo = np.array([a + before for a, b, _ in intervals if b > a + before], dtype=np.int64)
    hi = np.array([b for a, b, _ in intervals if b > a + before], dtype=np.int64)
    if lo.size == 0:
        return np.empty(0, dtype=np.int64)
    w = (hi - lo).astype(float)
    k = rng.choice(lo.size, size=n, p=w / w.sum())
    return lo[k] + np.floor(rng.random(n) * (hi[k] - lo[k])).astype(np.int64)


class TriggeredTest(NamedTuple):
    """Event means against control means (:func:`triggered_test`)."""

    difference: float  # mean(events) - mean(controls)
    pvalue: float  # two-sided permutation p-value
    n_events: int
    n_controls: int


#: resamples of :func:`triggered_test` evaluated at once: the same permutations in the same
#: order as all at once (the null distribution is the same), without the index array of every
#: resample times every value (400 MB for 10,000 resamples of 5,000 values; 3.5x the time)
PERMUTATION_BATCH = 500


def triggered_test(event_values, control_values, n_resamples: int = 9999, seed=0):
    """Difference of means of two samples with ``scipy.stats.permutation_test`` (independent
    samples, two-sided). Returns :class:`TriggeredTest`."""
    a = np.asarray(event_values, dtype=float)
    b = np.asarray(control_values, dtype=float)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if a.size < 2 or b.size < 2:
        return TriggeredTest(np.nan, np.nan, int(a.size), int(b.size))
    res = stats.permutation_test(
        (a, b),
        lambda u, v, axis: np.mean(u, axis=axis) - np.mean(v, axis=axis),
        vectorized=True,
        n_resamples=n_resamples,
        alternative="two-sided",
        random_state=np.random.default_rng(seed),
        batch=PERMUTATION_BATCH,
    )
    return TriggeredTest(float(res.statistic), float(res.pvalue), int(a.size), int(b.size))


def state_hazard(state, intervals) -> tuple[int, int, int, int]:
    """Clogs and flowing steps with and without a condition.

    ``state[t]`` (bool, NaN-free) says whether the condition (e.g. a dense shock at the outlet)
    holds at step ``t``. Each flowing stretch ``[a, b)`` of :func:`flowing_intervals`
    contributes its steps to the exposure of their state; a clogged stretch ends in a clog at
    its last step ``b - 1``, counted in the state of that step. Returns ``(clogs_on, steps_on,
    clogs_off, steps_off)``.
    """
    s = np.asarray(state, dtype=bool)
    k_on = t_on = k_off = t_off = 0
    for a, b, clogged in intervals:
        seg = s[a:b]
        t_on += int(seg.sum())
        t_off += int(seg.size - seg.sum())
        if clogged:
            if s[b - 1]:
                k_on += 1
            else:
                k_off += 1
    return k_on, t_on, k_off, t_off


class HazardRatio(NamedTuple):
    """Clog rate with the condition over the rate without (:func:`hazard_ratio`)."""

    ratio: float  # pooled: (sum k_on / sum t_on) / (sum k_off / sum t_off)
    low: float  # bootstrap interval over runs (BCa, percentile where BCa fails)
    high: float
    exact_low: float  # exact conditional interval of the pooled counts (Poisson)
    exact_high: float
    rate_on: float
    rate_off: float
    clogs_on: int
    clogs_off: int
    runs: int


def _ratio_ci_exact(k1, t1, k2, t2, confidence):
    """Exact interval of a ratio of Poisson rates: k1 given k1 + k2 is binomial with
    p = R t1 / (R t1 + t2) (Clopper-Pearson through ``scipy.stats.binomtest``)."""
    n = k1 + k2
    if n == 0 or t1 == 0 or t2 == 0:
        return np.nan, np.nan
    ci = stats.binomtest(int(k1), int(n)).proportion_ci(confidence, method="exact")
    f = t2 / t1

    def to_ratio(p):
        return np.inf if p >= 1 else p / (1 - p) * f

    return float(to_ratio(ci.low)), float(to_ratio(ci.high))


def hazard_ratio(k_on, t_on, k_off, t_off, confidence=0.95, n_resamples=2000, seed=0):
    """Ratio of the clog rates with and without a condition, from per-run counts and exposures
    (:func:`state_hazard` per run). The interval over runs resamples whole runs
    (``scipy.stats.bootstrap``, paired); the exact one treats the pooled counts as Poisson.

    The bootstrap works on the share ``f = r_on / (r_on + r_off)`` of the two pooled rates, in
    [0, 1] and increasing with the ratio ``R = f / (1 - f)``, so that a resample with no clog
    without the condition (``R`` infinite, ``f = 1``) is an ordinary value: where such
    resamples make the upper side unbounded, it is reported as inf. A resample with no clog at
    all has no ratio; if there are any, the interval counts them as ``f = 0`` for its lower
    side and ``f = 1`` for its upper one (percentiles of the resamples), which can only widen
    it. Fewer than 3 runs or no ratio: NaN.
    """
    arrs = [np.asarray(v, dtype=float) for v in (k_on, t_on, k_off, t_off)]
    k1, t1, k2, t2 = (float(a.sum()) for a in arrs)
    r_on = k1 / t1 if t1 > 0 else np.nan
    r_off = k2 / t2 if t2 > 0 else np.nan
    ratio = r_on / r_off if r_off and np.isfinite(r_off) and r_off > 0 else np.nan
    lo_e, hi_e = _ratio_ci_exact(k1, t1, k2, t2, confidence)
    lo = hi = np.nan
    if len(arrs[0]) >= 3 and np.isfinite(ratio):

        def share(a, b, c, d, axis=-1):
            with np.errstate(divide="ignore", invalid="ignore"):
                on = a.sum(axis) / b.sum(axis)
                off = c.sum(axis) / d.sum(axis)
                return on / (on + off)  # NaN: no clog in the resample

        rng = np.random.default_rng(seed)
        f_lo = f_hi = np.nan
        for method in ("BCa", "percentile"):
            try:
                with bootstrap_warnings_off():  # a BCa that fails is NaN: the percentile next
                    res = stats.bootstrap(
                        arrs,
                        share,
                        paired=True,
                        vectorized=True,
                        method=method,
                        confidence_level=confidence,
                        n_resamples=n_resamples,
                        random_state=rng,
                    )
            except Exception:  # noqa: BLE001 - BCa is undefined for some samples
                continue
            f_lo, f_hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
            if np.isfinite(f_lo) and np.isfinite(f_hi):
                break
            dist = res.bootstrap_distribution
            none = np.isnan(dist)
            if method == "percentile" and none.any():
                alpha = (1 - confidence) / 2
                f_lo = float(np.quantile(np.where(none, 0.0, dist), alpha))
                f_hi = float(np.quantile(np.where(none, 1.0, dist), 1 - alpha))
        lo, hi = (
            np.nan if not np.isfinite(f) else np.inf if f >= 1 else f / (1 - f)
            for f in (f_lo, f_hi)
        )
    return HazardRatio(
        float(ratio), lo, hi, lo_e, hi_e, float(r_on), float(r_off), int(k1), int(k2), len(arrs[0])
    )


class Front(NamedTuple):
    """The compaction front of one clog (:func:`compaction_front`)."""

    speed: float  # rows per step, negative = climbing
    r2: float
    height: np.ndarray  # rows of packing above the bottom row, per step
    n: int  # steps fitted
    status: str  # "ok" or "too-few" (the front rose less than ``min_rise`` rows)


def compaction_front(rho, start, stop, bottom, threshold, smooth=5, min_rise=5):
    """Top of the dense packing that grows up from the outlet after a clog.

    Per step ``t`` in ``[start, stop)``, the rows are smoothed over ``smooth`` rows and the
    front is the number of consecutive rows, counted upward from row ``bottom``, whose density
    exceeds ``threshold`` (the packing connected to the arch). Its speed is the slope of a
    linear fit (``scipy.stats.linregress``) of ``bottom - height`` (a row index, so negative
    speed = climbing) against the step, over the steps from the first until the front stops
    rising (its maximum).
    """
    x = np.asarray(rho, dtype=float)[start:stop, : bottom + 1]
    if smooth > 1:
        x = ndimage.uniform_filter1d(x, smooth, axis=1, mode="nearest")
    dense = x[:, ::-1] > threshold  # column 0 = the bottom row
    height = np.where(dense.all(axis=1), dense.shape[1], np.argmin(dense, axis=1))
    if height.size < 5:
        return Front(np.nan, np.nan, height, int(height.size), "too-few")
    top = int(np.argmax(height))
    if height[top] - height[0] < min_rise or top < 4:
        return Front(np.nan, np.nan, height, top + 1, "too-few")
    t = np.arange(top + 1, dtype=float)
    fit = stats.linregress(t, -height[: top + 1].astype(float))
    return Front(float(fit.slope), float(fit.rvalue**2), height, top + 1, "ok")


def band_waves(
    rho,
    bands,
    intervals,
    block=20,
    lags=10,
    coherence_lag=10,
    min_blocks=60,
    nperseg=512,
    fit=(5 / 512, 0.05),
):
    """Waves in bands of rows on the flowing stretches of one run.

    Parameters
    ----------
    rho : array_like, shape (T, H)
        Row densities at every step.
    bands : sequence of (first, last) row pairs
        Each band ``rho[:, first:last]`` is treated as an open column.
    intervals : list of (start, end, clogged)
        Flowing stretches (:func:`flowing_intervals`); each one of at least ``min_blocks``
        blocks of ``block`` steps is measured, and its numbers are weighted by its length.
    block, lags, coherence_lag
        The pipe's protocol: block means over ``block`` steps, ridge speed over lags 1..``lags``
        blocks, coherence after ``coherence_lag`` blocks.
    nperseg, fit
        Welch segment (steps) and fit range (cycles per step) of the spectrum exponent of the
        band's mean density (unblocked).

    Returns
    -------
    list of dict
        Per band: ``velocity`` (rows per step, negative = upward), ``amplitude`` (standard
        deviation of the block-mean density about each row's mean), ``coherence``, ``alpha``,
        ``steps`` (flowing steps measured); NaN where no stretch is long enough.
    """
    x = np.asarray(rho, dtype=float)
    out = []
    for first, last in bands:
        acc = {k: [] for k in ("velocity", "amplitude", "coherence", "alpha")}
        wts = []
        for a, b, _ in intervals:
            n = (b - a) // block
            if n < min_blocks:
                continue
            seg = x[a : a + n * block, first:last]
            xb = seg.reshape(n, block, -1).mean(axis=1)
            if not np.any(xb.std(axis=0) > 0):
                continue
            v = wave_velocity(xb, lags=lags, periodic=False, dt=block)
            acc["velocity"].append(v.velocity)
            acc["amplitude"].append(float(np.sqrt(np.mean((xb - xb.mean(axis=0)) ** 2))))
            shift = abs(v.velocity) * coherence_lag * block
            acc["coherence"].append(
                ridge_coherence(
                    xb, lag=coherence_lag, velocity=v.velocity, periodic=False, dt=block
                )
                if np.isfinite(shift) and shift < xb.shape[1] - 2
                else np.nan  # pattern left the band
            )
            if n * block >= nperseg:
                f, p = power_spectrum(seg.mean(axis=1), nperseg=nperseg)
                acc["alpha"].append(spectrum_exponent(f, p, fmin=fit[0], fmax=fit[1]).alpha)
            else:
                acc["alpha"].append(np.nan)
            wts.append(n * block)
        row = {"steps": int(sum(wts))}
        for k, vals in acc.items():
            v = np.asarray(vals, dtype=float)
            w = np.asarray(wts, dtype=float)
            ok = np.isfinite(v)
            row[k] = float(np.average(v[ok], weights=w[ok])) if ok.any() else np.nan
        out.append(row)
    return out


def poisson_rate_ci(k, exposure, confidence=0.95) -> tuple[float, float, float]:
    """Rate ``k / exposure`` of a Poisson count with its exact (Garwood, chi-square) interval."""
    a = 1 - confidence
    k = int(k)
    if exposure <= 0:
        return np.nan, np.nan, np.nan
    lo = stats.chi2.ppf(a / 2, 2 * k) / 2 if k > 0 else 0.0
    hi = stats.chi2.ppf(1 - a / 2, 2 * k + 2) / 2
    return k / exposure, float(lo / exposure), float(hi / exposure)


class LogisticGoF(NamedTuple):
    """Goodness of fit of a logistic jam curve (:func:`logistic_gof`)."""

    status: str  # "ok", or why there is no test: the fit's own status ("separated", ...)
    deviance: float  # grouped deviance against the saturated model
    pearson: float  # Pearson chi-square of the grouped counts
    dof: int  # densities - 2
    p_deviance_chi2: float  # chi-square(dof) tail of the deviance (asymptotic)
    p_pearson_chi2: float  # chi-square(dof) tail of the Pearson statistic (asymptotic)
    p_value: float  # parametric bootstrap of the deviance (the test to read)
    n_resamples: int  # replicates with a finite refit (those the p-value is over)


def logistic_gof(density, jammed, n_resamples=1000, seed=0) -> LogisticGoF:
    """Goodness of fit of ``P(jam | rho) = 1 / (1 + exp(-(rho - rho_c) / w))`` to per-run
    outcomes: :func:`lga.analysis.transition.logistic_gof` (grouped deviance and Pearson statistic,
    their asymptotic chi-square tails, and the parametric-bootstrap p to read) as a
    :class:`LogisticGoF`, whose ``n_resamples`` is the number of replicates with a finite refit.

    The numbers are those of ``lga.analysis.transition.logistic_gof``, which returns a dict (as
    ``critical_density``, whose tables use its keys); only the names change, to the ones of
    the interplay tables: ``df`` -> ``dof``, ``p`` -> ``p_value``, ``n_replicates`` ->
    ``n_resamples`` (``status``, ``deviance``, ``pearson``, ``p_deviance_chi2`` and
    ``p_pearson_chi2`` keep theirs).
    """
    g = stats_logistic_gof(density, jammed, n_resamples, seed)
    return LogisticGoF(
        g["status"],
        g["deviance"],
        g["pearson"],
        g["df"],
        g["p_deviance_chi2"],
        g["p_pearson_chi2"],
        g["p"],
        g["n_replicates"],
    )
