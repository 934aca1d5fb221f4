"""Per-run density-wave numbers of a sweep with space-time output (the pipe protocol of
docs/validation.md, lga.studies.pipe.pipe_wave_summary): one row per point and seed."""

import logging

import numpy as np
import pandas as pd
from workflow_io import check_points, log_to, read_meta, write_table

from lga.io import read_frame
from lga.studies.pipe import pipe_wave_summary


def spacetime_grids(path):
    """(seed, density array (T, H)) of every run of one space-time file."""
    table = read_frame(path, columns=["seed", "step", "row", "density"])
    for seed, group in table.groupby("seed", sort=True):
        grid = group.pivot(index="step", columns="row", values="density").sort_index()
        yield int(seed), grid.to_numpy(dtype=float)


def waves(paths, points, sweep, out, expect):
    rows = []
    metas = [read_meta(path) for path in paths]
    check_points(paths, points, expect, metas)
    for path, point, meta in zip(paths, points, metas, strict=True):
        params = meta.get("params", {})
        for seed, grid in spacetime_grids(path):
            summary = pipe_wave_summary(grid)
            rows.append(
                {
                    "sweep": sweep,
                    "point": point,
                    "seed": seed,
                    **summary,
                    **{
                        k: params[k]
                        for k in ("density", "landing", "p", "g", "wall_roughness")
                        if k in params
                    },
                }
            )
            logging.info("%s seed %d: %s", point, seed, summary)
    frame = pd.DataFrame(rows)
    write_table(frame, out, {"sweep": sweep, "protocol": "lga.studies.pipe.pipe_wave_summary"})
    logging.info("%s: %d runs; mean speed %.4f", sweep, len(frame), np.mean(frame["velocity"]))


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    log_to(smk)
    waves(list(smk.input), smk.params.points, smk.params.sweep, smk.output[0], smk.params.expect)
