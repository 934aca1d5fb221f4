"""Plugs and gaps of the pipe's density waves: the two-state (triangular) reading of the waves.

In traffic cellular automata a constant backward jam speed is what kinematic-wave theory
predicts once the flow separates into jams and free gaps (a triangular fundamental diagram;
Lübeck, Roters and Usadel 1998, Daganzo): the jam and the gap then each sit at a fixed state
``(rho, q)``, the mean density only sets how much of the pipe is jammed, and a front between the
two states moves at the Rankine-Hugoniot speed ``(q_plug - q_gap) / (rho_plug - rho_gap)``. This
module measures what that reading needs, per run:

* :func:`otsu_threshold`: the density that splits a run's block-averaged row densities into a
  dense (plug) and a dilute (gap) class;
* :func:`plug_gap_summary`: the plug and gap densities, the flux on each branch, their
  Rankine-Hugoniot speed, how well the two classes separate, and the speeds of the upper and the
  lower front of the plugs, each followed on its own (the fluxes from the exact row-boundary
  crossings of :func:`lga.analysis.flux.boundary_flux`).

Conventions as in :mod:`lga.analysis.waves`: ``rho[t, y]`` per record and row, row 0 at the top,
speeds in rows per step, positive downward (an upward front is negative). Blocks and skipped
records are the pipe protocol's (:mod:`lga.analysis.protocol`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy import ndimage, stats

from lga.analysis.flux import boundary_flux
from lga.analysis.protocol import PIPE_BLOCK, PIPE_SKIP
from lga.analysis.spacetime import as_spacetime, opening
from lga.analysis.waves import wave_velocity

__all__ = [
    "PlugGap",
    "bimodality_coefficient",
    "front_fields",
    "otsu_threshold",
    "plug_gap_summary",
]

#: rows of the centred moving average applied to each block profile before it is classified
PLUG_SMOOTH = 5
#: shortest plug or gap kept, in rows (shorter runs of one class are noise)
PLUG_MIN_WIDTH = 3
#: standard deviation (rows) of the Gaussian that turns front positions into a field whose
#: ridge speed :func:`lga.analysis.waves.wave_velocity` can follow
FRONT_SIGMA = 1.5
#: lags (in blocks) over which the front ridges are followed: the pipe protocol's 10 blocks
FRONT_LAGS = 10


def otsu_threshold(values, bins: int = 256) -> float:
    """Otsu's threshold: the split of ``values`` that maximises the between-class variance.

    Computed on a histogram of ``bins`` equal bins between the smallest and the largest value;
    the threshold is the upper edge of the last bin of the lower class. Deterministic.

    Parameters
    ----------
    values : array_like of float
        At least two distinct finite values.
    bins : int
        Histogram bins.

    Returns
    -------
    float
    """
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v)]
    if v.size < 2 or v.min() == v.max():
        raise ValueError("otsu_threshold needs at least two distinct finite values")
    hist, edges = np.histogram(v, bins=int(bins))
    mids = 0.5 * (edges[1:] + edges[:-1])
    w0 = np.cumsum(hist)[:-1].astype(float)
    w1 = v.size - w0
    s0 = np.cumsum(hist * mids)[:-1]
    m0 = s0 / np.maximum(w0, 1)
    m1 = (np.sum(hist * mids) - s0) / np.maximum(w1, 1)
    between = w0 * w1 * (m0 - m1) ** 2
    between[(w0 == 0) | (w1 == 0)] = -1.0
    return float(edges[1 + int(np.argmax(between))])


def bimodality_coefficient(values) -> float:
    """Sarle's bimodality coefficient of a sample (see :class:`PlugGap`); NaN below 4 values."""
    v = np.asarray(values, dtype=float).ravel()
    n = v.size
    if n < 4 or v.min() == v.max():
        return float("nan")
    g = stats.skew(v, bias=False)
    k = stats.kurtosis(v, fisher=True, bias=False)
    return float((g**2 + 1) / (k + 3 * (n - 1) ** 2 / ((n - 2) * (n - 3))))


def _plug_mask(xs: np.ndarray, threshold: float) -> np.ndarray:
    """Plug mask per block: above the threshold, runs of either class shorter than
    :data:`PLUG_MIN_WIDTH` rows removed (a short plug becomes gap, then a short gap plug)."""
    dense = opening(xs > threshold, PLUG_MIN_WIDTH, True, outside=False)
    return ~opening(~dense, PLUG_MIN_WIDTH, True, outside=False)


def front_fields(mask: np.ndarray, sigma: float = FRONT_SIGMA) -> tuple[np.ndarray, np.ndarray]:
    """Upper and lower plug fronts of a (T, H) plug mask on a ring, as smooth fields.

    The upper front of a plug is its top row (dense, the row above not), the lower front its
    bottom row (dense, the row below not). Each indicator is convolved along the rows with a
    Gaussian of ``sigma`` rows (wrapping), so that the ridge of its space-time correlation
    (:func:`lga.analysis.waves.wave_velocity`) is the speed of that front.

    Returns
    -------
    upper, lower : ndarray of float, shape (T, H)
    """
    m = np.asarray(mask, dtype=bool)
    upper = m & ~np.roll(m, 1, axis=1)
    lower = m & ~np.roll(m, -1, axis=1)
    f = [
        ndimage.gaussian_filter1d(e.astype(float), sigma, axis=1, mode="wrap")
        for e in (upper, lower)
    ]
    return f[0], f[1]


