"""One pipe sweep point measured in memory: flux, waves, plugs and the run summary.

The space-time diagram of a 10-seed x 10,000-step point is about 20 million rows, so it is not
written: each run's row densities go straight into :func:`lga.analysis.waves.pipe_wave_summary` (the pipe
protocol of docs/validation.md), the flux is measured from byte grids taken every
``flux_every`` steps (:func:`lga.analysis.flux.vertical_flux`: the exact row-boundary crossings of the
step ending at each grid), the plugs and gaps (:func:`lga.analysis.plugs.plug_gap_summary`: their
densities, the flux on each branch, the speeds of the upper and lower plug fronts) from the
same data. The same run also gives the point's run summary, so the point is simulated once
(docs/outputs.md, "summary").
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from lga.analysis.flux import boundary_flux, crossings_flux
from lga.analysis.plugs import plug_gap_summary
from lga.analysis.waves import PIPE_SKIP, pipe_wave_summary
from lga.options import RunOptions
from lga.sim import Result, run_scene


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
        plugs = plug_gap_summary(dens[1:], out.snaps[j], out.snap_steps, fluid_row,
                                 flux=crossings)  # fmt: skip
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
