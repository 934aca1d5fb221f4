"""Concatenate a sweep's per-point summaries and compute per-point statistics."""

import logging

import pandas as pd
from workflow_io import log_to

from lga.io import read_meta, write_table
from lga.stats import point_stats


def aggregate(paths, points, sweep, by, confidence, n_resamples, seed, out_summary, out_stats):
    frames = []
    for path, point in zip(paths, points, strict=True):
        frame = pd.read_parquet(path)
        frame.insert(0, "sweep", sweep)
        frame.insert(1, "point", point)
        frames.append(frame)
    summary = pd.concat(frames, ignore_index=True)
    meta = {
        "sweep": sweep,
        "by": by,
        "points": {point: read_meta(path) for path, point in zip(paths, points, strict=True)},
    }
    write_table(summary, out_summary, meta)
    logging.info("%s: %d runs at %d points", sweep, len(summary), len(points))

    stats = point_stats(summary, by=by, confidence=confidence, n_resamples=n_resamples, seed=seed)
    stats.insert(0, "sweep", sweep)
    meta.update(confidence=confidence, n_resamples=n_resamples, seed=seed)
    write_table(stats, out_stats, {key: meta[key] for key in meta if key != "points"})
    logging.info("stats:\n%s", stats.to_string())


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    log_to(smk)
    aggregate(
        paths=list(smk.input),
        points=smk.params.points,
        sweep=smk.params.sweep,
        by=smk.params.by,
        confidence=smk.params.confidence,
        n_resamples=smk.params.n_resamples,
        seed=smk.params.seed,
        out_summary=smk.output.summary,
        out_stats=smk.output.stats,
    )
