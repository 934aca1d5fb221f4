"""One pipe sweep point: run every seed, then measure flux and waves per run, in memory.

The space-time diagram of a 10-seed x 10,000-step point is about 20 million rows, so it is not
written: each run's row densities go straight into ``lga.waves.pipe_wave_summary`` (the pipe
protocol of docs/validation.md), and the flux is measured from byte grids taken every
``params.flux_every`` steps (``lga.waves.vertical_flux``: the exact row-boundary crossings of
the step ending at each grid); the plugs and gaps (``lga.plugs.plug_gap_summary``: their
densities, the flux on each branch, the speeds of the upper and lower plug fronts) from the
same data. One row per run is written.
"""

import dataclasses
import logging
import time

import numpy as np
from workflow_io import log_to

from lga import io
from lga.plugs import plug_gap_summary
from lga.sim import RunOptions, run_scene
from lga.waves import PIPE_SKIP, pipe_wave_summary, vertical_flux


def options(**kw):
    """RunOptions across its spellings of the snapshot interval."""
    names = {f.name for f in dataclasses.fields(RunOptions)}
    if "snapshot_every" not in names:
        kw["snap_every"] = kw.pop("snapshot_every")
    return RunOptions(**kw)


def main(snakemake):
    log_to(snakemake)
    p = snakemake.params
    start = time.perf_counter()
    res = run_scene(
        p.scene,
        dict(p.values),
        options(
            steps=int(p.steps),
            seeds=list(range(int(p.seeds))),
            master_seed=int(p.master_seed),
            spacetime=True,
            snapshot_every=int(p.flux_every),
        ),
    )
    sim_seconds = time.perf_counter() - start
    out = res.output
    dens = out.rows / np.maximum(res.fluid_per_row, 1)[None, None, :]
    fluid_row = float(np.median(res.fluid_per_row))
    steady = out.snap_steps > PIPE_SKIP
    rows = []
    for j, seed in enumerate(res.seeds):
        flux = vertical_flux(out.snaps[j, steady])
        waves = pipe_wave_summary(dens[j, 1:])  # record 0 is the initial state
        plugs = plug_gap_summary(dens[j, 1:], out.snaps[j], out.snap_steps, fluid_row)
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
    for key, text in p.point_values.items():
        cols[key] = np.full(len(rows), float(text))
    meta = {
        **res.meta,
        "point": p.point,
        "flux_every": int(p.flux_every),
        "fluid_per_row": fluid_row,
    }
    # no wall times in the file: a table is the same whatever machine made it (they go to the log)
    io.write_parquet(cols, snakemake.output[0], meta)
    logging.info(
        "%s: %d runs, simulation %.1f s, total %.1f s",
        p.point,
        len(rows),
        sim_seconds,
        time.perf_counter() - start,
    )


main(snakemake)  # noqa: F821
