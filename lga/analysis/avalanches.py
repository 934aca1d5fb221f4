"""Avalanches and clog times of the recirculating protocol, with what the protocol adds removed.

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
* :func:`fit_size_laws`: ``ln <s> = a + c D^n`` with ``n`` free (profile likelihood interval),
  the same with ``n = 2`` (Thomas and Durian 2015: no critical width in 2-D) and ``n = 1``,
  and the divergence ``A (D_c - D)^-gamma`` (Zuriguel et al. 2005), each with its chi-square
  goodness of fit, the nested tests of ``n = 2`` and ``n = 1`` against ``n`` free, and AIC.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pandas as pd
from scipy import optimize, stats

from lga.analysis.clogging import compare_size_laws
from lga.analysis.stats import CI

__all__ = ["avalanche_records", "censored_mean_size", "fit_size_laws"]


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
            r = stats.bootstrap((s, e), stat, paired=True, vectorized=True, confidence_level=confidence,
                                n_resamples=int(n_resamples), method=method, random_state=seed)  # fmt: skip
        except Exception:  # pragma: no cover - BCa undefined on degenerate samples
            continue
        lo, hi = float(r.confidence_interval.low), float(r.confidence_interval.high)
        if np.isfinite(lo) and np.isfinite(hi):
            return CI(est, min(lo, est), max(hi, est), method)
    return CI(est, est, est, "degenerate")  # pragma: no cover


class SizeLaw(NamedTuple):
    """One law fitted to ``ln <s>`` against ``D`` (:func:`fit_size_laws`).

    ``law``: ``"power-n"`` (``a + c D^n``, ``n`` free), ``"power-2"`` (``n = 2``), ``"power-1"``
    (``n = 1``) or ``"divergence"``; ``params``: name -> :class:`lga.analysis.stats.CI` (Wald intervals
    of ``a``, ``c``; profile-likelihood interval of ``n``); ``chi2``, ``dof``, ``pvalue``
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
    :func:`lga.analysis.clogging.compare_size_laws`, whose divergence fit is reused). For fixed ``n``
    the model is linear in ``(a, c)``; ``n`` is found by minimising the profile ``chi2(n)``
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
    chis = np.array([chi(n) for n in grid])
    j = int(np.argmin(chis))
    lo_g, hi_g = grid[max(j - 1, 0)], grid[min(j + 1, grid.size - 1)]
    res = optimize.minimize_scalar(
        chi, bounds=(lo_g, hi_g), method="bounded", options={"xatol": 1e-8}
    )
    n_hat = float(res.x) if res.fun <= chis[j] else float(grid[j])
    chi_min = chi(n_hat)
    status = "ok" if 0 < j < grid.size - 1 else "n-at-bound"

    def edge(a, b):
        f = lambda n: chi(n) - chi_min - thr  # noqa: E731
        return float(optimize.brentq(f, a, b)) if f(a) * f(b) < 0 else None

    n_lo = edge(n_bounds[0], n_hat) if n_hat > n_bounds[0] else None
    n_hi = edge(n_hat, n_bounds[1]) if n_hat < n_bounds[1] else None
    n_ci = CI(n_hat, n_lo if n_lo is not None else n_bounds[0], n_hi if n_hi is not None else n_bounds[1],
              "profile" if n_lo is not None and n_hi is not None else "profile-open")  # fmt: skip

    def law(name, n, k_par, extra):
        beta, c2, cov = _power_fit(D, y, w, n)
        se_b = np.sqrt(np.diag(cov))
        dof = N - k_par
        p = float(stats.chi2.sf(c2, dof)) if dof > 0 else math.nan
        params = {"a": CI(float(beta[0]), float(beta[0] - z * se_b[0]), float(beta[0] + z * se_b[0]), "wald"),
                  "c": CI(float(beta[1]), float(beta[1] - z * se_b[1]), float(beta[1] + z * se_b[1]), "wald"),
                  **extra}  # fmt: skip
        lr = math.nan if k_par == 3 else float(stats.chi2.sf(max(c2 - chi_min, 0.0), 1))
        return SizeLaw(name, params, c2, dof, p, bool(dof > 0 and p < alpha), c2 + 2 * k_par, lr,
                       status if k_par == 3 else "ok")  # fmt: skip

    out = [
        law("power-n", n_hat, 3, {"n": n_ci}),
        law("power-2", 2.0, 2, {}),
        law("power-1", 1.0, 2, {}),
    ]
    div = compare_size_laws(D, m, s, confidence).divergence
    p = float(stats.chi2.sf(div.chi2, div.dof)) if div.dof > 0 else math.nan
    out.append(SizeLaw("divergence", div.params, div.chi2, div.dof, p, bool(div.dof > 0 and p < alpha),
                       div.aic, math.nan, div.status))  # fmt: skip
    return out
