"""rho_c of the interplay silo against landing, g and p (Fig. 24's rho_c study): per run, whether it
clogged at least once in its steps from the fresh fill and when it first did; the runs of the
rho_c sweeps pooled per (landing, g, p); per group the logistic critical density with its
bootstrap interval (``lga.analysis.transition.critical_density``), the fit's goodness of fit
(``lga.analysis.interplay.logistic_gof``: deviance, Pearson chi-square, parametric-bootstrap p) and
whether the logistic is rejected at the configured confidence, and the jam fraction and the
median first-clog step at each fill."""

import logging

import numpy as np
import pandas as pd
from workflow_io import check_points, log_to

from lga import io
from lga.analysis.interplay import logistic_gof
from lga.analysis.transition import critical_density

#: the parameters a group of runs shares (the fill density is the scan)
GROUP = ["landing", "g", "p"]


def main(snakemake):
    log_to(snakemake)
    prm = snakemake.params
    for path, (sweep, point, _values) in zip(snakemake.input.avalanches, prm.runs, strict=True):
        check_points([path], [point], prm.expect[sweep])
    runs = []
    for path, (sweep, _point, values) in zip(snakemake.input.avalanches, prm.runs, strict=True):
        av = io.read_frame(path)
        keys = {k: float(values[k]) for k in [*GROUP, "density"]}
        for seed in range(int(prm.seeds[sweep])):
            mine = av[av["seed"] == seed]
            first = float(mine["last_exit_step"].min()) if len(mine) else np.nan
            runs.append({**keys, "seed": seed, "jammed": len(mine) > 0, "first_clog": first})
    runs = pd.DataFrame(runs)
    conf = float(prm.confidence)
    rows = []
    for key, grp in runs.groupby(GROUP):
        rc = critical_density(
            grp[["density", "jammed"]],
            n_resamples=int(prm.n_resamples),
            confidence=conf,
            seed=int(prm.seed),
        )
        gof = logistic_gof(
            grp.density, grp.jammed, n_resamples=int(prm.n_resamples), seed=int(prm.seed)
        )
        row = dict(zip(GROUP, key, strict=True))
        row.update(
            {
                k: rc[k]
                for k in (
                    "rho_c",
                    "low",
                    "high",
                    "width",
                    "status",
                    "method",
                    "n_runs",
                    "n_densities",
                )
            }
        )
        row.update({f"gof_{k}": v for k, v in gof._asdict().items()})
        row["rejected"] = gof.status == "ok" and gof.p_value < 1 - conf
        for d, sub in grp.groupby("density"):
            row[f"jam_fraction_{d:g}"] = float(sub.jammed.mean())
            row[f"first_clog_{d:g}"] = float(sub.first_clog.median())
        rows.append(row)
    meta = {"sweeps": sorted({r[0] for r in prm.runs}), "confidence": conf}
    io.write_table(pd.DataFrame(rows), snakemake.output[0], meta)
    logging.info("%d runs, %d parameter points", len(runs), len(rows))


main(snakemake)  # noqa: F821
