"""The pipe study: one sweep point measured in memory, the wave protocol, the flux-density fit.

The space-time diagram of a 10-seed x 10,000-step point is about 20 million rows, so it is not
written: :func:`measure` sends each run's row densities straight into :func:`pipe_wave_summary`
(the pipe protocol of docs/validation.md, its settings in :mod:`lga.analysis.protocol`), the
flux is measured from byte grids taken every ``flux_every`` steps
(:func:`lga.analysis.flux.vertical_flux`: the exact row-boundary crossings of the step ending at
each grid), the plugs and gaps (:func:`lga.analysis.plugs.plug_gap_summary`: their densities,
the flux on each branch, the speeds of the upper and lower plug fronts) from the same data. The
same run also gives the point's run summary, so the point is simulated once (docs/outputs.md,
"summary"). :func:`fit_flux` fits the flux-density relation ``J(rho)`` of a sweep's points and
its slope ``dJ/drho``, the kinematic-wave speed that the measured wave speed is compared with.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from lga.analysis.flux import boundary_flux, crossings_flux
from lga.analysis.plugs import plug_gap_summary
from lga.analysis.protocol import (
    PIPE_BLOCK,
    PIPE_COHERENCE_LAG,
    PIPE_FIT,
    PIPE_NPERSEG,
    PIPE_SEGMENT,
    PIPE_SKIP,
)
from lga.analysis.spacetime import as_spacetime
from lga.analysis.spectra import power_spectrum, segment_density, spectrum_exponent
from lga.analysis.waves import count_shocks, ridge_coherence, shock_trend, wave_velocity
from lga.options import RunOptions
from lga.sim import Result, run_scene

__all__ = ["FluxFit", "PointRun", "fit_flux", "measure", "pipe_wave_summary", "summary_result"]


def pipe_wave_summary(rho, block: int = PIPE_BLOCK, skip: int = PIPE_SKIP) -> dict:
    """The pipe's wave numbers for one run: speed, coherence, shock counts, spectrum exponent.

    Parameters
    ----------
    rho : array_like, shape (T, H)
        Row density of one run at every step (``T`` records, ``dt = 1``), periodic rows.
    block : int
        The space-time diagram is averaged over blocks of ``block`` steps before the speed,
        coherence and shocks are measured (see :data:`~lga.analysis.protocol.PIPE_BLOCK`).
    skip : int
        Records left out at the start.

    Returns
    -------
    dict
        ``velocity`` (rows per step, negative = upward;
        :func:`~lga.analysis.waves.wave_velocity` on the block means with lags of 1..10
        blocks), ``coherence`` (:func:`~lga.analysis.waves.ridge_coherence` at
        :data:`~lga.analysis.protocol.PIPE_COHERENCE_LAG` steps), ``shocks_early`` /
        ``shocks_late`` (mean shock count in the first and last 10 % of the blocks,
        :func:`~lga.analysis.waves.count_shocks` with ``smooth=5``), ``alpha`` and ``alpha_se``
        (:func:`~lga.analysis.spectra.spectrum_exponent` of the segment density, unblocked,
        fitted over :data:`~lga.analysis.protocol.PIPE_FIT`) and ``status`` of the speed estimate.
    """
    x = as_spacetime(rho)[skip:]
    T, H = x.shape
    n = (T // block) * block
    if n < 12 * block:
        raise ValueError(f"need at least {skip + 12 * block} records, got {T + skip}")
    xb = x[:n].reshape(-1, block, H).mean(axis=1)
    v = wave_velocity(xb, lags=10, dt=block)
    coh = ridge_coherence(
        xb, lag=max(1, PIPE_COHERENCE_LAG // block), velocity=v.velocity, dt=block
    )
    trend = shock_trend(count_shocks(xb, smooth=5))
    freqs, power = power_spectrum(segment_density(x, PIPE_SEGMENT), nperseg=min(PIPE_NPERSEG, T))
    fit = spectrum_exponent(freqs, power, fmin=PIPE_FIT[0], fmax=PIPE_FIT[1])
    return {
        "velocity": float(v.velocity),
        "coherence": float(coh),
        "shocks_early": float(trend.early),
        "shocks_late": float(trend.late),
        "alpha": float(fit.alpha),
        "alpha_se": float(fit.stderr),
        "status": v.status,
    }


@dataclass(frozen=True)
class PointRun:
    """How a pipe sweep point is run: the sweep's run options (lga.sweeps.spec.Sweep)."""

    steps: int
    seeds: int
    master_seed: int
    flux_every: int
    record_every: int = 0  # of the sweep's summary files (0: the sweep keeps no trace)
    quiet_steps: int = 500
    precision_bits: int = 16


