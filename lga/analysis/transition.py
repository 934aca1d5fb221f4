"""The jamming transition of a sweep: a logistic fit of the jam probability against density.

``P(jam | rho) = 1 / (1 + exp(-(rho - rho_c) / w))`` fitted by maximum likelihood to the runs of
a sweep (:func:`fit_logistic`), its goodness of fit (:func:`logistic_gof`), and the critical
density ``rho_c`` with a bootstrap confidence interval (:func:`critical_density`). Data the
logistic cannot fit (every run jammed, perfectly separated outcomes, one density) give finite,
labelled brackets, never NaN: the ``status`` field says which.

:class:`LogisticFit` is a NamedTuple; :func:`critical_density` and :func:`logistic_gof` return
dicts, whose keys the workflow's tables use. Only numpy, scipy and pandas are imported.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy import special, stats

from lga.analysis.stats import (
    as_bool_1d,
    as_finite_1d,
    check_confidence,
    check_resamples,
    check_same_length,
    summary_column,
)

__all__ = ["GOF_KEYS", "LogisticFit", "critical_density", "fit_logistic", "logistic_gof"]

#: Logistic-fit status codes used internally by the vectorised classifier.
_STATUS = (
    "ok",
    "separated",
    "quasi-separated",
    "all-jammed",
    "never-jammed",
    "single-density",
    "no-trend",
)
_OK, _SEP, _QUASI, _ALL, _NEVER, _SINGLE, _NOTREND = range(len(_STATUS))

#: Smallest fitted slope (in standardised density units) still read as an increasing trend.
_MIN_SLOPE = 1e-9


class LogisticFit(NamedTuple):
    """Result of :func:`fit_logistic`.

    Attributes
    ----------
    rho_c : float
        Critical density (``P = 1/2``); always finite.
    width : float
        Transition width ``w``. For ``status == "ok"`` the maximum-likelihood estimate; otherwise
        the bracket width ``high - low``, a placeholder scale (not an estimate: for separated data
        the likelihood is maximal as ``w -> 0``).
    status : str
        ``"ok"``, ``"separated"``, ``"quasi-separated"``, ``"all-jammed"``, ``"never-jammed"``,
        ``"single-density"`` or ``"no-trend"``; see :func:`fit_logistic`.
    low, high : float
        For ``status != "ok"`` the bracket that ``rho_c`` is known to lie in; for ``"ok"`` both
        equal ``rho_c`` (use :func:`critical_density` for a bootstrap interval).
    """

    rho_c: float
    width: float
    status: str
    low: float
    high: float


# --------------------------------------------------------------------------------------------
# logistic fit of the jamming transition


def _group(density: np.ndarray, y: np.ndarray):
    """Distinct densities, run index -> density index, runs and jammed runs per density."""
    dens, inv = np.unique(density, return_inverse=True)
    n = np.bincount(inv, minlength=dens.size).astype(np.int64)
    k = np.bincount(inv, weights=y.astype(float), minlength=dens.size).round().astype(np.int64)
    return dens, inv, n, k


def _classify(dens: np.ndarray, n: np.ndarray, k: np.ndarray):
    """Classify grouped outcomes, vectorised over replicates.

    ``dens`` has shape (D,), ``n`` and ``k`` shape (B, D) (``n`` may contain zeros: absent
    densities). Returns ``status`` (B,) int codes, and ``rho``, ``low``, ``high`` (B,) for the
    degenerate cases (``status == _OK`` rows are placeholders that need a fit). The ``_OK`` rows
    are exactly those whose outcomes are separated in neither direction, i.e. (Albert and
    Anderson 1984) those whose logistic likelihood has a finite maximum.
    """
    present = n > 0
    big = np.inf
    dmin = np.where(present, dens, big).min(axis=1)
    dmax = np.where(present, dens, -big).max(axis=1)
    lower = np.minimum(0.0, dmin)
    upper = np.maximum(1.0, dmax)
    n_tot = n.sum(axis=1)
    k_tot = k.sum(axis=1)
    n_present = present.sum(axis=1)
    # a: highest density with a non-jammed run; b: lowest density with a jammed run
    a = np.where(n - k > 0, dens, -big).max(axis=1)
    b = np.where(k > 0, dens, big).min(axis=1)
    # the reverse pair: highest density with a jammed run, lowest with a non-jammed run
    a_rev = np.where(k > 0, dens, -big).max(axis=1)
    b_rev = np.where(n - k > 0, dens, big).min(axis=1)
    # neighbours of a (used when a == b, quasi-separation at a single density)
    prev = np.where(present & (dens < a[:, None]), dens, -big).max(axis=1)
    nxt = np.where(present & (dens > a[:, None]), dens, big).min(axis=1)
    prev = np.where(np.isfinite(prev), prev, lower)
    nxt = np.where(np.isfinite(nxt), nxt, upper)

    shape = n_tot.shape
    status = np.full(shape, _OK, dtype=np.int64)
    rho = np.zeros(shape)
    low = np.zeros(shape)
    high = np.zeros(shape)

    def put(mask, code, r, lo, hi):
        sel = mask & (status == _OK)
        status[sel] = code
        rho[sel] = np.broadcast_to(r, shape)[sel]
        low[sel] = np.broadcast_to(lo, shape)[sel]
        high[sel] = np.broadcast_to(hi, shape)[sel]

    with np.errstate(invalid="ignore"):
        put(k_tot == n_tot, _ALL, dmin, lower, dmin)
        put(k_tot == 0, _NEVER, dmax, dmax, upper)
        put(n_present == 1, _SINGLE, dmin, lower, upper)
        put(a < b, _SEP, 0.5 * (a + b), a, b)
        put(a == b, _QUASI, a, prev, nxt)
        # (quasi-)separated the other way round: jam probability falling with density, the
        # maximum-likelihood slope runs off to -inf
        put(a_rev <= b_rev, _NOTREND, 0.5 * (dmin + dmax), lower, upper)
    return status, rho, low, high


def _standardise(dens: np.ndarray):
    """Centre and half-range used to standardise densities for the fit."""
    c = 0.5 * (dens.min() + dens.max())
    s = 0.5 * (dens.max() - dens.min())
    return c, (s if s > 0 else 1.0)


def _nll(b0, b1, z, n, k):
    """Negative log-likelihood of grouped binomial data under logit P = b0 + b1 z."""
    with np.errstate(over="ignore", invalid="ignore"):  # inf/NaN trial points are rejected
        eta = np.asarray(b0)[..., None] + np.asarray(b1)[..., None] * z
        return np.sum(n * np.logaddexp(0.0, eta) - k * eta, axis=-1)


def _newton_batch(z, n, k, max_iter=100, tol=1e-10):
    """Maximum-likelihood fit of logit P = b0 + b1 z by damped Newton, for B data sets at once.

    The package's only logistic solver (used for the fit on all runs and for every bootstrap
    replicate). ``n`` and ``k`` have shape (B, D). The negative log-likelihood is convex in
    (b0, b1), so Newton with backtracking converges to the unique minimum whenever it is finite,
    which :func:`_classify` ensures for the rows it passes as ``_OK``; it stops with gradients of
    rounding size (~1e-15). Returns ``b0``, ``b1`` and a ``converged`` mask (last step below
    ``tol``); callers use the last iterate either way.
    """
    n = n.astype(float)
    k = k.astype(float)
    frac = np.clip(k.sum(axis=1) / n.sum(axis=1), 1e-6, 1 - 1e-6)
    b0 = np.log(frac / (1 - frac))
    b1 = np.zeros_like(b0)
    f = _nll(b0, b1, z, n, k)
    done = np.zeros(b0.shape, dtype=bool)
    for _ in range(max_iter):
        idx = np.flatnonzero(~done)
        if idx.size == 0:
            break
        nn, kk = n[idx], k[idx]
        eta = b0[idx, None] + b1[idx, None] * z
        p = special.expit(eta)
        r = nn * p - kk
        w = nn * p * (1.0 - p)
        g0, g1 = r.sum(axis=1), (r * z).sum(axis=1)
        h00, h01, h11 = w.sum(axis=1), (w * z).sum(axis=1), (w * z * z).sum(axis=1)
        det = h00 * h11 - h01 * h01
        good = det > 1e-12 * (h00 * h11 + 1e-300)
        safe = np.where(good, det, 1.0)
        s0 = np.where(good, (h11 * g0 - h01 * g1) / safe, g0 / (h00 + h11 + 1.0))
        s1 = np.where(good, (h00 * g1 - h01 * g0) / safe, g1 / (h00 + h11 + 1.0))
        t = np.ones(idx.size)
        f_old = f[idx]
        f_new = _nll(b0[idx] - s0, b1[idx] - s1, z, nn, kk)
        for _ in range(60):
            bad = ~(f_new <= f_old + 1e-12 * np.abs(f_old))
            if not bad.any():
                break
            t[bad] *= 0.5
            f_new[bad] = _nll(
                b0[idx[bad]] - t[bad] * s0[bad],
                b1[idx[bad]] - t[bad] * s1[bad],
                z,
                nn[bad],
                kk[bad],
            )
        b0[idx] -= t * s0
        b1[idx] -= t * s1
        f[idx] = f_new
        done[idx] = np.maximum(np.abs(t * s0), np.abs(t * s1)) < tol * (1.0 + np.abs(b1[idx]))
    return b0, b1, done


def _from_slope(b0, b1, c, s):
    """Convert (b0, b1) on standardised densities to (rho_c, w, ok-mask)."""
    b0 = np.asarray(b0, dtype=float)
    b1 = np.asarray(b1, dtype=float)
    ok = np.isfinite(b0) & np.isfinite(b1) & (b1 > _MIN_SLOPE)
    b1s = np.where(ok, b1, 1.0)
    rho = np.where(ok, c - s * b0 / b1s, np.nan)
    w = np.where(ok, s / b1s, np.nan)
    return rho, w, ok


def _fit_grouped(dens: np.ndarray, n: np.ndarray, k: np.ndarray) -> LogisticFit:
    """fit_logistic on grouped data (distinct densities, runs, jammed runs)."""
    status, rho, low, high = _classify(dens, n[None, :], k[None, :])
    code = int(status[0])
    if code != _OK:
        lo, hi = float(low[0]), float(high[0])
        return LogisticFit(float(rho[0]), hi - lo, _STATUS[code], lo, hi)
    c, s = _standardise(dens)
    z = (dens - c) / s
    b0, b1, _ = _newton_batch(z, n[None, :], k[None, :])
    r, w, ok = _from_slope(b0[0], b1[0], c, s)
    if not ok:
        lo, hi = min(0.0, float(dens.min())), max(1.0, float(dens.max()))
        mid = 0.5 * (float(dens.min()) + float(dens.max()))
        return LogisticFit(mid, hi - lo, "no-trend", lo, hi)
    return LogisticFit(float(r), float(w), "ok", float(r), float(r))


def fit_logistic(density, jammed) -> LogisticFit:
    """Maximum-likelihood logistic fit of the jam probability against density.

    Fits ``P(jam | rho) = 1 / (1 + exp(-(rho - rho_c) / w))`` with ``w > 0`` to per-run outcomes,
    by minimising the binomial negative log-likelihood (written with ``np.logaddexp``, so it is
    stable for any parameters) with a damped Newton iteration, the same solver that
    :func:`critical_density` uses for its bootstrap refits. The likelihood is convex in the
    parametrisation ``logit P = b0 + b1 z`` (``z`` = standardised density), which is what is
    minimised; ``rho_c`` and ``w`` are computed from ``(b0, b1)``. Data whose likelihood has no
    finite maximum (the separated cases below) are recognised before fitting.

    Parameters
    ----------
    density : array_like of float
        Density of each run.
    jammed : array_like of bool
        Whether each run jammed.

    Returns
    -------
    LogisticFit
        ``status`` is one of (checked in this order):

        ``"all-jammed"``
            Every run jammed: ``rho_c`` is at or below the lowest density. Bracket
            ``[min(0, d_min), d_min]``, ``rho_c = d_min``.
        ``"never-jammed"``
            No run jammed. Bracket ``[d_max, max(1, d_max)]``, ``rho_c = d_max``.
        ``"single-density"``
            Mixed outcomes at a single density ``d0``: the jam probability there is known but
            ``rho_c`` and ``w`` are not identifiable. Bracket ``[min(0, d0), max(1, d0)]`` (the
            physical density range), ``rho_c = d0``.
        ``"separated"``
            Every jammed run is at a higher density than every non-jammed run. The likelihood is
            maximal as ``w -> 0`` with ``rho_c`` anywhere between ``a`` (highest density with a
            non-jammed run) and ``b`` (lowest density with a jammed run). Bracket ``[a, b]``,
            ``rho_c = (a + b) / 2``.
        ``"quasi-separated"``
            Outcomes are mixed at exactly one density ``d*``, never jammed below and always
            jammed above. The MLE of ``rho_c`` exists (``rho_c -> d*``) but ``w -> 0`` (the
            likelihood has no interior maximum), so ``rho_c = d*`` and the bracket is the
            neighbouring densities ``[d_prev, d_next]`` (``min(0, d*)`` / ``max(1, d*)`` when
            there is no neighbour): with any small ``w > 0`` the data are equally well explained
            by ``rho_c`` anywhere near ``d*``, so a zero-width answer would overstate precision.
        ``"no-trend"``
            The jam probability does not increase with density over the sampled range: either
            the outcomes are (quasi-)separated the other way round (every jammed run at or
            below every non-jammed run; the unconstrained MLE slope runs off to ``-inf``) or
            they overlap and the unconstrained MLE slope is not positive. The constrained MLE
            is at ``w -> inf``. Bracket ``[min(0, d_min), max(1, d_max)]``,
            ``rho_c`` = midpoint of the sampled range.
        ``"ok"``
            Outcomes overlap (some non-jammed run is at a higher density than some jammed run)
            with an increasing trend: a finite interior MLE. ``low = high = rho_c``.

        For every status other than ``"ok"``, ``width`` is the bracket width ``high - low``: a
        placeholder scale, not an estimate of ``w``. ``rho_c`` and ``width`` are always finite,
        and ``low <= rho_c <= high``.

    Raises
    ------
    ValueError
        If the inputs are empty, of different lengths, non-finite or not boolean.
    """
    d = as_finite_1d(density, "density")
    y = as_bool_1d(jammed, "jammed")
    check_same_length(d, y, "density", "jammed")
    dens, _, n, k = _group(d, y)
    return _fit_grouped(dens, n, k)


def _replicate_sets(dens: np.ndarray, nb: np.ndarray, kb: np.ndarray):
    """rho_c intervals for bootstrap replicates (B, D): a point for "ok", else the bracket."""
    status, rho, low, high = _classify(dens, nb, kb)
    fit = np.flatnonzero(status == _OK)
    if fit.size:
        c, s = _standardise(dens)
        z = (dens - c) / s
        b0, b1, _ = _newton_batch(z, nb[fit], kb[fit])
        r, _, ok = _from_slope(b0, b1, c, s)
        rho[fit[ok]] = low[fit[ok]] = high[fit[ok]] = r[ok]
        nt = fit[~ok]
        if nt.size:
            present = nb[nt] > 0
            dmin = np.where(present, dens, np.inf).min(axis=1)
            dmax = np.where(present, dens, -np.inf).max(axis=1)
            status[nt] = _NOTREND
            rho[nt] = 0.5 * (dmin + dmax)
            low[nt] = np.minimum(0.0, dmin)
            high[nt] = np.maximum(1.0, dmax)
    return status, rho, low, high


def _deviance(n, k, eta):
    """Binomial deviance of counts ``k`` of ``n`` against logits ``eta`` (last axis)."""
    n = np.asarray(n, dtype=float)
    k = np.asarray(k, dtype=float)
    # 2 sum [k log(k / (n P)) + (n - k) log((n - k) / (n (1 - P)))], with log P and log(1 - P)
    # from the logit, so that P rounding to 0 or 1 far from rho_c gives no 0 * log 0
    saturated = special.xlogy(k, k) + special.xlogy(n - k, n - k) - special.xlogy(n, n)
    fitted = k * np.logaddexp(0.0, -eta) + (n - k) * np.logaddexp(0.0, eta)
    return 2.0 * np.sum(saturated + fitted, axis=-1)


def logistic_gof(density, jammed, n_resamples=1000, seed=0) -> dict:
    """Goodness of fit of the logistic jam curve: its deviance and a parametric-bootstrap p.

    With ``n_i`` runs and ``k_i`` jams at density ``rho_i`` and the fitted probabilities ``P_i``
    (the maximum-likelihood fit of :func:`fit_logistic`), the grouped deviance
    ``D = 2 sum [k ln(k / nP) + (n - k) ln((n - k) / n(1 - P))]`` and the Pearson statistic
    ``X2 = sum (k - nP)^2 / (nP(1 - P))`` both have ``densities - 2`` degrees of freedom. Their
    chi-square tails assume many runs per density and ``nP`` not small; with tens of runs per
    density and most densities far from ``rho_c`` that does not hold, so the p to read is the
    parametric bootstrap's: ``n_resamples`` tables of the same densities and runs drawn from the
    fitted probabilities, each refitted, and ``p = (1 + #{D* >= D}) / (1 + B)`` over the ``B``
    replicates whose refit is finite (a separated replicate fits its counts exactly, deviance 0,
    and would make the test too ready to reject). A small ``p`` (say < 0.05) rejects the
    logistic shape; its ``rho_c`` interval then describes a model that does not describe the
    data.

    Returns
    -------
    dict
        ``status`` (``"ok"``; else the fit's own status, or ``"too-few-densities"`` with fewer
        than three densities, and NaN statistics), ``deviance``, ``pearson``, ``df``
        (densities - 2), ``p_deviance_chi2`` and ``p_pearson_chi2`` (the asymptotic tails),
        ``p`` (the bootstrap's) and ``n_replicates`` (``B``).
    """
    d = as_finite_1d(density, "density")
    y = as_bool_1d(jammed, "jammed")
    dens, _, n, k = _group(d, y)
    df = int(dens.size) - 2
    nan = float("nan")
    out = {"status": "ok", "deviance": nan, "pearson": nan, "df": max(df, 0),
           "p_deviance_chi2": nan, "p_pearson_chi2": nan, "p": nan, "n_replicates": 0}  # fmt: skip
    status, *_ = _classify(dens, n[None, :], k[None, :])
    if status[0] != _OK or df < 1:
        out["status"] = _STATUS[int(status[0])] if status[0] != _OK else "too-few-densities"
        return out
    c, s = _standardise(dens)
    z = (dens - c) / s
    b0, b1, _ = _newton_batch(z, n[None, :], k[None, :])
    eta = b0[0] + b1[0] * z
    p_fit = special.expit(eta)
    dev = float(_deviance(n, k, eta))
    var = n * p_fit * (1 - p_fit)
    # a density where the curve is 0 or 1 to double precision adds nothing if its runs agree
    pearson = float(
        np.sum(np.divide((k - n * p_fit) ** 2, var, out=np.zeros_like(var), where=var > 0))
    )
    out.update(
        deviance=dev,
        pearson=pearson,
        p_deviance_chi2=float(stats.chi2.sf(dev, df)),
        p_pearson_chi2=float(stats.chi2.sf(pearson, df)),
    )
    rng = np.random.default_rng(seed)
    kb = rng.binomial(n, p_fit, size=(check_resamples(n_resamples), dens.size))
    nb = np.broadcast_to(n, kb.shape)
    st, *_ = _classify(dens, nb, kb)
    fit = np.flatnonzero(st == _OK)
    if fit.size:
        bb0, bb1, _ = _newton_batch(z, nb[fit], kb[fit])
        devb = _deviance(nb[fit], kb[fit], bb0[:, None] + bb1[:, None] * z)
        out["p"] = float((1 + np.count_nonzero(devb >= dev - 1e-9)) / (1 + fit.size))
    out["n_replicates"] = int(fit.size)
    return out


#: the goodness-of-fit keys :func:`critical_density` reports (prefixed ``gof_``)
GOF_KEYS = ("deviance", "df", "p", "n_replicates")


def _case_resample(inv: np.ndarray, y: np.ndarray, n_groups: int, n_resamples: int, rng):
    """Resample runs with replacement from all runs; grouped counts (B, D)."""
    n_runs = inv.size
    nb = np.empty((n_resamples, n_groups), dtype=np.int64)
    kb = np.empty((n_resamples, n_groups), dtype=np.int64)
    chunk = max(1, 2_000_000 // n_runs)
    yi = y.astype(np.int64)
    for start in range(0, n_resamples, chunk):
        stop = min(n_resamples, start + chunk)
        idx = rng.integers(0, n_runs, size=(stop - start, n_runs))
        flat = (np.arange(stop - start)[:, None] * n_groups + inv[idx]).ravel()
        size = (stop - start) * n_groups
        nb[start:stop] = np.bincount(flat, minlength=size).reshape(-1, n_groups)
        kb[start:stop] = np.bincount(flat, weights=yi[idx].ravel(), minlength=size).reshape(
            -1, n_groups
        )
    return nb, kb


def critical_density(summary, n_resamples=1000, confidence=0.95, seed=0) -> dict:
    """Critical density of the jamming transition with a bootstrap confidence interval.

    Fits :func:`fit_logistic` to all runs, then bootstraps: each replicate resamples the runs
    with replacement within each density (stratified; the number of jammed runs at a density
    with ``n`` runs of which ``k`` jammed is drawn as Binomial(n, k/n), which is the same
    distribution) and refits on the grouped counts.

    Parameters
    ----------
    summary : pandas.DataFrame
        One row per run, with columns ``density`` and ``jammed``.
    n_resamples : int, optional
        Bootstrap replicates.
    confidence : float, optional
        Confidence level in (0, 1).
    seed : int, numpy.random.Generator or numpy.random.SeedSequence, optional
        Seed for ``numpy.random.default_rng``.

    Returns
    -------
    dict
        ``rho_c``, ``width``, ``status``: from the fit on all runs (see :func:`fit_logistic`).
        ``low``, ``high``: the interval (always finite, ``low <= rho_c <= high``).
        ``method``: how it was made (below). ``n_runs``, ``n_densities``.
        ``separated_fraction``: fraction of bootstrap replicates whose refit was not ``"ok"``
        (separated, quasi-separated, all/never jammed, single density or no trend).
        ``gof_deviance``, ``gof_df``, ``gof_p``, ``gof_n_replicates``: the logistic's goodness of
        fit (:func:`logistic_gof`, drawn from the same generator after the interval's
        replicates, so the interval is as without it).

    Notes
    -----
    Each replicate contributes an interval: a point for an ``"ok"`` refit, its bracket
    otherwise. ``low`` is the ``(1 - confidence) / 2`` quantile of the replicate lower ends and
    ``high`` the ``(1 + confidence) / 2`` quantile of the upper ends; with no degenerate
    replicates this is the plain percentile interval. It is widened if needed to contain
    ``rho_c``.

    If the fit on all runs is not ``"ok"``, the interval is the union (hull) of the fit's bracket
    and that bootstrap interval: the bootstrap alone can be degenerate there (resampling
    separated data reproduces it exactly), the bracket alone ignores sampling noise. ``method``
    is then ``"bracket"`` if the bootstrap did not widen the bracket, else
    ``"bracket+<bootstrap method>"``.

    The bootstrap is ``"stratified-bootstrap-percentile"`` when every density has at least two
    runs. If some density has a single run, stratified resampling would hold it fixed and
    understate the spread, so runs are resampled from the whole table instead (case
    resampling, ``"case-bootstrap-percentile"``).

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
    y = as_bool_1d(summary_column(summary, "jammed"), "jammed")
    dens, inv, n, k = _group(d, y)
    fit = _fit_grouped(dens, n, k)

    rng = np.random.default_rng(seed)
    if np.all(n >= 2):
        kb = rng.binomial(n, k / n, size=(n_resamples, dens.size))
        nb = np.broadcast_to(n, kb.shape)
        boot = "stratified-bootstrap-percentile"
    else:
        nb, kb = _case_resample(inv, y, dens.size, n_resamples, rng)
        boot = "case-bootstrap-percentile"
    status_b, _, low_b, high_b = _replicate_sets(dens, np.ascontiguousarray(nb), kb)
    alpha = 1.0 - confidence
    b_low = float(np.quantile(low_b, alpha / 2))
    b_high = float(np.quantile(high_b, 1 - alpha / 2))

    if fit.status == "ok":
        low, high, method = min(b_low, fit.rho_c), max(b_high, fit.rho_c), boot
    else:
        low, high = min(fit.low, b_low), max(fit.high, b_high)
        method = "bracket" if (low, high) == (fit.low, fit.high) else f"bracket+{boot}"
    gof = logistic_gof(d, y, n_resamples, rng)  # after the interval's draws: it is unchanged
    return {
        "rho_c": float(fit.rho_c),
        "low": float(low),
        "high": float(high),
        "width": float(fit.width),
        "status": fit.status,
        "method": method,
        "n_runs": int(d.size),
        "n_densities": int(dens.size),
        "separated_fraction": float(np.mean(status_b != _OK)),
        **{f"gof_{key}": gof[key] for key in GOF_KEYS},
    }
