"""Confidence intervals for sweep summaries.

A sweep runs many replicate simulations ("runs") of a scene at several densities. Each run is one
row of a summary table with at least the columns ``density``, ``seed``, ``flow_rate`` and
``jammed``. This module turns such a table into estimates with honest 95 % confidence intervals:

* :func:`mean_ci` and :func:`proportion_ci` (:func:`binomial_ci` from counts) for one group of
  runs;
* :func:`point_stats` for every density (or any grouping) at once;
* the jamming transition (the logistic fit and the critical density) is in
  :mod:`lga.analysis.transition`;
* :func:`peak_flow_density` for the density of maximum mean flow;
* :func:`as_finite_1d`, :func:`as_bool_1d`, :func:`check_same_length`,
  :func:`check_confidence` and :func:`check_resamples`: the input checks, shared by the other
  analysis modules.

:class:`CI` is a NamedTuple; :func:`peak_flow_density` returns a dict, whose keys the workflow's
tables use.

Every proportion (the jam probability) gets the Wilson score interval, not a bootstrap: a
percentile bootstrap of a 0/1 mean under-covers when few runs jam (or few do not), e.g. 1 jam
in 30 runs gives [0, 0.10] where the Wilson interval is [0.006, 0.167].

Every bootstrap is reproducible: the same ``seed`` gives the same numbers. Degenerate data (all
values equal, one run, perfectly separated outcomes, ...) never give NaN, exceptions or warnings;
the ``method`` / ``status`` fields say how each interval was made.

Only numpy, scipy and pandas are imported, so this module loads without the simulator.
"""

from __future__ import annotations

import warnings
from contextlib import contextmanager
from typing import NamedTuple

import numpy as np
import pandas as pd
from scipy import special, stats

__all__ = [
    "CI",
    "as_bool_1d",
    "as_finite_1d",
    "binomial_ci",
    "check_confidence",
    "check_resamples",
    "check_same_length",
    "mean_ci",
    "peak_flow_density",
    "point_stats",
    "proportion_ci",
    "summary_column",
]


class CI(NamedTuple):
    """A point estimate with a confidence interval.

    Attributes
    ----------
    estimate : float
        The point estimate (sample mean or sample proportion).
    low, high : float
        Interval bounds; always ``low <= estimate <= high``.
    method : str
        How the interval was made. Means: ``"bootstrap-bca"``, ``"bootstrap-percentile"``,
        ``"degenerate"`` (all values identical, zero width) or ``"single"`` (one value, zero
        width). Proportions: ``"wilson"`` (Wilson score interval) or ``"no-data"`` (no trials:
        the whole range ``[0, 1]``).
    """

    estimate: float
    low: float
    high: float
    method: str


# --------------------------------------------------------------------------------------------
# input checking (public: the other analysis modules check their inputs with these)


def as_finite_1d(values, name: str) -> np.ndarray:
    """``values`` as a 1-D float array, checked: the input check of every sample here.

    Parameters
    ----------
    values : array_like
        Numbers of any shape (flattened).
    name : str
        What they are, for the error message.

    Raises
    ------
    ValueError
        If ``values`` is not numeric, empty, or holds NaN or infinite values.
    """
    try:
        x = np.asarray(values, dtype=float).ravel()
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name} must be numeric: {err}") from None
    if x.size == 0:
        raise ValueError(f"{name} is empty: need at least one value")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return x


