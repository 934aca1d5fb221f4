"""Steady discharge rate of every point of a hopper sweep (lga.analysis.discharge), and for the outlet
width sweep the Beverloo fits Q = C (D - k)^beta, beta free and beta = 3/2, on the wall-free
widths (``params.max_width``) and on all widths, each with its chi-square goodness of fit.

Per point: the plateau window found from the data (``lga.analysis.discharge.plateau_window`` on the
mean outflow of the point's runs), each run's mean outflow on it, and the mean over runs with
its bootstrap CI. The fill height is the initial particle count over the fluid cells of a full
row (rows of a packing settled one grain per cell), also in units of the container width.
"""

import logging

import numpy as np
import pandas as pd
from workflow_io import check_points, log_to, read_meta, write_table

from lga.analysis.discharge import discharge_rate, fit_beverloo
from lga.io import read_frame


def main(snakemake):
    log_to(snakemake)
    p = snakemake.params
    check_points(snakemake.input, p.points, p.expect)
    points, runs = [], []
    for path, point in zip(snakemake.input, p.points, strict=True):
        trace = read_frame(path)
        prm = read_meta(path)["params"]
        rate = discharge_rate(
            trace, confidence=p.confidence, n_resamples=p.n_resamples, seed=p.seed
        )
        first = trace[trace["step"] == trace["step"].min()]
        initial = float((first["particles"] + first["outflow"]).mean())
        height = initial / (prm["W"] - 2)
        win = rate.plateau
        points.append(
            {
                "point": point,
                **{a: prm[a] for a in p.axes},
                "W": prm["W"],
                "H": prm["H"],
                "outlet_width": prm["outlet_width"],
                "density": prm["density"],
                "fill_height": height,
                "fill_height_W": height / prm["W"],
                "Q": rate.Q,
                "Q_low": rate.low,
                "Q_high": rate.high,
                "Q_method": rate.method,
                "n_runs": rate.n_runs,
                "plateau_start": win.start + 1,
                "plateau_stop": win.stop,
                "plateau_steps": win.n_steps,
                "plateau_status": win.status,
                "Q_per_width": rate.Q / prm["outlet_width"],
            }
        )
        for seed, q in zip(sorted(trace["seed"].unique()), rate.per_run, strict=True):
            runs.append(
                {
                    "point": point,
                    "seed": int(seed),
                    "outlet_width": prm["outlet_width"],
                    "W": prm["W"],
                    "fill_height": height,
                    "Q": float(q),
                }
            )
        logging.info(
            "%s: Q = %.3f [%.3f, %.3f], plateau %s", point, rate.Q, rate.low, rate.high, win
        )
    table = pd.DataFrame(points)
    meta = {"confidence": p.confidence, "n_resamples": p.n_resamples}
    write_table(table, snakemake.output.stats, meta)
    write_table(pd.DataFrame(runs), snakemake.output.runs, meta)
    if "fit" in snakemake.output.keys():
        runs = pd.DataFrame(runs)
        widths = np.sort(runs["outlet_width"].unique())
        per = [runs.loc[runs["outlet_width"] == d, "Q"].to_numpy() for d in widths]
        rows = []
        # the wall-free widths (the wall check: D <= max_width) and, for comparison, all widths
        for fit_range, max_width in (("wall-free", p.max_width), ("all", None)):
            if max_width is not None and (widths <= max_width).sum() < 3:
                logging.warning("fewer than 3 widths <= %s: no wall-free fit", max_width)
                continue
            res = fit_beverloo(
                widths,
                per,
                n_resamples=p.n_resamples,
                confidence=p.confidence,
                seed=p.seed,
                max_width=max_width,
            )
            for name, f in (("free", res.free), ("fixed", res.fixed)):
                row = {"range": fit_range, "fit": name,
                       "max_width": np.nan if max_width is None else float(max_width)}  # fmt: skip
                for par in ("C", "k", "beta"):
                    v = getattr(f, par)
                    row.update(
                        {
                            par: v.estimate,
                            f"{par}_low": v.low,
                            f"{par}_high": v.high,
                            f"{par}_se": v.se,
                        }
                    )
                row.update(
                    {
                        "chi2": f.chi2,
                        "dof": f.dof,
                        "pvalue": f.pvalue,
                        "rejected": f.rejected,
                        "aic": f.aic,
                        "n_failed": f.n_failed,
                        "delta_aic": res.delta_aic,
                        "preferred": res.preferred,
                        "f_stat": np.nan if res.f_stat is None else res.f_stat,
                        "f_pvalue": np.nan if res.f_pvalue is None else res.f_pvalue,
                        "n_widths": res.n_widths,
                        "n_excluded": res.n_excluded,
                        "weighting": res.weighting,
                    }
                )
                rows.append(row)
        fit = pd.DataFrame(rows)
        write_table(fit, snakemake.output.fit, meta)
        logging.info("Beverloo fits:\n%s", fit.to_string())


main(snakemake)  # noqa: F821
