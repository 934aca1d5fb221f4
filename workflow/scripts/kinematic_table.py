"""Per-point flux and wave statistics of a pipe sweep (one row per point, 95 % CIs over runs);
for the density sweep also the smoothing fit of q(rho) and the comparison c(rho) vs dq/drho.

Flux: ``J`` = particles crossing a row per step (positive downward), ``q = J / fluid cells per
row`` (particles per cell per step, so that kinematic-wave theory reads ``c = dq/drho`` in rows
per step). Waves are called present where the ridge coherence is at least
``params.coherence_min`` and the speed's CI excludes 0, unless the pattern falls at the
free-fall speed (speed CI above 0.9 rows per step: the movers falling rigidly).
"""

import logging

import numpy as np
import pandas as pd
from workflow_io import check_points, log_to, write_table

from lga.analysis.waves import velocity_ci
from lga.io import read_frame
from lga.studies.pipe import fit_flux

MEASURES = ["J", "q", "velocity", "coherence", "alpha", "shocks_early", "shocks_late",
            "moving_fraction"]  # fmt: skip
#: plug and gap numbers (lga.analysis.plugs.plug_gap_summary), NaN in a run without plugs (left out)
PLUG_MEASURES = ["rho_plug", "rho_gap", "plug_fraction", "bimodality", "q_plug", "q_gap",
                 "c_rh", "c_upper", "c_lower", "plugs"]  # fmt: skip
#: lower CI bound of the speed above which a pattern counts as free fall (rows per step)
FREE_FALL = 0.9


def main(snakemake):
    log_to(snakemake)
    p = snakemake.params
    check_points(snakemake.input, p.points, p.expect)
    runs = pd.concat(
        [
            read_frame(path).assign(point=point)
            for path, point in zip(snakemake.input, p.points, strict=True)
        ],
        ignore_index=True,
    )
    rows = []
    for point, grp in runs.groupby("point", sort=False):
        row = {"point": point, **{a: float(grp[a].iloc[0]) for a in p.axes}, "n_runs": len(grp)}
        for m in MEASURES:
            ci = velocity_ci(
                grp[m], confidence=p.confidence, n_resamples=p.n_resamples, seed=p.seed
            )
            row.update({m: ci.estimate, f"{m}_low": ci.low, f"{m}_high": ci.high})
        for m in PLUG_MEASURES:
            if m not in grp:  # tables made before the plug analysis
                continue
            ci = velocity_ci(
                grp[m],
                confidence=p.confidence,
                n_resamples=p.n_resamples,
                seed=p.seed,
                nan_policy="omit",
            )
            row.update({m: ci.estimate, f"{m}_low": ci.low, f"{m}_high": ci.high})
        row["alpha_fit_se"] = float(np.sqrt((grp["alpha_se"] ** 2).mean() / len(grp)))
        row["speed_ok_runs"] = int((grp["status"] == "ok").sum())
        coherent = row["coherence"] >= p.coherence_min
        moving = row["velocity_low"] > 0 or row["velocity_high"] < 0
        # a pattern carried at the free-fall speed (1 row per step) is the movers falling
        # rigidly, not a density wave
        free_fall = row["velocity_low"] > FREE_FALL
        row["pattern"] = "free fall" if free_fall else "waves" if coherent and moving else "none"
        row["waves"] = row["pattern"] == "waves"
        rows.append(row)
    table = pd.DataFrame(rows)
    meta = {"confidence": p.confidence, "n_resamples": p.n_resamples,
            "coherence_min": p.coherence_min}  # fmt: skip
    write_table(runs, snakemake.output.runs, meta)
    write_table(table, snakemake.output.stats, meta)
    if "fit" in snakemake.output.keys():
        table = table.sort_values("density")
        per = [runs.loc[runs["point"] == pt, "q"].to_numpy() for pt in table["point"]]
        fit = fit_flux(
            table["density"], per, n_resamples=p.n_resamples, confidence=p.confidence, seed=p.seed
        )
        curve = pd.DataFrame(
            {"density": fit.grid, "q_fit": fit.value, "q_fit_low": fit.value_low,
             "q_fit_high": fit.value_high, "slope": fit.slope, "slope_low": fit.slope_low,
             "slope_high": fit.slope_high}
        )  # fmt: skip
        at = fit_flux(
            table["density"],
            per,
            grid=table["density"],
            n_resamples=p.n_resamples,
            confidence=p.confidence,
            seed=p.seed,
        )
        z = 1.959963984540054
        comp = table[
            ["point", "density", "velocity", "velocity_low", "velocity_high", "waves", "pattern"]
        ]
        comp = comp.assign(slope=at.slope, slope_low=at.slope_low, slope_high=at.slope_high)
        se_c = (comp["velocity_high"] - comp["velocity_low"]) / (2 * z)
        se_s = (comp["slope_high"] - comp["slope_low"]) / (2 * z)
        comp = comp.assign(
            diff=comp["velocity"] - comp["slope"],
            z=(comp["velocity"] - comp["slope"]) / np.hypot(se_c, se_s),
        )
        fit_meta = {**meta, "degree": fit.degree, "chi2": fit.chi2, "dof": fit.dof,
                    "aic": fit.aic, "coef": list(map(float, fit.coef))}  # fmt: skip
        write_table(curve, snakemake.output.fit, fit_meta)
        write_table(comp, snakemake.output.compare, fit_meta)
        logging.info("flux fit degree %d, chi2 %.2f on %d dof", fit.degree, fit.chi2, fit.dof)
        logging.info("comparison:\n%s", comp.to_string())
    logging.info("table:\n%s", table.to_string())


main(snakemake)  # noqa: F821
