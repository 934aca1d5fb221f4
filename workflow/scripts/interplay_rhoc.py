"""rho_c of the interplay silo against landing and g (issue 24, part 2d): per run, whether it
clogged at least once in its steps from the fresh fill and when it first did; per landing and g,
the logistic critical density with its bootstrap interval (``lga.stats.critical_density``) and
the median first-clog step at each fill."""

import logging

import numpy as np
import pandas as pd
from workflow_io import log_to

from lga import io
from lga.stats import critical_density


def main(snakemake):
    log_to(snakemake)
    p = snakemake.params
    runs = []
    for path, (_name, values) in zip(snakemake.input.avalanches, p.points.items(), strict=True):
        av = io.read_frame(path)
        for seed in range(int(p.seeds)):
            mine = av[av["seed"] == seed]
            runs.append({**{k: float(v) for k, v in values.items()}, "seed": seed,
                         "jammed": len(mine) > 0,
                         "first_clog": float(mine["last_exit_step"].min()) if len(mine) else np.nan})  # fmt: skip
    runs = pd.DataFrame(runs)
    rows = []
    for (landing, g), grp in runs.groupby(["landing", "g"]):
        rc = critical_density(grp[["density", "jammed"]], n_resamples=int(p.n_resamples),
                              confidence=float(p.confidence), seed=int(p.seed))  # fmt: skip
        row = {"landing": landing, "g": g, **{k: rc[k] for k in ("rho_c", "low", "high", "status",
                                                               "method", "n_runs")}}  # fmt: skip
        for d, sub in grp.groupby("density"):
            row[f"jam_fraction_{d:g}"] = float(sub.jammed.mean())
            row[f"first_clog_{d:g}"] = float(sub.first_clog.median())
        rows.append(row)
    io.write_table(pd.DataFrame(rows), snakemake.output[0], {"points": list(p.points)})
    logging.info("%d runs, %d parameter points", len(runs), len(rows))


main(snakemake)  # noqa: F821