def measure(scene: str, values: Mapping[str, str], run: PointRun) -> tuple[dict, Result]:
    """Simulate one point and measure every run: ``(columns, result)``.

    ``columns`` has one row per run (seed, J, J_se, q, flux_samples, moving_fraction, the wave
    summary and the plug summary); ``result`` is the :class:`lga.sim.Result`, whose
    :meth:`~lga.sim.Result.summary` is the point's run summary (write it with
    :func:`summary_result`).
    """
    res = run_scene(
        scene,
        dict(values),
        RunOptions(
            steps=run.steps,
            seeds=list(range(run.seeds)),
            master_seed=run.master_seed,
            precision_bits=run.precision_bits,
            quiet_steps=run.quiet_steps,
            spacetime=True,
            snapshot_every=run.flux_every,
        ),
    )
    out = res.output
    per_row = np.maximum(res.fluid_per_row, 1)[None, :]
    dens = np.empty(out.rows.shape[1:])  # one run's row densities, one buffer for all runs
    fluid_row = float(np.median(res.fluid_per_row))
    steady = out.snap_steps > PIPE_SKIP
    rows = []
    for j, seed in enumerate(res.seeds):
        np.divide(out.rows[j], per_row, out=dens)
        # the crossings of every row boundary at every grid, once for the flux and the plugs
        crossings = boundary_flux(out.snaps[j])
        flux = crossings_flux(crossings[steady])  # vertical_flux of the steady grids
        waves = pipe_wave_summary(dens[1:])  # record 0 is the initial state
        plugs = plug_gap_summary(dens[1:], out.snaps[j], out.snap_steps, fluid_row, flux=crossings)
        rows.append(
            {
                "seed": int(seed),
                "J": float(flux.mean()),
                "J_se": float(flux.std(ddof=1) / np.sqrt(flux.size)),
                "q": float(flux.mean()) / fluid_row,
                "flux_samples": int(flux.size),
                "moving_fraction": float(out.rec_mov[j, out.n_rec[j] - 1] / out.initial[j]),
                **waves,
                **plugs._asdict(),
            }
        )
    cols = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    return cols, res


def summary_result(res: Result, run: PointRun) -> Result:
    """``res`` with the metadata ``lga run --summary`` gives the same point.

    The measuring run records the trace at every step (the moving fraction needs its last
    record); a summary does not depend on the trace, and the sweep's own summary files name the
    sweep's ``record_every`` (0 without a trace output), so the summary written from this run is
    the file the sweep's simulation job would have written (tests/test_kinematic.py).
    """
    return replace(res, meta={**res.meta, "record_every": int(run.record_every)})


# --------------------------------------------------------------------------------------------
# the flux-density relation of a sweep and its slope (the kinematic-wave test: c = dJ/drho)


class FluxFit(NamedTuple):
    """Smoothing fit of a flux-density relation (:func:`fit_flux`).

    Attributes
    ----------
    degree : int
        Polynomial degree chosen by AIC.
    coef : ndarray
        Coefficients, highest power first (``numpy.polyval``).
    chi2, dof, aic : float, int, float
        Weighted residual sum of squares, degrees of freedom, ``chi2 + 2 (degree + 1)``.
    grid : ndarray
        Densities at which ``value`` and ``slope`` are tabulated.
    value, value_low, value_high : ndarray
        Fitted flux and its bootstrap percentile band.
    slope, slope_low, slope_high : ndarray
        ``dJ/drho`` of the fit and its bootstrap percentile band.
    n_resamples : int
    """

    degree: int
    coef: np.ndarray
    chi2: float
    dof: int
    aic: float
    grid: np.ndarray
    value: np.ndarray
    value_low: np.ndarray
    value_high: np.ndarray
    slope: np.ndarray
    slope_low: np.ndarray
    slope_high: np.ndarray
    n_resamples: int