def as_bool_1d(values, name: str) -> np.ndarray:
    """``values`` as a 1-D bool array, checked: accepts bools or the numbers 0 and 1.

    Raises
    ------
    ValueError
        If ``values`` is empty or holds anything but booleans, 0 and 1 (NaN included).
    """
    a = np.asarray(values).ravel()
    if a.size == 0:
        raise ValueError(f"{name} is empty: need at least one outcome")
    if a.dtype == bool:
        return a
    try:
        f = a.astype(float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be booleans (or 0/1); got dtype {a.dtype}") from None
    if not np.all((f == 0.0) | (f == 1.0)):
        raise ValueError(f"{name} must be booleans (or 0/1); found other values or NaN")
    return f == 1.0


def check_same_length(a: np.ndarray, b: np.ndarray, name_a: str, name_b: str) -> None:
    """Raise ValueError unless the 1-D arrays ``a`` and ``b`` (named ``name_a`` and ``name_b``
    in the message) hold as many values each."""
    if a.size != b.size:
        raise ValueError(f"{name_a} and {name_b} differ in length ({a.size} vs {b.size})")


def check_confidence(confidence: float) -> float:
    """``confidence`` as a float, checked to lie strictly between 0 and 1 (else ValueError)."""
    c = float(confidence)
    if not 0.0 < c < 1.0:
        raise ValueError(f"confidence must be in (0, 1); got {confidence!r}")
    return c


def check_resamples(n_resamples: int) -> int:
    """``n_resamples`` as an int, checked to be a positive whole number (else ValueError)."""
    if int(n_resamples) != n_resamples or n_resamples < 1:
        raise ValueError(f"n_resamples must be a positive integer; got {n_resamples!r}")
    return int(n_resamples)


def summary_column(summary: pd.DataFrame, name: str) -> np.ndarray:
    """Column ``name`` of a summary table as an array; a KeyError names the columns there are."""
    if name not in summary.columns:
        raise KeyError(f"summary has no column {name!r}; columns are {list(summary.columns)}")
    return summary[name].to_numpy()


# --------------------------------------------------------------------------------------------
# one group: mean and proportion


@contextmanager
def bootstrap_warnings_off():
    """Silence SciPy's warnings of a bootstrap whose BCa fails (degenerate or infinite
    resamples): the callers see its NaN interval and take the percentile one instead."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", stats.DegenerateDataWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        yield


def _bootstrap(x: np.ndarray, confidence: float, n_resamples: int, seed, method: str):
    """scipy bootstrap of the mean; returns (low, high), NaN if the method failed."""
    with bootstrap_warnings_off():
        res = stats.bootstrap(
            (x,),
            np.mean,
            n_resamples=n_resamples,
            confidence_level=confidence,
            method=method,
            vectorized=True,
            rng=np.random.default_rng(seed),
        )
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def mean_ci(values, confidence=0.95, n_resamples=2000, seed=0) -> CI:
    """Bootstrap confidence interval of a mean.

    Parameters
    ----------
    values : array_like
        Finite numbers (e.g. the flow rates of the runs at one density).
    confidence : float, optional
        Confidence level in (0, 1).
    n_resamples : int, optional
        Bootstrap resamples.
    seed : int, numpy.random.Generator or numpy.random.SeedSequence, optional
        Seed for ``numpy.random.default_rng``; the same seed gives the same interval.

    Returns
    -------
    CI
        ``method`` is ``"bootstrap-bca"`` (bias-corrected and accelerated, from
        ``scipy.stats.bootstrap``), ``"bootstrap-percentile"`` when BCa is undefined (NaN),
        ``"degenerate"`` when all values are identical (zero width, no warnings) or ``"single"``
        for one value. The interval is widened, if needed, to contain the estimate (BCa can in
        rare skewed cases exclude it), so ``low <= estimate <= high``.

    Raises
    ------
    ValueError
        If ``values`` is empty or contains NaN/inf, or the parameters are out of range.
    """
    x = as_finite_1d(values, "values")
    confidence = check_confidence(confidence)
    n_resamples = check_resamples(n_resamples)
    if x.size == 1:
        v = float(x[0])
        return CI(v, v, v, "single")
    if np.all(x == x[0]):
        v = float(x[0])
        return CI(v, v, v, "degenerate")
    est = float(np.mean(x))
    low, high = _bootstrap(x, confidence, n_resamples, seed, "BCa")
    method = "bootstrap-bca"
    if not (np.isfinite(low) and np.isfinite(high)):
        low, high = _bootstrap(x, confidence, n_resamples, seed, "percentile")
        method = "bootstrap-percentile"
    return CI(est, min(low, est), max(high, est), method)


def _wilson(k, n, confidence: float):
    """Wilson score interval for ``k`` successes in ``n`` trials, vectorised over arrays.

    The same arithmetic as ``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")``
    (Newcombe 1998, method 3), extended to ``n = 0``, where the formula's limit is ``[0, 1]``.
    ``low = 0`` exactly when ``k = 0`` and ``high = 1`` exactly when ``k = n``.
    """
    k = np.asarray(k, dtype=float)
    n = np.asarray(n, dtype=float)
    z = special.ndtri(0.5 + 0.5 * confidence)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = np.where(n > 0, k / n, 0.0)
    q = 1.0 - p
    denom = 2 * (n + z**2)
    center = (2 * n * p + z**2) / denom
    delta = z / denom * np.sqrt(4 * n * p * q + z**2)
    low = np.where(k == 0, 0.0, np.clip(center - delta, 0.0, 1.0))
    high = np.where(k == n, 1.0, np.clip(center + delta, 0.0, 1.0))
    return low, high


def binomial_ci(k, n, confidence=0.95) -> CI:
    """Wilson score confidence interval of a proportion from counts.

    Parameters
    ----------
    k : int
        Successes (e.g. jammed runs), ``0 <= k <= n``.
    n : int
        Trials (runs), ``n >= 0``.
    confidence : float, optional
        Confidence level in (0, 1).

    Returns
    -------
    CI
        ``estimate = k / n`` and ``method = "wilson"``: the Wilson score interval, as computed
        by ``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")``. It is finite with
        ``0 <= low <= estimate <= high <= 1`` and positive width for every ``n >= 1``, including
        ``k = 0`` (``low = 0``), ``k = n`` (``high = 1``) and ``n = 1``. For ``n = 0`` there is
        nothing to estimate: ``CI(0.5, 0.0, 1.0, "no-data")`` (0.5 is the centre of the
        uninformative interval, which is also the ``n -> 0`` limit of the Wilson formula, not a
        measurement).

    Notes
    -----
    Why Wilson: its coverage averaged over the true proportion is close to nominal (at
    ``n = 30`` and 95 %: 95.3 % averaged over ``p`` in [0.05, 0.95]), while the exact
    Clopper-Pearson interval is conservative (97.2 % on the same average) and so wider than it
    needs to be. Wilson's coverage at a given ``p`` oscillates with ``p`` because ``k`` is
    discrete (at ``n = 30``: 94.0 % at ``p = 0.03``, 97.4 % at 0.1, just under 93 % at 0.3,
    95.7 % at 0.5, lowest 92.1 % near ``p = 0.12`` within [0.05, 0.95]) and swings more widely
    for ``p`` below about ``1 / n`` (or above ``1 - 1 / n``): at ``n = 30`` between 84 % and
    almost 100 % for ``p < 0.035``, lowest just below ``p = 0.006``. A percentile bootstrap of a
    0/1 mean is not used: it averages 93.3 % at ``n = 30`` and is short when ``k`` or ``n - k``
    is small.

    Raises
    ------
    ValueError
        If ``k`` or ``n`` is not a whole number, ``n < 0`` or ``k`` is outside ``[0, n]``.
    """
    confidence = check_confidence(confidence)
    try:
        whole = int(k) == k and int(n) == n
    except (TypeError, ValueError, OverflowError):
        whole = False
    if not whole:
        raise ValueError(f"k and n must be whole numbers; got k={k!r}, n={n!r}")
    k, n = int(k), int(n)
    if n < 0 or not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n; got k={k}, n={n}")
    if n == 0:
        return CI(0.5, 0.0, 1.0, "no-data")
    low, high = _wilson(k, n, confidence)
    est = k / n
    return CI(est, min(float(low), est), max(float(high), est), "wilson")


def proportion_ci(outcomes, confidence=0.95) -> CI:
    """Wilson score confidence interval of a proportion (e.g. the jam probability at one density).

    Parameters
    ----------
    outcomes : array_like of bool
        One outcome per run (bools or 0/1).
    confidence : float, optional
        Confidence level in (0, 1).

    Returns
    -------
    CI
        :func:`binomial_ci` of (number of true outcomes, number of outcomes): ``method`` is
        ``"wilson"``, also when all outcomes are identical or there is a single one (the
        interval then has ``low = 0`` or ``high = 1`` and positive width). See
        :func:`binomial_ci` for why Wilson and its coverage.

    Raises
    ------
    ValueError
        If ``outcomes`` is empty or not boolean.
    """
    y = as_bool_1d(outcomes, "outcomes")
    return binomial_ci(int(np.count_nonzero(y)), int(y.size), confidence)


# --------------------------------------------------------------------------------------------
# peak of the flow curve


def peak_flow_density(summary, n_resamples=1000, confidence=0.95, seed=0) -> dict:
    """Density of maximum mean flow rate, with bootstrap confidence intervals.

    Parameters
    ----------
    summary : pandas.DataFrame
        One row per run, with columns ``density`` and ``flow_rate``.
    n_resamples : int, optional
        Bootstrap replicates.
    confidence : float, optional
        Confidence level in (0, 1).
    seed : int, numpy.random.Generator or numpy.random.SeedSequence, optional
        Seed for ``numpy.random.default_rng``.

    Returns
    -------
    dict
        ``rho_peak``: the density whose mean flow rate is largest (the lowest such density on
        ties). ``low``, ``high``: percentile interval of the bootstrap argmax densities (taken
        as observed grid densities, ``inverted_cdf`` quantiles). ``flow_peak``: the largest mean
        flow rate; ``flow_low``, ``flow_high``: percentile interval of the bootstrap maximum
        mean flow. Both intervals are widened if needed to contain the estimate. ``method``,
        ``n_runs``, ``n_densities``.

    Notes
    -----
    Each replicate resamples runs with replacement within each density (stratified) and
    recomputes the mean flow per density. ``method`` is ``"stratified-bootstrap-percentile"``;
    ``"stratified-bootstrap-percentile-partial"`` when some (not all) densities have a single
    run (those are held fixed, so the spread is understated); ``"single-run-per-density"`` when
    every density has one run: no resampling is possible, and the intervals have zero width.

    Raises
    ------
    KeyError
        If a column is missing.
    ValueError
        If the table is empty or holds invalid values.
    """
    confidence = check_confidence(confidence)
    n_resamples = check_resamples(n_resamples)
    d = as_finite_1d(summary_column(summary, "density"), "density")
    f = as_finite_1d(summary_column(summary, "flow_rate"), "flow_rate")
    if d.size != f.size:  # pragma: no cover - columns of one table
        raise ValueError("density and flow_rate differ in length")
    dens, inv = np.unique(d, return_inverse=True)
    n = np.bincount(inv, minlength=dens.size)
    means = np.bincount(inv, weights=f, minlength=dens.size) / n
    i = int(np.argmax(means))
    rho_peak, flow_peak = float(dens[i]), float(means[i])
    out = {
        "rho_peak": rho_peak,
        "low": rho_peak,
        "high": rho_peak,
        "flow_peak": flow_peak,
        "flow_low": flow_peak,
        "flow_high": flow_peak,
        "method": "single-run-per-density",
        "n_runs": int(d.size),
        "n_densities": int(dens.size),
    }
    if np.all(n == 1):
        return out

    rng = np.random.default_rng(seed)
    order = np.argsort(inv, kind="stable")
    starts = np.concatenate(([0], np.cumsum(n)[:-1]))
    boot = np.empty((n_resamples, dens.size))
    for j in range(dens.size):
        vals = f[order[starts[j] : starts[j] + n[j]]]
        if n[j] == 1:
            boot[:, j] = vals[0]
        else:
            boot[:, j] = vals[rng.integers(0, n[j], size=(n_resamples, n[j]))].mean(axis=1)
    jb = np.argmax(boot, axis=1)
    rho_b = dens[jb]
    flow_b = boot[np.arange(n_resamples), jb]
    alpha = 1.0 - confidence
    low = float(np.quantile(rho_b, alpha / 2, method="inverted_cdf"))
    high = float(np.quantile(rho_b, 1 - alpha / 2, method="inverted_cdf"))
    flow_low = float(np.quantile(flow_b, alpha / 2))
    flow_high = float(np.quantile(flow_b, 1 - alpha / 2))
    out.update(
        low=min(low, rho_peak),
        high=max(high, rho_peak),
        flow_low=min(flow_low, flow_peak),
        flow_high=max(flow_high, flow_peak),
        method=(
            "stratified-bootstrap-percentile"
            if np.all(n >= 2)
            else "stratified-bootstrap-percentile-partial"
        ),
    )
    return out


# --------------------------------------------------------------------------------------------
# per-group table


def point_stats(
    summary, by=("density",), confidence=0.95, n_resamples=2000, seed=0
) -> pd.DataFrame:
    """Mean flow rate and jam probability with confidence intervals, per group of runs.

    Parameters
    ----------
    summary : pandas.DataFrame
        One row per run; uses ``flow_rate`` and ``jammed`` if present.
    by : str or sequence of str, optional
        Grouping columns.
    confidence : float, optional
        Confidence level in (0, 1).
    n_resamples : int, optional
        Bootstrap resamples per flow-rate interval.
    seed : int, optional
        Master seed for the flow-rate bootstraps; each group gets its own stream spawned from
        ``numpy.random.SeedSequence(seed)`` in group order, so results are reproducible.

    Returns
    -------
    pandas.DataFrame
        One row per group, sorted by ``by``, with the ``by`` columns, ``n_runs``, and (if
        ``flow_rate`` is present) ``flow_mean``, ``flow_low``, ``flow_high``, ``flow_method``
        from :func:`mean_ci` (bootstrap), and (if ``jammed`` is present) ``jam_prob``,
        ``jam_low``, ``jam_high``, ``jam_method`` from :func:`proportion_ci` (Wilson score
        interval, ``jam_method == "wilson"``; no resampling). Always
        ``low <= estimate <= high``.

    Raises
    ------
    KeyError
        If a ``by`` column is missing.
    ValueError
        If a group holds invalid values (NaN flow rates, non-boolean ``jammed``).
    """
    confidence = check_confidence(confidence)
    n_resamples = check_resamples(n_resamples)
    by = [by] if isinstance(by, str) else list(by)
    missing = [c for c in by if c not in summary.columns]
    if missing:
        raise KeyError(f"summary has no column(s) {missing}; columns are {list(summary.columns)}")
    has_flow = "flow_rate" in summary.columns
    has_jam = "jammed" in summary.columns
    columns = [*by, "n_runs"]
    if has_flow:
        columns += ["flow_mean", "flow_low", "flow_high", "flow_method"]
    if has_jam:
        columns += ["jam_prob", "jam_low", "jam_high", "jam_method"]

    groups = summary.groupby(by, sort=True, dropna=False)
    streams = np.random.SeedSequence(seed).spawn(groups.ngroups)
    rows = []
    for (key, g), stream in zip(groups, streams, strict=True):
        # two streams per group, the flow interval's from the first: the second is unused (the
        # jam interval is Wilson's, not a bootstrap), and splitting two keeps the flow
        # intervals of every existing table
        flow_seed, _ = stream.spawn(2)
        row = dict(zip(by, key if isinstance(key, tuple) else (key,), strict=True))
        row["n_runs"] = len(g)
        if has_flow:
            ci = mean_ci(g["flow_rate"].to_numpy(), confidence, n_resamples, flow_seed)
            row.update(flow_mean=ci.estimate, flow_low=ci.low, flow_high=ci.high)
            row["flow_method"] = ci.method
        if has_jam:
            ci = proportion_ci(g["jammed"].to_numpy(), confidence)
            row.update(jam_prob=ci.estimate, jam_low=ci.low, jam_high=ci.high)
            row["jam_method"] = ci.method
        rows.append(row)
    out = pd.DataFrame(rows, columns=columns)
    out["n_runs"] = out["n_runs"].astype(np.int64)
    return out
