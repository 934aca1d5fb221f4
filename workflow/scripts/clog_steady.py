"""Avalanches and clog times of a recirculating sweep with the protocol's additions removed
(lga.analysis.avalanches): per avalanche its size and flowing time, the
fresh fill's avalanche and failed pulses left out, the avalanche still flowing at the end of a
run kept as censored; per outlet width the mean size (all particles / clogs) with its bootstrap
CI, and the time to clog in the recirculating steady state (exponential MLE with its exact
interval, likelihood-ratio test against a Weibull); the size laws ln <s> = a + c D^n (n free,
2, 1) and the divergence, each with its goodness of fit.
"""

import logging

import numpy as np
import pandas as pd
from workflow_io import check_points, log_to, read_meta, write_table

from lga.analysis.avalanches import avalanche_records, censored_mean_size, fit_size_laws
from lga.analysis.clogging import clog_time, exponential_gof
from lga.io import read_frame

Z95 = 1.959963984540054


def main(smk):
    p = smk.params
    check_points(smk.input.avalanches, p.points, p.expect)
    summary = read_frame(smk.input.summary)
    records, rows = [], []
    for path, point in zip(smk.input.avalanches, p.points, strict=True):
        av = read_frame(path)
        prm = read_meta(path)["params"]
        runs = summary[summary["point"] == point]
        exits = dict(zip(runs["seed"].astype(int), runs["exits"].astype(int), strict=True))
        rec = avalanche_records(av, exits, int(p.steps))
        rec.insert(0, "outlet_width", int(prm["outlet_width"]))
        records.append(rec)
        row = {"outlet_width": int(prm["outlet_width"]), "runs": len(exits),
               "n_clogged": int(rec["clogged"].sum()), "n_censored": int((~rec["clogged"]).sum()),
               **rec.attrs}  # fmt: skip
        if len(rec):
            m = censored_mean_size(
                rec["size"],
                rec["clogged"],
                confidence=p.confidence,
                n_resamples=p.n_resamples,
                seed=p.seed,
            )
            done = rec[rec["clogged"]]["size"]
            row.update(
                mean=m.estimate,
                mean_low=m.low,
                mean_high=m.high,
                mean_method=m.method,
                mean_se=(m.high - m.low) / (2 * Z95),
                mean_completed=float(done.mean()) if len(done) else np.nan,
            )
            times, flags = rec["time"].to_numpy(), rec["clogged"].to_numpy()
            tau = clog_time(times, flags, confidence=p.confidence)
            gof = exponential_gof(times, flags)
            row.update(
                tau=tau.tau,
                tau_low=tau.low,
                tau_high=tau.high,
                tau_status=tau.status,
                exposure=tau.exposure,
                gof_statistic=gof.statistic,
                gof_p_value=gof.p_value,
                weibull_shape=gof.shape,
                gof_status=gof.status,
            )
        rows.append(row)
        logging.info("%s", row)
    sizes = pd.DataFrame(rows).sort_values("outlet_width", ignore_index=True)
    law_rows = []
    ok = sizes.dropna(subset=["mean"]) if "mean" in sizes else sizes.iloc[:0]
    ok = ok[(ok["n_clogged"] >= 10) & (ok["mean_se"] > 0)]
    if len(ok) >= 4:
        for law in fit_size_laws(ok["outlet_width"], ok["mean"], ok["mean_se"], p.confidence):
            for name, ci in law.params.items():
                law_rows.append(
                    {
                        "law": law.law,
                        "param": name,
                        "estimate": ci.estimate,
                        "low": ci.low,
                        "high": ci.high,
                        "method": ci.method,
                        "chi2": law.chi2,
                        "dof": law.dof,
                        "pvalue": law.pvalue,
                        "rejected": law.rejected,
                        "aic": law.aic,
                        "lr_pvalue": law.lr_pvalue,
                        "status": law.status,
                        "n_widths": len(ok),
                    }
                )
    laws = pd.DataFrame(law_rows)
    meta = {"sweep": p.sweep, "confidence": p.confidence, "steps": int(p.steps)}
    write_table(pd.concat(records, ignore_index=True), smk.output.records, meta)
    write_table(sizes, smk.output.sizes, meta)
    write_table(laws, smk.output.laws, meta)
    logging.info("sizes:\n%s\nlaws:\n%s", sizes.to_string(), laws.to_string())


if __name__ == "__main__":
    smk = snakemake  # noqa: F821
    log_to(smk)
    main(smk)
