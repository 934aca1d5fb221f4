"""Logging of the workflow scripts' jobs (no plotting imports).

Files are read and written with :mod:`lga.io` (``read_meta``, ``write_table``,
``read_snapshots``: atomic writers, one reader); the two names below are re-exported from there
for scripts that import them from here.
"""

import logging
import sys

from lga.io import CorruptFileError, read_meta, remove_written, write_table
from lga.sweeps.points import PointFileError, check_point_meta, expected_meta

__all__ = ["check_points", "fit_job", "log_to", "read_meta", "write_table"]


def check_points(paths, points, expect, metas=None):
    """Refuse a per-point file whose metadata stand for another point than the one it is read
    for (a file copied from another point's folder, or left by another sweep): one line naming
    the file and the first value that differs (:func:`lga.sweeps.points.check_point_meta`).

    ``expect``: what the sweep's points stand for (the rule's param ``expect``: scene, fixed,
    points, seeds, steps, master_seed); ``metas``: the files' metadata if already read."""
    paths, points = list(paths), list(points)
    if len(paths) != len(points):
        raise ValueError(f"{len(paths)} files for {len(points)} points")
    if metas is None:
        metas = [read_meta(path) for path in paths]
    for path, point, meta in zip(paths, points, metas, strict=True):
        check_point_meta(path, meta, **expected_meta(expect, point))


def log_to(snakemake):
    """Send logging, warnings and an uncaught exception of a script job to its log file."""
    logging.basicConfig(
        filename=snakemake.log[0] if snakemake.log else None,
        level=logging.INFO,
        format="%(asctime)s %(levelname)s %(message)s",
        force=True,
    )
    logging.captureWarnings(True)

    def log_exception(kind, value, tb):
        if isinstance(value, KeyboardInterrupt):  # Ctrl-C: no job output left half done
            removed = remove_written()
            logging.getLogger().error("interrupted; removed %s", [str(p) for p in removed])
            print("interrupted", file=sys.stderr)
            return
        if isinstance(value, CorruptFileError | PointFileError):  # one line: file, way out
            logging.getLogger().error("%s", value)
            print(f"error: {value}", file=sys.stderr)
            return
        logging.getLogger().error("failed", exc_info=(kind, value, tb))
        sys.__excepthook__(kind, value, tb)

    sys.excepthook = log_exception


def fit_job(snakemake):
    """The arguments of a job that fits one sweep table into another (``critical``,
    ``clog_width``): input and output path and the rule's bootstrap parameters."""
    return {
        "path": snakemake.input[0],
        "sweep": snakemake.params.sweep,
        "by": snakemake.params.by,
        "confidence": snakemake.params.confidence,
        "n_resamples": snakemake.params.n_resamples,
        "seed": snakemake.params.seed,
        "out": snakemake.output[0],
    }
