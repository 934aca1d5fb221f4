"""Pipe sweep points, several per job: run every seed of each point, then measure flux, waves
and plugs per run in memory (lga.studies.pipe.measure), writing one row per run
(``kinematic.parquet``) and the point's run summary (``summary.parquet``, the file ``lga run
--summary`` writes: the sweep's points are simulated here only)."""

import logging
import time

import numpy as np
from workflow_io import log_to

from lga import io
from lga.studies.pipe import PointRun, measure, summary_result


def main(snakemake):
    log_to(snakemake)
    p = snakemake.params
    run = PointRun(**p.run)
    for point, kinematic, summary in zip(
        p.points, snakemake.output.kinematic, snakemake.output.summary, strict=True
    ):
        start = time.perf_counter()
        cols, res = measure(p.scene, p.values[point], run)
        for key, text in p.point_values[point].items():
            cols[key] = np.full(len(cols["seed"]), float(text))
        meta = {
            **res.meta,
            "point": point,
            "flux_every": run.flux_every,
            "fluid_per_row": float(np.median(res.fluid_per_row)),
        }
        # no wall times in the files: a table is the same whatever machine made it (the log has them)
        io.write_parquet(cols, kinematic, meta)
        io.write_result(summary_result(res, run), {"summary": summary})
        logging.info("%s: %d runs, %.1f s", point, len(cols["seed"]), time.perf_counter() - start)


main(snakemake)  # noqa: F821
