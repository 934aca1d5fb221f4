"""Discharge of a silo or hopper: the steady-flow window, the discharge rate, the Beverloo law.

* :func:`plateau_window` finds the steady-discharge window of outflow traces from the data: the
  longest stretch on which the smoothed outflow (the slope of the cumulative outflow over a
  fixed number of steps) stays within a relative band, after the start-up transient and before
  the fill runs out;
* :func:`discharge_rate` gives the mean rate ``Q`` on that window per run and across runs with a
  bootstrap CI over seeds;
* :func:`fit_beverloo` fits the 2-D Beverloo law ``Q = C (D - k)^beta`` to ``Q`` against the outlet
  width ``D``, with ``beta`` free and with ``beta = 3/2``, bootstrap CIs over seeds, and an AIC
  comparison of the two.

Results are NamedTuples with ``status`` / ``method`` fields (as :class:`lga.analysis.stats.CI`
is), bootstraps are reproducible from ``seed``, and degenerate traces give labelled results
rather than NaN. Inputs are checked with :mod:`lga.analysis.stats`' validators.

Only numpy, scipy and pandas are imported.
"""

from __future__ import annotations

import math
import warnings
from collections import deque
from typing import NamedTuple

import numpy as np
import pandas as pd
from scipy import optimize, stats

from lga.analysis.stats import check_confidence, check_resamples, mean_ci

__all__ = [
    "BeverlooFit",
    "BeverlooResult",
    "DischargeRate",
    "Param",
    "Plateau",
    "discharge_rate",
    "fit_beverloo",
    "plateau_window",
]


# --------------------------------------------------------------------------------------------
# traces


def _trace_matrix(traces) -> np.ndarray:
    """Outflow as a (runs, steps) float array.

    Accepts a 1-D array (one run), a 2-D array (runs x steps) or a trace table with columns
    ``seed``, ``step``, ``outflow`` (one row per run and step). In a table, steps missing for a
    run (a run stopped early because nothing could change any more: empty or jammed for good)
    count as zero outflow.
    """
    if isinstance(traces, pd.DataFrame):
        for c in ("seed", "step", "outflow"):
            if c not in traces.columns:
                raise KeyError(
                    f"trace table has no column {c!r}; columns are {list(traces.columns)}"
                )
        wide = traces.pivot_table(
            index="seed", columns="step", values="outflow", aggfunc="sum", fill_value=0
        )
        x = wide.to_numpy(dtype=float)
    else:
        try:
            x = np.asarray(traces, dtype=float)
        except (TypeError, ValueError) as err:
            raise ValueError(f"outflow must be numeric: {err}") from None
        if x.ndim == 1:
            x = x[None, :]
        if x.ndim != 2:
            raise ValueError(f"outflow must be 1-D (one run) or 2-D (runs x steps); got {x.ndim}-D")
    if x.size == 0:
        raise ValueError("outflow is empty: need at least one run and one step")
    if not np.all(np.isfinite(x)):
        raise ValueError("outflow contains NaN or infinite values")
    if np.any(x < 0):
        raise ValueError("outflow must be >= 0 (particles leaving per step)")
    return x


class Plateau(NamedTuple):
    """Steady-discharge window found by :func:`plateau_window`.

    Attributes
    ----------
    start, stop : int
        The window as array indices ``[start, stop)`` along the steps (for a trace whose first
        row is step 1, steps ``start + 1`` to ``stop``).
    level : float
        Mean outflow per step over the window (mean of all runs).
    n_steps : int
        ``stop - start``.
    smooth : int
        Length of the running mean used.
    tol : float
        Relative tolerance of the band.
    status : str
        ``"ok"``; ``"no-flow"`` (no positive smoothed outflow: the whole trace, level 0);
        ``"too-short"`` (fewer than ``2 * smooth`` steps: the whole trace, no transient can be
        told apart).
    """

    start: int
    stop: int
    level: float
    n_steps: int
    smooth: int
    tol: float
    status: str