def _wpoly(x, m, se, degree):
    coef = np.polyfit(x, m, degree, w=1.0 / se)
    chi2 = float(np.sum(((m - np.polyval(coef, x)) / se) ** 2))
    return coef, chi2


def _means_se(per_point):
    m = np.array([v.mean() for v in per_point])
    se = np.array([v.std(ddof=1) / np.sqrt(v.size) for v in per_point])
    floor = se[se > 0].min() if np.any(se > 0) else 1.0
    return m, np.where(se > 0, se, floor)


def fit_flux(
    rho,
    J_per_seed,
    degrees=(2, 3, 4, 5, 6),
    grid=None,
    n_resamples: int = 1000,
    confidence: float = 0.95,
    seed=0,
) -> FluxFit:
    """Weighted polynomial fit of ``J(rho)`` and its slope, with bootstrap bands over seeds.

    The per-density mean flux is fitted by least squares with weights ``1 / se`` (``se`` =
    standard error over the seeds of that density); the degree is the one of ``degrees`` with
    the smallest ``AIC = chi2 + 2 (degree + 1)`` (degrees with no residual degree of freedom are
    skipped). The band: resample the seeds with replacement within each density, refit with
    the chosen degree, take percentiles of the fitted value and slope at each grid point. The
    smoothing bias of a polynomial that is too stiff is not in the band; the AIC choice is what
    guards against it (check ``chi2 / dof`` near 1).

    Parameters
    ----------
    rho : array_like, shape (n,)
        Distinct densities.
    J_per_seed : sequence of array_like
        Per density, the flux of each seed (at least 2 each).
    degrees : sequence of int
        Candidate degrees.
    grid : array_like, optional
        Where to tabulate; default 200 points over ``[min(rho), max(rho)]``.
    n_resamples, confidence, seed : optional
        Bootstrap settings.

    Returns
    -------
    FluxFit
    """
    x = np.asarray(rho, dtype=float).ravel()
    per = [np.asarray(v, dtype=float).ravel() for v in J_per_seed]
    if len(per) != x.size:
        raise ValueError(f"J_per_seed has {len(per)} densities, rho has {x.size}")
    if np.unique(x).size != x.size:
        raise ValueError("rho must hold distinct densities")
    if any(v.size < 2 for v in per):
        raise ValueError("fit_flux needs at least 2 seeds per density")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1); got {confidence!r}")
    cands = [int(d) for d in degrees if int(d) + 1 < x.size]
    if not cands:
        raise ValueError(
            f"no degree in {tuple(degrees)} leaves a residual dof with {x.size} points"
        )
    g = np.linspace(x.min(), x.max(), 200) if grid is None else np.asarray(grid, dtype=float)
    m, se = _means_se(per)
    best = None
    for d in cands:
        coef, chi2 = _wpoly(x, m, se, d)
        aic = chi2 + 2 * (d + 1)
        if best is None or aic < best[3]:
            best = (d, coef, chi2, aic)
    deg, coef, chi2, aic = best
    rng = np.random.default_rng(seed)
    vals, slopes = [], []
    for _ in range(int(n_resamples)):
        mb, seb = _means_se([v[rng.integers(0, v.size, v.size)] for v in per])
        cb, _ = _wpoly(x, mb, seb, deg)
        vals.append(np.polyval(cb, g))
        slopes.append(np.polyval(np.polyder(cb), g))
    a = (1.0 - confidence) / 2
    vals, slopes = np.array(vals), np.array(slopes)
    return FluxFit(
        deg,
        coef,
        float(chi2),
        int(x.size - deg - 1),
        float(aic),
        g,
        np.polyval(coef, g),
        np.quantile(vals, a, axis=0),
        np.quantile(vals, 1 - a, axis=0),
        np.polyval(np.polyder(coef), g),
        np.quantile(slopes, a, axis=0),
        np.quantile(slopes, 1 - a, axis=0),
        int(n_resamples),
    )