class PlugGap(NamedTuple):
    """Plugs and gaps of one pipe run (:func:`plug_gap_summary`).

    Attributes
    ----------
    threshold : float
        The Otsu density separating plugs from gaps (block-averaged, smoothed rows).
    rho_plug, rho_gap : float
        Mean density of the plug and the gap rows (unsmoothed block means).
    plug_fraction : float
        Share of (row, block) pairs in plugs.
    bimodality : float
        Sarle's bimodality coefficient ``(skew^2 + 1) / (excess kurtosis + 3 (n - 1)^2 / ((n -
        2)(n - 3)))`` of the smoothed block densities (``scipy.stats`` skewness and kurtosis,
        bias-corrected): 1/3 for a Gaussian, 5/9 for a uniform distribution, above 5/9 for two
        separated states; below it the threshold only cuts one continuous distribution in two.
    q_plug, q_gap : float
        Flux on each branch: mean downward crossings per step and fluid cell of a row through
        the boundaries inside plugs (both adjacent rows plug) and inside gaps; NaN without grids.
    c_rh : float
        Rankine-Hugoniot speed of a front between the two states, ``(q_plug - q_gap) /
        (rho_plug - rho_gap)``, rows per step.
    c_upper, c_lower : float
        Speeds of the upper and the lower plug fronts (ridge speeds of :func:`front_fields`),
        rows per step; NaN where the front field is flat.
    upper_status, lower_status : str
        :class:`lga.analysis.waves.WaveVelocity` status of each.
    plugs : float
        Mean number of plugs per block.
    """

    threshold: float
    rho_plug: float
    rho_gap: float
    plug_fraction: float
    bimodality: float
    q_plug: float
    q_gap: float
    c_rh: float
    c_upper: float
    c_lower: float
    upper_status: str
    lower_status: str
    plugs: float


def plug_gap_summary(
    rho,
    snaps=None,
    snap_steps=None,
    fluid_per_row: float = 1.0,
    block: int = PIPE_BLOCK,
    skip: int = PIPE_SKIP,
    flux=None,
) -> PlugGap:
    """Plugs and gaps of one pipe run, from its row densities (and, for the fluxes, its grids).

    Protocol (the pipe's, :func:`lga.studies.pipe.pipe_wave_summary`): records ``skip ..`` of
    ``rho`` averaged over blocks of ``block`` steps; each block profile is smoothed over
    :data:`PLUG_SMOOTH` rows (wrapping) and classified with the run's Otsu threshold
    (:func:`otsu_threshold` over all its blocks and rows), runs shorter than
    :data:`PLUG_MIN_WIDTH` rows being merged into their surroundings. The densities are the
    unsmoothed block means over each class. A grid taken at step ``s`` belongs to the block
    holding record ``s``; its boundary fluxes (:func:`lga.analysis.flux.boundary_flux`) count
    for plugs where both adjacent rows are plug in that block, for gaps where both are gap.

    Parameters
    ----------
    rho : array_like, shape (T, H)
        Row density at every step of one run, ``rho[t]`` after step ``t + 1`` (the initial
        record left out, as for ``pipe_wave_summary``); periodic rows.
    snaps : array_like of uint8, shape (S, H, W), optional
        Byte grids of the same run.
    snap_steps : array_like of int, shape (S,), optional
        Step after which each grid was taken.
    fluid_per_row : float
        Fluid cells of a row: converts the fluxes to particles per cell per step.
    block, skip : int
        As in ``pipe_wave_summary``.
    flux : array_like of int, shape (S, H), optional
        ``boundary_flux(snaps)``, where the caller has it already (``lga.studies.pipe.measure``).

    Returns
    -------
    PlugGap
    """
    x = as_spacetime(rho)[skip:]
    T, H = x.shape
    nb = T // block
    if nb < 2 * FRONT_LAGS:
        raise ValueError(f"need at least {skip + 2 * FRONT_LAGS * block} records, got {T + skip}")
    xb = x[: nb * block].reshape(nb, block, H).mean(axis=1)
    xs = ndimage.uniform_filter1d(xb, PLUG_SMOOTH, axis=1, mode="wrap")
    thr = otsu_threshold(xs)
    mask = _plug_mask(xs, thr)
    nan = float("nan")
    if mask.all() or not mask.any():
        return PlugGap(
            thr, nan, nan, float(mask.mean()), nan, nan, nan, nan, nan, nan, "flat", "flat", 0.0
        )
    rho_plug, rho_gap = float(xb[mask].mean()), float(xb[~mask].mean())
    bc = bimodality_coefficient(xs)
    q_plug = q_gap = nan
    if snaps is not None:
        steps = np.asarray(snap_steps, dtype=np.int64)
        b = (steps - 1 - skip) // block  # record steps - 1 of rho, minus skip
        ok = (steps - 1 >= skip) & (b < nb)
        if ok.any():
            if flux is None:
                F = boundary_flux(np.asarray(snaps)[ok])  # (S, H): boundary r
            else:
                F = np.asarray(flux)[ok]
            F = F.astype(float)
            m = mask[b[ok]]
            both_plug = m & np.roll(m, 1, axis=1)
            both_gap = ~m & ~np.roll(m, 1, axis=1)
            if both_plug.any():
                q_plug = float(F[both_plug].mean() / fluid_per_row)
            if both_gap.any():
                q_gap = float(F[both_gap].mean() / fluid_per_row)
    c_rh = (q_plug - q_gap) / (rho_plug - rho_gap)
    upper, lower = front_fields(mask)
    vu = wave_velocity(upper, lags=FRONT_LAGS, dt=block)
    vl = wave_velocity(lower, lags=FRONT_LAGS, dt=block)
    starts = mask & ~np.roll(mask, 1, axis=1)
    return PlugGap(
        thr,
        rho_plug,
        rho_gap,
        float(mask.mean()),
        bc,
        q_plug,
        q_gap,
        float(c_rh),
        float(vu.velocity),
        float(vl.velocity),
        vu.status,
        vl.status,
        float(starts.sum(axis=1).mean()),
    )
