"""One point of the interplay sweep (jamming and density waves in one container): run every
seed and measure each run in memory (lga.studies.interplay.measure_point), then write one row
per run (``interplay_runs.parquet``), every clog and control window (``interplay_events``, with
the point's permutation tests in its metadata) and the event-triggered profiles
(``interplay_profiles``)."""

import logging
import time

import numpy as np
from workflow_io import log_to

from lga import io
from lga.studies.interplay import measure_point


def main(snakemake):
    log_to(snakemake)
    p = snakemake.params
    start = time.perf_counter()
    seeds = list(range(int(p.seeds)))
    out = measure_point(p.scene, p.values, int(p.steps), seeds, int(p.master_seed), p.measure)
    cols = out.runs
    for key, text in p.point_values.items():
        cols[key] = np.full(len(cols["seed"]), float(text))
    info = {
        **out.meta,
        "seeds": seeds,
        "point": p.point,
        "measure": dict(p.measure),
        "outlet_row": out.outlet_row,
    }
    io.write_parquet(cols, snakemake.output.runs, info)
    io.write_parquet(out.events, snakemake.output.events, {**info, "triggered": out.triggered})
    io.write_parquet(out.profiles, snakemake.output.profiles, info)
    logging.info("%s: %d runs, %.1f s", p.point, len(cols["seed"]), time.perf_counter() - start)


main(snakemake)  # noqa: F821
