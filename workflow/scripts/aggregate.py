"""Concatenate a sweep's per-point summaries and compute per-point statistics.

The inputs are the summaries, or for a sweep run with chunk manifests the manifests
(``chunks/chunkI.json``): then each point's summary is found in the sweep's folder and checked
against the SHA-256 its manifest records. Every summary's metadata must stand for its point
(scene, the parameters the point fixes, seeds, steps, master seed: ``params.expect``), so a file
copied from another point is refused, naming it, instead of being aggregated."""

import logging
from pathlib import Path

import numpy as np
from workflow_io import check_points, log_to

from lga.analysis.stats import point_stats
from lga.io import read_many, write_table
from lga.sweeps.batch import file_digest, read_manifests


def summary_paths(inputs, points, root):
    """The summary of every point, in the sweep's point order: the inputs themselves, or
    from the manifests among them (every point must be listed, with the file unchanged)."""
    if not inputs or not str(inputs[0]).endswith(".json"):
        return list(inputs)
    records = read_manifests(inputs)
    paths = []
    for point in points:
        record = records.get(point)
        if record is None:
            raise ValueError(f"point {point} is in none of the {len(inputs)} chunk manifests")
        path = Path(root) / point / "summary.parquet"
        try:
            same = file_digest(path) == record["files"]["summary.parquet"]
        except OSError:
            same = False
        if not same:
            raise ValueError(
                f"{path} is missing or differs from its chunk manifest; delete the manifest "
                f"of point {point} (in {Path(root) / 'chunks'}) and run the workflow again"
            )
        paths.append(str(path))
    return paths


def aggregate(
    paths, points, sweep, by, confidence, n_resamples, seed, out_summary, out_stats, expect
):
    if len(paths) != len(points):
        raise ValueError(f"{len(paths)} summary files for {len(points)} points")
    summary, metas, rows = read_many(paths)
    check_points(paths, points, expect, metas)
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
        paths=summary_paths(list(smk.input), smk.params.points, smk.params.root),
        points=smk.params.points,
        sweep=smk.params.sweep,
        by=smk.params.by,
        confidence=smk.params.confidence,
        n_resamples=smk.params.n_resamples,
        seed=smk.params.seed,
        out_summary=smk.output.summary,
        out_stats=smk.output.stats,
        expect=smk.params.expect,
    )