def _longest_banded(s: np.ndarray, ratio: float) -> tuple[int, int]:
    """Longest [i, j] with min(s[i..j]) > 0 and max <= ratio * min (earliest on ties).

    Two pointers with monotone deques of the running max and min: the condition holds on every
    sub-interval of an interval where it holds, so for each right end the smallest admissible
    left end only moves right. O(len(s)).
    """
    best = (-1, -2)
    lo = 0
    qmax: deque[int] = deque()
    qmin: deque[int] = deque()
    for j, v in enumerate(s):
        if v <= 0:
            qmax.clear()
            qmin.clear()
            lo = j + 1
            continue
        while qmax and s[qmax[-1]] <= v:
            qmax.pop()
        qmax.append(j)
        while qmin and s[qmin[-1]] >= v:
            qmin.pop()
        qmin.append(j)
        while s[qmax[0]] > ratio * s[qmin[0]]:
            lo += 1
            if qmax[0] < lo:
                qmax.popleft()
            if qmin[0] < lo:
                qmin.popleft()
        if j - lo > best[1] - best[0]:
            best = (lo, j)
    return best


def _longest_run(mask: np.ndarray) -> tuple[int, int]:
    """First and last index of the longest run of True in ``mask`` (earliest on ties)."""
    m = np.concatenate(([False], mask, [False])).astype(np.int8)
    d = np.diff(m)
    starts, stops = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    j = int(np.argmax(stops - starts))
    return int(starts[j]), int(stops[j]) - 1


