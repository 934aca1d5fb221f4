"""Concatenate a sweep's per-point summaries and compute per-point statistics."""

import logging

import numpy as np
from workflow_io import log_to

from lga.io import read_many, write_table
from lga.stats import point_stats


def aggregate(paths, points, sweep, by, confidence, n_resamples, seed, out_summary, out_stats):
    if len(paths) != len(points):
        raise ValueError(f"{len(paths)} summary files for {len(points)} points")
    summary, metas, rows = read_many(paths)
    summary.insert(0, "sweep", sweep)
    summary.insert(1, "point", np.repeat(np.array(points, dtype=object), rows))
    meta = {"sweep": sweep, "by": by, "points": dict(zip(points, metas, strict=True))}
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
