"""Avalanches between clogs: the records of the recirculating protocol, their sizes, and the
law of the mean size in the outlet width.

The avalanche table of a run (``lga.sim`` ``avalanches``: one row per clog) lists only the
avalanches that ended in a clog. This module

* :func:`avalanche_records`: turns it into one row per avalanche with its flowing time, drops
  the first avalanche of each run (the discharge of the fresh fill: the grains below the first
  arch leave anyway) and the failed pulses (size 0), and adds the avalanche still flowing when
  the run ends as a *censored* record (its size and time so far), so that long avalanches are
  not lost at the widths where few clogs happen;
* :func:`censored_mean_size`: the mean size as total particles over clogs (the renewal-reward
  estimate, consistent whatever the size distribution, censored records included) with a
  bootstrap interval;
* :func:`fit_avalanche_tail`, :func:`mean_size` and :func:`scaled_size_histograms`: avalanche
  sizes (grains out between clogs): the exponential tail rate, the mean with a bootstrap CI,
  and histograms of ``s / <s>`` on common bins for the collapse (Janda et al., EPL 84, 44002,
  2008);
* :func:`compare_size_laws`: ``<s>`` against ``D``, ``ln <s> = a + c D^2`` (no critical width)
  against the divergence ``<s> = A (D_c - D)^(-gamma)``, compared by AIC;
* :func:`fit_size_laws`: ``ln <s> = a + c D^n`` with ``n`` free (profile likelihood interval),
  the same with ``n = 2`` (Thomas and Durian 2015: no critical width in 2-D) and ``n = 1``,
  and the divergence ``A (D_c - D)^-gamma`` (Zuriguel et al. 2005), each with its chi-square
  goodness of fit, the nested tests of ``n = 2`` and ``n = 1`` against ``n`` free, and AIC.

Results are NamedTuples (the records and histograms DataFrames) whose ``status`` / ``method``
fields say how each number was made; bootstraps are reproducible from ``seed``. The profile
intervals are :func:`lga.analysis.profile.profile_interval`'s. Only numpy, scipy and pandas are
imported.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np
import pandas as pd
from scipy import stats

from lga.analysis.profile import profile_interval
from lga.analysis.stats import CI, as_finite_1d, check_confidence, check_same_length, mean_ci

__all__ = [
    "LawFit",
    "SizeLaw",
    "SizeLawComparison",
    "TailFit",
    "avalanche_records",
    "censored_mean_size",
    "compare_size_laws",
    "fit_avalanche_tail",
    "fit_size_laws",
    "mean_size",
    "scaled_size_histograms",
]


# --------------------------------------------------------------------------------------------
# the records of a run


def avalanche_records(av: pd.DataFrame, exits: dict, steps: int) -> pd.DataFrame:
    """One row per avalanche of the runs of one point, fresh fill and failed pulses left out.

    Parameters
    ----------
    av : DataFrame
        The avalanche table (columns ``seed``, ``index``, ``size``, ``last_exit_step``,
        ``break_step``, ``restart_step``; docs/outputs.md).
    exits : dict
        Total particles that left in each run, by seed (the summary's ``exits``); seeds with no
        row in ``av`` never clogged.
    steps : int
        Steps of each run.

    Returns
    -------
    DataFrame
        ``seed``, ``index`` (of the clog ending it; -1 for the censored one), ``size``, ``time``
        (flowing steps: from the first exit after the previous break to the last exit before
        the clog, inclusive; for the censored one up to the end of the run), ``clogged`` (False:
        censored, still flowing at the end). Avalanches that follow a failed pulse have size 0
        and are left out, as is everything of a run that never clogged (its only avalanche is
        the fresh fill's); ``attrs`` holds ``failed_pulses`` and ``runs_without_clog``.
    """
    rows = []
    failed = 0
    no_clog = 0
    for seed, total in exits.items():
        g = av[av["seed"] == seed].sort_values("index")
        if g.empty:
            no_clog += 1
            continue
        size = g["size"].to_numpy(dtype=np.int64)
        last = g["last_exit_step"].to_numpy(dtype=np.int64)
        restart = g["restart_step"].to_numpy(dtype=np.int64)
        idx = g["index"].to_numpy(dtype=np.int64)
        for i in range(1, size.size):
            if size[i] == 0 or restart[i - 1] < 0:
                failed += 1
                continue
            rows.append(
                (int(seed), int(idx[i]), int(size[i]), int(last[i] - restart[i - 1] + 1), True)
            )
        tail = int(total) - int(size.sum())
        if tail < 0:
            raise ValueError(f"seed {seed}: exits {total} below the avalanche sizes {size.sum()}")
        if restart[-1] >= 0 and tail > 0:
            rows.append((int(seed), -1, tail, int(steps - restart[-1] + 1), False))
    out = pd.DataFrame(rows, columns=["seed", "index", "size", "time", "clogged"])
    out.attrs.update(failed_pulses=failed, runs_without_clog=no_clog)
    return out


def censored_mean_size(size, clogged, confidence=0.95, n_resamples=2000, seed=0) -> CI:
    """Mean avalanche size ``sum(size) / number of clogs``, censored avalanches included.

    In a stationary sequence of avalanches (a renewal process) the particles that pass per clog
    converge to the mean size whatever its distribution; a censored avalanche adds its particles
    but no clog. Interval: ``scipy.stats.bootstrap`` (BCa; percentile if BCa is undefined) over
    the avalanches, size and clog flag resampled together. NaN without a clog.
    """
    s = np.asarray(size, dtype=float)
    e = np.asarray(clogged, dtype=bool).astype(float)
    if s.shape != e.shape:
        raise ValueError("size and clogged must have the same length")
    if e.sum() == 0:
        return CI(float("nan"), float("nan"), float("nan"), "no-clog")
    est = float(s.sum() / e.sum())
    if e.sum() < 2 or s.size < 3:
        return CI(est, est, est, "single")

    def stat(a, b, axis=-1):
        return a.sum(axis=axis) / np.maximum(b.sum(axis=axis), 1)

    for method in ("BCa", "percentile"):
        try:
            r = stats.bootstrap(
                (s, e),
                stat,
                paired=True,
                vectorized=True,
                confidence_level=confidence,
                n_resamples=int(n_resamples),
                method=method,
                random_state=seed,
            )
        except Exception:  # pragma: no cover - BCa undefined on degenerate samples
            continue
        lo, hi = float(r.confidence_interval.low), float(r.confidence_interval.high)
        if np.isfinite(lo) and np.isfinite(hi):
            return CI(est, min(lo, est), max(hi, est), method)
    return CI(est, est, est, "degenerate")  # pragma: no cover


# --------------------------------------------------------------------------------------------
# the size distribution: exponential tail, mean, scaled histograms


class TailFit(NamedTuple):
    """Exponential tail of the avalanche-size distribution (:func:`fit_avalanche_tail`).

    Attributes
    ----------
    rate : float
        Decay rate ``lambda`` of ``n(s) ~ exp(-lambda s)`` for ``s >= s_min``; for
        ``status == "all-at-s-min"`` its lower confidence bound (the MLE is infinite).
    low, high : float
        Confidence interval of ``rate`` (``high = inf`` for ``"all-at-s-min"``).
    mean_excess : float
        ``mean(s - s_min)`` over the tail.
    s_min : float
        Lower end of the tail.
    n_tail : int
        Sizes ``>= s_min``.
    discrete : bool
        Whether the discrete (geometric) or continuous shifted exponential was fitted.
    status : str
        ``"ok"`` or ``"all-at-s-min"`` (every tail size equals ``s_min``).
    method : str
        ``"negative-binomial-exact"``, ``"chi-square-exact"`` or
        ``"negative-binomial-exact-bound"``; see :func:`fit_avalanche_tail`.
    """

    rate: float
    low: float
    high: float
    mean_excess: float
    s_min: float
    n_tail: int
    discrete: bool
    status: str
    method: str


def fit_avalanche_tail(sizes, s_min=1, discrete=True, confidence=0.95) -> TailFit:
    """Maximum-likelihood exponential tail of avalanche sizes, with an exact interval.

    Discrete (default; sizes are whole grains): ``P(s) = (1 - e^-lambda) e^(-lambda (s - s_min))``
    for integers ``s >= s_min``, i.e. ``s - s_min`` is geometric with success probability
    ``p = 1 - e^-lambda``. With ``n`` tail sizes and excess sum ``S = sum (s - s_min)`` the MLE
    is ``lambda = log(1 + 1 / m)``, ``m = S / n``. ``S`` is negative binomial, which gives the
    exact (Clopper-Pearson-type) interval ``p_low = Beta_{alpha/2}(n, S + 1)``,
    ``p_high = Beta_{1 - alpha/2}(n, S)``, mapped through ``lambda = -log(1 - p)``.

    Continuous (``discrete=False``): ``p(s) = lambda e^(-lambda (s - s_min))``; MLE
    ``lambda = n / S`` and the exact interval ``chi2_{alpha/2}(2n) / (2S) <= lambda <=
    chi2_{1 - alpha/2}(2n) / (2S)``.

    If every tail size equals ``s_min`` (``S = 0``) the MLE is infinite; ``rate`` and ``low``
    are then the exact lower bound ``-log(1 - (alpha/2)^(1/n))`` of the discrete model (sizes
    are integers, so it applies to both), ``high = inf``, ``status = "all-at-s-min"``.

    Parameters
    ----------
    sizes : array_like
        Avalanche sizes (integers >= 0 if ``discrete``).
    s_min : float, optional
        Start of the tail; sizes below it are ignored.
    discrete : bool, optional
        Fit the geometric (discrete) or the continuous shifted exponential.
    confidence : float, optional
        Confidence level in (0, 1).

    Raises
    ------
    ValueError
        If ``sizes`` is empty, not finite, negative or (``discrete``) not whole numbers, or
        no size is ``>= s_min``.
    """
    s = as_finite_1d(sizes, "sizes")
    conf = check_confidence(confidence)
    alpha = 1.0 - conf
    if np.any(s < 0):
        raise ValueError("sizes must be >= 0")
    if discrete and np.any(s != np.round(s)):
        raise ValueError("sizes must be whole numbers for the discrete fit (discrete=True)")
    s_min = float(s_min)
    tail = s[s >= s_min]
    if tail.size == 0:
        raise ValueError(f"no size is >= s_min = {s_min}: the tail is empty")
    n = int(tail.size)
    excess = tail - s_min
    S = float(excess.sum())
    m = S / n
    if S == 0:
        lo = -math.log1p(-((alpha / 2) ** (1.0 / n)))
        return TailFit(
            lo,
            lo,
            math.inf,
            0.0,
            s_min,
            n,
            bool(discrete),
            "all-at-s-min",
            "negative-binomial-exact-bound",
        )
    if discrete:
        rate = math.log1p(1.0 / m)
        p_low = stats.beta.ppf(alpha / 2, n, S + 1)
        p_high = stats.beta.ppf(1 - alpha / 2, n, S)
        low, high = -math.log1p(-p_low), -math.log1p(-p_high)
        method = "negative-binomial-exact"
    else:
        rate = n / S
        low = stats.chi2.ppf(alpha / 2, 2 * n) / (2 * S)
        high = stats.chi2.ppf(1 - alpha / 2, 2 * n) / (2 * S)
        method = "chi-square-exact"
    return TailFit(
        float(rate),
        float(min(low, rate)),
        float(max(high, rate)),
        float(m),
        s_min,
        n,
        bool(discrete),
        "ok",
        method,
    )


def mean_size(sizes, confidence=0.95, n_resamples=2000, seed=0) -> CI:
    """Mean avalanche size ``<s>`` with a bootstrap CI (:func:`lga.analysis.stats.mean_ci`: BCa)."""
    return mean_ci(sizes, confidence=confidence, n_resamples=n_resamples, seed=seed)


def _groups(sizes_by_group, by, column):
    if isinstance(sizes_by_group, pd.DataFrame):
        if by is None:
            raise ValueError("pass by= (the grouping column) with a DataFrame")
        for c in (by, column):
            if c not in sizes_by_group.columns:
                raise KeyError(f"no column {c!r}; columns are {list(sizes_by_group.columns)}")
        return [(k, g[column].to_numpy()) for k, g in sizes_by_group.groupby(by, sort=True)]
    if isinstance(sizes_by_group, Mapping):
        return list(sizes_by_group.items())
    raise TypeError("sizes_by_group must be a mapping {group: sizes} or a DataFrame")


def scaled_size_histograms(
    sizes_by_group, bins=20, x_max=None, by=None, column="size"
) -> pd.DataFrame:
    """Histograms of the scaled sizes ``x = s / <s>`` on common bins, one per group.

    If the size distributions of the groups (e.g. outlet widths) differ only in their scale,
    ``P(x)`` is the same for all of them (for exponential sizes, ``P(x) = exp(-x)``): the
    collapse of Janda et al. (2008).

    Parameters
    ----------
    sizes_by_group : mapping or pandas.DataFrame
        ``{group: sizes}``, or a table with one row per avalanche and columns ``by`` and
        ``column``.
    bins : int or array_like, optional
        Number of equal bins on ``[0, x_max]``, or the bin edges themselves.
    x_max : float, optional
        Upper end of the bins when ``bins`` is an int; default the largest scaled size.
    by, column : str, optional
        Grouping and size columns when ``sizes_by_group`` is a DataFrame.

    Returns
    -------
    pandas.DataFrame
        One row per group and bin: ``group``, ``bin_low``, ``bin_high``, ``x`` (bin centre),
        ``count``, ``density`` (``count / (n * bin width)``, an estimate of ``P(x)``),
        ``density_se`` (Poisson, ``sqrt(count) / (n * width)``), ``n`` (sizes in the group)
        and ``mean_size``. Groups whose mean size is 0 (every size 0) cannot be scaled and get
        ``count = 0`` rows with ``mean_size = 0``.

    Raises
    ------
    ValueError
        If a group is empty, holds negative or non-finite sizes, or the bins are invalid.
    """
    groups = []
    for key, v in _groups(sizes_by_group, by, column):
        s = as_finite_1d(v, f"sizes of group {key!r}")
        if np.any(s < 0):
            raise ValueError(f"sizes of group {key!r} must be >= 0")
        groups.append((key, s, float(s.mean())))
    if not groups:
        raise ValueError("no groups")
    if np.ndim(bins) == 0:
        nb = int(bins)
        if nb < 1 or nb != bins:
            raise ValueError(f"bins must be a positive integer or bin edges; got {bins!r}")
        if x_max is None:
            x_max = max((float(s.max()) / m for _, s, m in groups if m > 0), default=1.0)
        edges = np.linspace(0.0, float(x_max) if x_max > 0 else 1.0, nb + 1)
    else:
        edges = as_finite_1d(bins, "bins")
        if edges.size < 2 or np.any(np.diff(edges) <= 0):
            raise ValueError("bin edges must be at least two strictly increasing numbers")
    width = np.diff(edges)
    rows = []
    for key, s, m in groups:
        if m > 0:
            count, _ = np.histogram(s / m, bins=edges)
        else:
            count = np.zeros(width.size, dtype=np.int64)
        n = s.size
        rows.append(
            pd.DataFrame(
                {
                    "group": [key] * width.size,
                    "bin_low": edges[:-1],
                    "bin_high": edges[1:],
                    "x": 0.5 * (edges[:-1] + edges[1:]),
                    "count": count.astype(np.int64),
                    "density": count / (n * width),
                    "density_se": np.sqrt(count) / (n * width),
                    "n": np.int64(n),
                    "mean_size": m,
                }
            )
        )
    return pd.concat(rows, ignore_index=True)


# --------------------------------------------------------------------------------------------
# the mean size against the outlet width


class LawFit(NamedTuple):
    """One law fitted to ``<s>`` against ``D`` (:func:`compare_size_laws`).

    Attributes
    ----------
    name : str
        ``"exp-d2"`` (``<s> = exp(a + c D^2)``) or ``"divergence"``
        (``<s> = A (D_c - D)^(-gamma)``).
    params : dict[str, CI]
        Estimates with confidence intervals: ``a``, ``c`` or ``A``, ``gamma``, ``D_c``. The
        ``method`` of each CI says how it was made.
    chi2 : float
        Weighted residual sum of squares on ``ln <s>``.
    dof : int
        ``n_widths - n_params``.
    n_params : int
        Free parameters (2 or 3).
    aic, aicc : float
        ``chi2 + 2 k`` and ``aic + 2 k (k + 1) / (n - k - 1)`` (``inf`` when ``n - k - 1 <= 0``).
    status : str
        ``"ok"``; for the divergence also ``"no-divergence"`` (the best ``D_c`` is at the
        upper end of the search: the data do not call for a finite ``D_c``) or
        ``"at-lower-bound"`` (best ``D_c`` at the largest measured width).
    """

    name: str
    params: dict
    chi2: float
    dof: int
    n_params: int
    aic: float
    aicc: float
    status: str


class SizeLawComparison(NamedTuple):
    """Result of :func:`compare_size_laws`.

    Attributes
    ----------
    exp_law, divergence : LawFit
        The two fits.
    delta_aic : float
        ``divergence.aic - exp_law.aic``: positive favours ``exp(c D^2)``.
    preferred : str
        Name of the law with the smaller AIC.
    n_widths : int
    """

    exp_law: LawFit
    divergence: LawFit
    delta_aic: float
    preferred: str
    n_widths: int


def _wls(X: np.ndarray, y: np.ndarray, w: np.ndarray):
    """Weighted least squares: coefficients, chi2, covariance (known sigma)."""
    sw = np.sqrt(w)
    beta, *_ = np.linalg.lstsq(X * sw[:, None], y * sw, rcond=None)
    r = y - X @ beta
    chi2 = float(np.sum(w * r * r))
    return beta, chi2


def _aic(chi2: float, k: int, n: int) -> tuple[float, float]:
    aic = chi2 + 2.0 * k
    aicc = aic + 2.0 * k * (k + 1) / (n - k - 1) if n - k - 1 > 0 else math.inf
    return float(aic), float(aicc)


def _wald(est: float, se: float, z: float, method: str = "wald") -> CI:
    return CI(float(est), float(est - z * se), float(est + z * se), method)


def compare_size_laws(width, mean, se, confidence=0.95) -> SizeLawComparison:
    """Fit ``<s>(D)`` with ``exp(c D^2)`` and with a divergence at a finite ``D_c``; compare by AIC.

    The two laws that the clogging literature contrasts: Zuriguel et al. (2005) fitted a
    divergence ``<s> = A (D_c - D)^(-gamma)``, i.e. a critical width above which silos never
    clog; Janda et al. (2008) and Thomas & Durian (2015) found ``<s> ~ exp(c D^2)``, growing
    fast but finite at every ``D``. The divergence law (rather than a plain power ``A D^gamma``,
    which has no critical width) is the alternative fitted here, since it is the hypothesis
    the exponential law is meant to replace.

    Both are fitted by weighted least squares to ``y = ln <s>`` with the standard errors
    ``sigma_y = se / <s>`` (delta method), so both models describe the same data with the same
    weights and their Gaussian likelihoods share the constant ``sum ln(2 pi sigma^2)``:

    * ``ln <s> = a + c D^2``: linear; ``a``, ``c`` with Wald intervals from
      ``(X' W X)^-1`` (known ``sigma``).
    * ``ln <s> = ln A - gamma ln(D_c - D)``, ``D_c > max(D)``: linear in ``(ln A, gamma)`` for
      fixed ``D_c``, so ``D_c`` is found by minimising the profile ``chi2(D_c)`` (log-spaced
      grid of ``D_c - max(D)`` from ``1e-4`` to ``1e4`` times the width range, then a bounded
      scalar search). ``D_c`` gets the profile-likelihood interval
      ``{D_c : chi2(D_c) - chi2_min <= chi2_{1, confidence}}`` (``high = inf``, method
      ``"profile-open"``, when it stays open up to the end of the search: no finite critical
      width is required); ``gamma`` a Wald interval and ``A`` the exponentiated Wald interval
      of ``ln A``, both from the Jacobian at the optimum.

    Criterion: ``AIC = chi2 + 2 k`` (``k`` = 2 for ``exp(c D^2)``, 3 for the divergence; the
    ``-2 ln L`` of a Gaussian with known ``sigma`` is ``chi2`` plus the shared constant, which
    cancels in the difference). ``aicc`` is also reported.

    Parameters
    ----------
    width : array_like of float
        Outlet widths, at least 4 distinct (the divergence law has 3 parameters).
    mean : array_like of float
        Mean avalanche size at each width (> 0).
    se : array_like of float
        Its standard error (> 0), e.g. from :func:`mean_size`.
    confidence : float, optional
        Level of the parameter intervals.

    Returns
    -------
    SizeLawComparison

    Raises
    ------
    ValueError
        With fewer than 4 distinct widths, or non-positive means or standard errors.
    """
    D = as_finite_1d(width, "width")
    m = as_finite_1d(mean, "mean")
    s = as_finite_1d(se, "se")
    check_same_length(D, m, "width", "mean")
    check_same_length(D, s, "width", "se")
    conf = check_confidence(confidence)
    n = int(D.size)
    if np.unique(D).size < 4:
        raise ValueError(
            "compare_size_laws needs at least 4 distinct widths (the divergence law has 3 "
            f"parameters and the comparison needs a residual degree of freedom); got "
            f"{np.unique(D).size}"
        )
    if np.any(m <= 0) or np.any(s <= 0):
        raise ValueError("mean and se must be > 0 (the fit is on ln <s> with sigma = se / <s>)")
    y = np.log(m)
    w = (m / s) ** 2
    z = float(stats.norm.ppf(0.5 + conf / 2))
    thr = float(stats.chi2.ppf(conf, 1))

    # exp(c D^2)
    X = np.column_stack([np.ones(n), D**2])
    (a, c), chi2_e = _wls(X, y, w)
    cov = np.linalg.inv(X.T @ (w[:, None] * X))
    se_e = np.sqrt(np.diag(cov))
    aic_e, aicc_e = _aic(chi2_e, 2, n)
    exp_law = LawFit(
        "exp-d2",
        {"a": _wald(a, se_e[0], z), "c": _wald(c, se_e[1], z)},
        chi2_e,
        n - 2,
        2,
        aic_e,
        aicc_e,
        "ok",
    )

    # A (D_c - D)^(-gamma)
    d_max = float(D.max())
    span = d_max - float(D.min())
    log_u_lo, log_u_hi = math.log(1e-4 * span), math.log(1e4 * span)

    def prof(log_u):
        L = -np.log(d_max + math.exp(log_u) - D)
        beta, chi2 = _wls(np.column_stack([np.ones(n), L]), y, w)
        return chi2, beta

    # D_c's profile interval on a grid, refined by root finding between grid points
    grid = np.linspace(log_u_lo, log_u_hi, 401)
    pi = profile_interval(lambda g: prof(g)[0], grid, thr, xatol=1e-10, edges="hull")
    g_hat, j = pi.estimate, pi.index
    chi2_d, (lnA, gamma) = prof(g_hat)
    Dc = d_max + math.exp(g_hat)
    status = "ok"
    if j == grid.size - 1 or abs(g_hat - log_u_hi) < 1e-6:
        status = "no-divergence"
    elif j == 0 or abs(g_hat - log_u_lo) < 1e-6:
        status = "at-lower-bound"
    J = np.column_stack([np.ones(n), -np.log(Dc - D), -gamma / (Dc - D)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            cov_d = np.linalg.inv(J.T @ (w[:, None] * J))
            se_d = np.sqrt(np.clip(np.diag(cov_d), 0.0, None))
        except np.linalg.LinAlgError:
            se_d = np.full(3, math.inf)
    dc_low = d_max if pi.low_open else d_max + math.exp(pi.low)
    dc_high = math.inf if pi.high_open else d_max + math.exp(pi.high)
    dc_method = "profile-open" if pi.high_open else "profile"
    if pi.low_open:
        dc_method += "-lower-at-max-width"
    A_lo, A_hi = lnA - z * se_d[0], lnA + z * se_d[0]
    with np.errstate(over="ignore"):  # ln A runs off with D_c for "no-divergence": A = inf
        A_est, A_lo, A_hi = (float(np.exp(v)) for v in (lnA, A_lo, A_hi))
    aic_d, aicc_d = _aic(chi2_d, 3, n)
    divergence = LawFit(
        "divergence",
        {
            "A": CI(A_est, min(A_lo, A_est), max(A_hi, A_est), "wald-log"),
            "gamma": _wald(gamma, se_d[1], z),
            "D_c": CI(float(Dc), float(min(dc_low, Dc)), float(max(dc_high, Dc)), dc_method),
        },
        chi2_d,
        n - 3,
        3,
        aic_d,
        aicc_d,
        status,
    )
    delta = aic_d - aic_e
    return SizeLawComparison(
        exp_law, divergence, float(delta), "exp-d2" if delta > 0 else "divergence", n
    )


class SizeLaw(NamedTuple):
    """One law fitted to ``ln <s>`` against ``D`` (:func:`fit_size_laws`).

    ``law``: ``"power-n"`` (``a + c D^n``, ``n`` free), ``"power-2"`` (``n = 2``), ``"power-1"``
    (``n = 1``) or ``"divergence"``; ``params``: name -> :class:`lga.analysis.stats.CI` (Wald
    intervals of ``a``, ``c``; profile-likelihood interval of ``n``); ``chi2``, ``dof``, ``pvalue``
    (chi-square goodness of fit), ``rejected`` (``pvalue < 1 - confidence``: then the intervals
    describe a wrong model), ``aic``; ``lr_pvalue``: for the fixed-``n`` laws the likelihood-
    ratio test against ``n`` free (``chi2(1)``), else NaN; ``status``.
    """

    law: str
    params: dict
    chi2: float
    dof: int
    pvalue: float
    rejected: bool
    aic: float
    lr_pvalue: float
    status: str


def _power_fit(D, y, w, n):
    X = np.column_stack([np.ones_like(D), D**n])
    sw = np.sqrt(w)
    beta, *_ = np.linalg.lstsq(X * sw[:, None], y * sw, rcond=None)
    r = y - X @ beta
    cov = np.linalg.inv(X.T @ (w[:, None] * X))
    return beta, float(np.sum(w * r * r)), cov


def fit_size_laws(width, mean, se, confidence=0.95, n_bounds=(0.05, 8.0)) -> list[SizeLaw]:
    """Fit ``<s>(D)``: ``exp(a + c D^n)`` with ``n`` free, ``n = 2``, ``n = 1``, and a divergence.

    Weighted least squares on ``y = ln <s>`` with ``sigma_y = se / <s>`` (as
    :func:`compare_size_laws`, whose divergence fit is reused). For fixed ``n`` the model is
    linear in ``(a, c)``; ``n`` is found by minimising the profile ``chi2(n)``
    over ``n_bounds`` (grid, then a bounded scalar search), with the profile interval
    ``{n : chi2(n) - chi2_min <= chi2_{1, confidence}}`` (an end of ``n_bounds`` where it stays
    open). Goodness of fit of each law: ``chi2`` on ``n_widths - n_params`` degrees of freedom.

    Parameters
    ----------
    width, mean, se : array_like
        Outlet widths (at least 4 distinct), mean sizes (> 0) and their standard errors (> 0).
    confidence : float
    n_bounds : (float, float)

    Returns
    -------
    list of SizeLaw
        ``power-n``, ``power-2``, ``power-1``, ``divergence``.
    """
    D = np.asarray(width, dtype=float)
    m = np.asarray(mean, dtype=float)
    s = np.asarray(se, dtype=float)
    if not (D.shape == m.shape == s.shape) or np.unique(D).size < 4:
        raise ValueError("fit_size_laws needs at least 4 distinct widths with mean and se each")
    if np.any(m <= 0) or np.any(s <= 0) or not np.all(np.isfinite(np.r_[D, m, s])):
        raise ValueError("mean and se must be finite and > 0")
    y, w = np.log(m), (m / s) ** 2
    alpha = 1.0 - confidence
    z = float(stats.norm.ppf(1 - alpha / 2))
    thr = float(stats.chi2.ppf(confidence, 1))
    N = D.size

    def chi(n):
        return _power_fit(D, y, w, n)[1]

    grid = np.linspace(*n_bounds, 400)
    pi = profile_interval(chi, grid, thr, xatol=1e-8, edges="ends")
    n_hat, j = pi.estimate, pi.index
    chi_min = chi(n_hat)
    status = "ok" if 0 < j < grid.size - 1 else "n-at-bound"
    n_lo = n_bounds[0] if pi.low_open else pi.low
    n_hi = n_bounds[1] if pi.high_open else pi.high
    n_ci = CI(n_hat, n_lo, n_hi, "profile-open" if pi.low_open or pi.high_open else "profile")

    def law(name, n, k_par, extra):
        beta, c2, cov = _power_fit(D, y, w, n)
        se_b = np.sqrt(np.diag(cov))
        dof = N - k_par
        p = float(stats.chi2.sf(c2, dof)) if dof > 0 else math.nan
        params = {"a": CI(float(beta[0]), float(beta[0] - z * se_b[0]), float(beta[0] + z * se_b[0]), "wald"),
                  "c": CI(float(beta[1]), float(beta[1] - z * se_b[1]), float(beta[1] + z * se_b[1]), "wald"),
                  **extra}  # fmt: skip
        lr = math.nan if k_par == 3 else float(stats.chi2.sf(max(c2 - chi_min, 0.0), 1))
        return SizeLaw(
            name,
            params,
            c2,
            dof,
            p,
            bool(dof > 0 and p < alpha),
            c2 + 2 * k_par,
            lr,
            status if k_par == 3 else "ok",
        )

    out = [
        law("power-n", n_hat, 3, {"n": n_ci}),
        law("power-2", 2.0, 2, {}),
        law("power-1", 1.0, 2, {}),
    ]
    div = compare_size_laws(D, m, s, confidence).divergence
    p = float(stats.chi2.sf(div.chi2, div.dof)) if div.dof > 0 else math.nan
    out.append(
        SizeLaw(
            "divergence",
            div.params,
            div.chi2,
            div.dof,
            p,
            bool(div.dof > 0 and p < alpha),
            div.aic,
            math.nan,
            div.status,
        )
    )
    return out