def plateau_window(outflow_per_step_per_run, smooth=None, tol=0.1) -> Plateau:
    """Steady-discharge window of outflow traces, found from the data.

    Rule (exactly):

    1. ``x`` = the outflow per step averaged over the runs (one window for all runs of a
       sweep point; they share the protocol).
    2. ``q[i] = mean(x[i : i + smooth])``, ``i = 0 .. T - smooth``: the slope of the cumulative
       outflow over ``smooth`` steps, attributed to the central step ``i + (smooth - 1) // 2``.
    3. Level: find the longest run of consecutive ``q`` that are all positive and fit in some
       common band ``L (1 +- tol)``, i.e. ``max(q) <= r min(q)`` with ``r = (1 + tol) /
       (1 - tol)`` (exact, O(T), earliest on ties); ``L`` = the median of ``q`` on it (the
       lower median, an observed value).
    4. Window: the longest run of consecutive ``q`` with ``|q - L| <= tol L`` (earliest on
       ties): the part of the cumulative outflow curve that is a straight line of slope ``L``
       to within ``tol``. Its central steps ``[i0 + h, i1 + h + 1)``, ``h = (smooth - 1) // 2``,
       are the window.

    Step 3 only fixes the level (it does not depend on a hand-picked value); step 4 centres
    the band on it. The start-up ramp and the final decay are excluded from the point where
    the smoothed outflow has fallen more than ``tol`` below the plateau level: the window can
    reach into a transient only as far as the outflow stays within ``tol`` of ``L``, so the
    rate measured on it is biased by less than ``tol`` times the fraction of such steps.

    Parameters
    ----------
    outflow_per_step_per_run : array_like or pandas.DataFrame
        Outflow per step: 1-D (one run), 2-D (runs x steps) or a trace table with ``seed``,
        ``step``, ``outflow``.
    smooth : int, optional
        Running-mean length; default ``max(1, T // 50)``. It sets the noise that the band must
        accommodate: relative noise of ``q`` is about ``1 / sqrt(Q * smooth * runs)`` for
        Poisson-like outflow.
    tol : float, optional
        Relative half-width of the band, in (0, 1).

    Returns
    -------
    Plateau

    Raises
    ------
    ValueError
        If the traces are empty, negative or not finite, or ``smooth`` / ``tol`` are out of
        range.
    """
    x_runs = _trace_matrix(outflow_per_step_per_run)
    T = x_runs.shape[1]
    tol = float(tol)
    if not 0.0 < tol < 1.0:
        raise ValueError(f"tol must be in (0, 1); got {tol!r}")
    w = max(1, T // 50) if smooth is None else smooth
    if int(w) != w or w < 1:
        raise ValueError(f"smooth must be a positive integer; got {smooth!r}")
    w = int(w)
    x = x_runs.mean(axis=0)
    if T < 2 * w:
        return Plateau(0, T, float(x.mean()), T, w, tol, "too-short")
    c = np.concatenate(([0.0], np.cumsum(x)))
    q = (c[w:] - c[:-w]) / w
    q = np.where(q > 1e-12 * max(1.0, float(q.max())), q, 0.0)  # rounding residue of cumsum
    i0, i1 = _longest_banded(q, (1.0 + tol) / (1.0 - tol))
    if i0 < 0:
        return Plateau(0, T, 0.0, T, w, tol, "no-flow")
    level = float(np.quantile(q[i0 : i1 + 1], 0.5, method="lower"))
    i0, i1 = _longest_run(np.abs(q - level) <= tol * level)
    h = (w - 1) // 2
    start, stop = i0 + h, i1 + h + 1
    return Plateau(start, stop, float(x[start:stop].mean()), stop - start, w, tol, "ok")


class DischargeRate(NamedTuple):
    """Result of :func:`discharge_rate`.

    Attributes
    ----------
    Q : float
        Mean over runs of the per-run mean outflow per step on the plateau.
    low, high : float
        Bootstrap confidence interval over runs (seeds).
    method : str
        From :func:`lga.analysis.stats.mean_ci`: ``"bootstrap-bca"``, ``"bootstrap-percentile"``,
        ``"degenerate"`` or ``"single"``.
    per_run : numpy.ndarray
        The rate of each run on the window.
    plateau : Plateau
        The window used (common to all runs).
    n_runs : int
    """

    Q: float
    low: float
    high: float
    method: str
    per_run: np.ndarray
    plateau: Plateau
    n_runs: int


def discharge_rate(
    traces, smooth=None, tol=0.1, confidence=0.95, n_resamples=2000, seed=0
) -> DischargeRate:
    """Steady discharge rate per run and across seeds, with a bootstrap CI over seeds.

    The window is :func:`plateau_window` of all runs together (one window, so that every run is
    measured over the same steps); each run's rate is its mean outflow per step on it, and the
    interval is :func:`lga.analysis.stats.mean_ci` of the per-run rates (runs resampled with
    replacement).

    Parameters
    ----------
    traces : array_like or pandas.DataFrame
        Outflow per step, as for :func:`plateau_window`.
    smooth, tol : optional
        Passed to :func:`plateau_window`.
    confidence, n_resamples, seed : optional
        Passed to :func:`lga.analysis.stats.mean_ci`.

    Returns
    -------
    DischargeRate
    """
    x = _trace_matrix(traces)
    win = plateau_window(x, smooth=smooth, tol=tol)
    per_run = x[:, win.start : win.stop].mean(axis=1)
    ci = mean_ci(per_run, confidence=confidence, n_resamples=n_resamples, seed=seed)
    return DischargeRate(
        float(ci.estimate), float(ci.low), float(ci.high), ci.method, per_run, win, x.shape[0]
    )


# --------------------------------------------------------------------------------------------
# Beverloo law


class Param(NamedTuple):
    """A fitted parameter: estimate, bootstrap percentile interval and bootstrap s.e."""

    estimate: float
    low: float
    high: float
    se: float
    method: str


class BeverlooFit(NamedTuple):
    """One fit of ``Q = C (D - k)^beta`` (:func:`fit_beverloo`).

    Attributes
    ----------
    C, k, beta : Param
        Parameters; for the fixed-exponent fit ``beta`` has zero width and method ``"fixed"``.
    chi2 : float
        ``sum ((Q_mean - model) / se)^2`` over widths.
    dof : int
        ``n_widths - n_params``.
    n_params : int
    aic : float
        ``chi2 + 2 n_params``.
    beta_fixed : bool
    n_failed : int
        Bootstrap replicates whose fit did not converge (left out of the intervals).
    pvalue : float
        Goodness of fit: ``P(chi2_dof >= chi2)`` (``scipy.stats.chi2.sf``); NaN at ``dof = 0``.
    rejected : bool
        ``pvalue < 1 - confidence``: the data reject the model, so the intervals of its
        parameters are not confidence intervals of anything (report the rejection instead).
    """

    C: Param
    k: Param
    beta: Param
    chi2: float
    dof: int
    n_params: int
    aic: float
    beta_fixed: bool
    n_failed: int
    pvalue: float = math.nan
    rejected: bool = False


class BeverlooResult(NamedTuple):
    """Result of :func:`fit_beverloo`.

    Attributes
    ----------
    free, fixed : BeverlooFit
        ``beta`` free, and ``beta = beta_fixed`` (3/2 by default).
    delta_aic : float
        ``fixed.aic - free.aic``: positive favours the free exponent.
    preferred : str
        ``"free"`` or ``"fixed"``, whichever has the smaller AIC.
    f_stat, f_pvalue : float or None
        Nested-model F-test of ``beta = beta_fixed``: ``F = (chi2_fixed - chi2_free) /
        (chi2_free / (n - 3))`` on ``(1, n - 3)`` degrees of freedom; ``None`` with 3 widths
        (no residual degree of freedom).
    n_widths : int
        Widths fitted (those ``<= max_width``).
    weighting : str
        ``"se"`` (weights ``1 / se^2`` of the per-width means), ``"se-floored"`` (some width
        had ``se = 0``, replaced by the smallest positive ``se``) or ``"unweighted"`` (every
        ``se`` was 0).
    """

    free: BeverlooFit
    fixed: BeverlooFit
    delta_aic: float
    preferred: str
    f_stat: float | None
    f_pvalue: float | None
    n_widths: int
    weighting: str
    n_excluded: int = 0


def _beverloo(D, C, k, beta):
    return C * np.power(np.maximum(D - k, 1e-300), beta)


def _sigma(per_width):
    means = np.array([v.mean() for v in per_width])
    se = np.array([v.std(ddof=1) / math.sqrt(v.size) for v in per_width])
    if np.all(se == 0):
        return means, np.ones_like(se), "unweighted"
    if np.any(se == 0):
        return means, np.where(se > 0, se, se[se > 0].min()), "se-floored"
    return means, se, "se"


def _start(D, m, se, k_lo, k_hi, beta):
    """Starting values: the best log-log line over a grid of k (beta free or fixed)."""
    best = None
    ok = m > 0
    if ok.sum() < 2:
        return np.array(
            [max(float(m.mean()), 1e-12), 0.5 * (k_lo + k_hi), 1.0 if beta is None else beta]
        )
    for k in np.linspace(k_lo, k_hi, 41)[:-1]:
        L = np.log(D[ok] - k)
        y = np.log(m[ok])
        if beta is None:
            b, a = np.polyfit(L, y, 1)
            b = float(np.clip(b, 0.05, 9.0))
        else:
            b = beta
            a = float(np.mean(y - b * L))
        chi2 = float(np.sum(((m - _beverloo(D, math.exp(a), k, b)) / se) ** 2))
        if best is None or chi2 < best[0]:
            best = (chi2, np.array([math.exp(a), k, b]))
    return best[1]


def _fit_one(D, m, se, k_lo, k_hi, beta, p0=None, grid=True):
    """curve_fit of C (D - k)^beta (beta None = free); returns (params, chi2) or None.

    Starts from ``p0`` (if given) and from a grid start (always if ``grid``, else only when
    the fit from ``p0`` failed); the fit with the smaller chi2 is kept.
    """
    if beta is None:
        f = _beverloo
        lower, upper = [0.0, k_lo, 1e-3], [np.inf, k_hi, 10.0]
    else:

        def f(D, C, k):
            return _beverloo(D, C, k, beta)

        lower, upper = [0.0, k_lo], [np.inf, k_hi]
    best = None
    for s in [p0, None] if p0 is not None else [None]:
        if s is None:
            if best is not None and not grid:
                break
            s = _start(D, m, se, k_lo, k_hi, beta)
        s = np.array(s[: len(lower)], dtype=float)
        lo, hi = np.array(lower, dtype=float), np.array(upper, dtype=float)
        pad = 1e-9 * (1.0 + np.abs(np.where(np.isfinite(hi), hi, lo)))
        s = np.minimum(np.maximum(s, lo + pad), hi - pad)
        s[0] = max(s[0], 1e-12)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                p, _ = optimize.curve_fit(
                    f,
                    D,
                    m,
                    p0=s,
                    sigma=se,
                    absolute_sigma=True,
                    bounds=(lower, upper),
                    method="trf",
                    max_nfev=2000,
                )
        except (RuntimeError, ValueError):
            continue
        chi2 = float(np.sum(((m - f(D, *p)) / se) ** 2))
        if np.isfinite(chi2) and (best is None or chi2 < best[1]):
            best = (p, chi2)
    if best is None:
        return None
    p, chi2 = best
    if beta is not None:
        p = np.array([p[0], p[1], beta])
    return p, chi2


def fit_beverloo(
    width,
    Q_per_seed,
    beta_fixed=1.5,
    k_bounds=None,
    n_resamples=500,
    confidence=0.95,
    seed=0,
    max_width=None,
) -> BeverlooResult:
    """Fit the Beverloo law ``Q = C (D - k)^beta`` to discharge rates against outlet width.

    Two fits by weighted least squares (``scipy.optimize.curve_fit``, trust-region reflective
    with bounds, ``absolute_sigma=True``) of the per-width mean rate with ``sigma`` its standard
    error across seeds: ``beta`` free (``C``, ``k``, ``beta``) and ``beta = beta_fixed``
    (``C``, ``k``; 3/2 is the 2-D Beverloo exponent). ``k`` is bounded by ``k_bounds``
    (default ``[-max(D), min(D))``: the effective width ``D - k`` stays positive at every
    measured width), ``C >= 0`` and ``0.001 <= beta <= 10``.

    Intervals: a bootstrap over seeds; each replicate resamples the seeds with replacement
    within each width, recomputes the means and standard errors, and refits both models (from
    the full-data estimate, falling back to a grid start). ``low``/``high`` are percentile
    intervals of the replicate estimates (widened if needed to contain the estimate), ``se``
    their standard deviation.

    Comparison: ``AIC = chi2 + 2 p`` on the weighted residuals (``p`` = 3 free, 2 fixed; with
    known ``sigma`` the Gaussian ``-2 ln L`` is ``chi2`` plus a constant shared by the two
    fits); also the nested F-test of ``beta = beta_fixed``. Goodness of fit of each model:
    the chi-square test of its ``chi2`` on ``dof`` degrees of freedom (valid because the
    weights are the standard errors of the means); a model with ``p < 1 - confidence`` is
    flagged ``rejected``, and then its bootstrap intervals say how the best (wrong) curve moves
    with the seeds, not where a true parameter lies.

    Parameters
    ----------
    width : array_like of float
        Distinct outlet widths ``D``, at least 3.
    Q_per_seed : sequence of array_like, or 2-D array
        For each width, the discharge rates of its seeds (e.g. :attr:`DischargeRate.per_run`),
        at least 2 each; a 2-D array is read as widths x seeds.
    beta_fixed : float, optional
        Exponent of the fixed fit.
    k_bounds : (float, float), optional
        Bounds of ``k``; the upper one must be below ``min(D)``.
    n_resamples : int, optional
        Bootstrap replicates.
    confidence : float, optional
        Level of the intervals.
    seed : int, numpy.random.Generator or numpy.random.SeedSequence, optional
        Seed of the bootstrap.
    max_width : float, optional
        Fit only the widths ``D <= max_width`` (e.g. those the container's walls do not limit);
        the others are counted in ``n_excluded``. Default: every width.

    Returns
    -------
    BeverlooResult

    Raises
    ------
    ValueError
        With fewer than 3 distinct widths (the free fit has 3 parameters), fewer than 2 seeds
        at a width (no standard error, nothing to resample), repeated widths, non-finite
        values, or invalid bounds.
    """
    D = np.asarray(width, dtype=float).ravel()
    if D.size == 0 or not np.all(np.isfinite(D)):
        raise ValueError("width must be a non-empty array of finite numbers")
    if np.unique(D).size != D.size:
        raise ValueError("width must hold distinct widths (pool the seeds of a repeated width)")
    if D.size < 3:
        raise ValueError(
            "fit_beverloo needs at least 3 distinct outlet widths to fit C, k and beta "
            f"(got {D.size})"
        )
    if isinstance(Q_per_seed, np.ndarray) and Q_per_seed.ndim == 2:
        per_width = [np.asarray(r, dtype=float) for r in Q_per_seed]
    else:
        per_width = [np.asarray(v, dtype=float).ravel() for v in Q_per_seed]
    if len(per_width) != D.size:
        raise ValueError(f"Q_per_seed has {len(per_width)} widths, width has {D.size}")
    n_excluded = 0
    if max_width is not None:
        keep = D <= float(max_width)
        n_excluded = int((~keep).sum())
        D = D[keep]
        per_width = [v for v, k in zip(per_width, keep, strict=True) if k]
        if D.size < 3:
            raise ValueError(
                f"fit_beverloo needs at least 3 distinct outlet widths <= max_width = "
                f"{max_width} (got {D.size})"
            )
    for d, v in zip(D, per_width, strict=True):
        if v.size < 2:
            raise ValueError(
                f"fit_beverloo needs at least 2 seeds per width (standard error and bootstrap); "
                f"width {d} has {v.size}"
            )
        if not np.all(np.isfinite(v)):
            raise ValueError(f"Q_per_seed at width {d} contains NaN or infinite values")
    conf = check_confidence(confidence)
    B = check_resamples(n_resamples)
    beta_fixed = float(beta_fixed)
    if not 0 < beta_fixed <= 10:
        raise ValueError(f"beta_fixed must be in (0, 10]; got {beta_fixed!r}")
    order = np.argsort(D)
    D = D[order]
    per_width = [per_width[i] for i in order]
    d_min, d_max = float(D[0]), float(D[-1])
    if k_bounds is None:
        k_lo, k_hi = -d_max, d_min - 1e-6 * max(1.0, d_max - d_min)
    else:
        k_lo, k_hi = (float(v) for v in k_bounds)
        if not (np.isfinite(k_lo) and np.isfinite(k_hi) and k_lo < k_hi < d_min):
            raise ValueError(f"k_bounds must be finite with low < high < min(width) = {d_min}")
    n = int(D.size)

    m, se, weighting = _sigma(per_width)
    fits = {}
    for name, beta in (("fixed", beta_fixed), ("free", None)):
        p0 = None
        if name == "free":  # start the free fit also from the fixed one: chi2_free <= chi2_fixed
            p0 = fits["fixed"][0]
        r = _fit_one(D, m, se, k_lo, k_hi, beta, p0)
        if r is None:  # pragma: no cover - the grid start always gives a finite fit
            raise RuntimeError(f"Beverloo fit ({name} beta) did not converge")
        fits[name] = r

    rng = np.random.default_rng(seed)
    boot = {"free": [], "fixed": []}
    failed = {"free": 0, "fixed": 0}
    for _ in range(B):
        sample = [v[rng.integers(0, v.size, v.size)] for v in per_width]
        mb, seb, _ = _sigma(sample)
        for name, beta in (("fixed", beta_fixed), ("free", None)):
            r = _fit_one(D, mb, seb, k_lo, k_hi, beta, fits[name][0], grid=False)
            if r is None:
                failed[name] += 1
            else:
                boot[name].append(r[0])

    alpha = 1.0 - conf

    def params(name):
        est = fits[name][0]
        arr = np.array(boot[name]) if boot[name] else np.empty((0, 3))
        out = []
        for j in range(3):
            e = float(est[j])
            if name == "fixed" and j == 2:
                out.append(Param(e, e, e, 0.0, "fixed"))
            elif arr.shape[0] >= 2:
                lo, hi = np.quantile(arr[:, j], [alpha / 2, 1 - alpha / 2])
                sd = float(arr[:, j].std(ddof=1))
                out.append(
                    Param(e, float(min(lo, e)), float(max(hi, e)), sd, "bootstrap-percentile")
                )
            else:  # pragma: no cover - every replicate failed
                out.append(Param(e, e, e, 0.0, "no-bootstrap"))
        return out

    results = {}
    for name, k_par in (("free", 3), ("fixed", 2)):
        C, k, beta = params(name)
        chi2 = fits[name][1]
        dof = n - k_par
        pval = float(stats.chi2.sf(chi2, dof)) if dof > 0 else math.nan
        results[name] = BeverlooFit(
            C,
            k,
            beta,
            float(chi2),
            n - k_par,
            k_par,
            float(chi2 + 2 * k_par),
            name == "fixed",
            failed[name],
            pval,
            bool(dof > 0 and pval < alpha),
        )
    free, fixed = results["free"], results["fixed"]
    delta = fixed.aic - free.aic
    if n > 3:
        dchi = max(0.0, fixed.chi2 - free.chi2)
        if free.chi2 > 0:
            f_stat = dchi / (free.chi2 / (n - 3))
            f_p = float(stats.f.sf(f_stat, 1, n - 3))
        else:  # exact free fit: any misfit of the fixed one is infinitely significant
            f_stat, f_p = (math.inf, 0.0) if dchi > 0 else (0.0, 1.0)
    else:
        f_stat = f_p = None
    return BeverlooResult(
        free,
        fixed,
        float(delta),
        "free" if delta > 0 else "fixed",
        None if f_stat is None else float(f_stat),
        f_p,
        n,
        weighting,
        n_excluded,
    )
