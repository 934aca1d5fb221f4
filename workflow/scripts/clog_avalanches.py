"""Avalanche statistics per outlet width (Fig. 19): sizes, exponential tails, the collapse of
s / <s>, and <s> against D with the exp(c D^2) and divergence laws compared by AIC.

The first avalanche of every run (the discharge of the fresh fill) is left out; so are the
clogs the air pulse did not open (size 0), which are counted in `failed_pulses`.
"""

import logging

import numpy as np
import pandas as pd
from workflow_io import check_points, log_to, read_meta, write_table

from lga.analysis.avalanches import (
    compare_size_laws,
    fit_avalanche_tail,
    mean_size,
    scaled_size_histograms,
)
from lga.io import read_frame


def load(paths, points):
    frames = []
    for path, point in zip(paths, points, strict=True):
        frame = read_frame(path)
        frame["outlet_width"] = int(read_meta(path)["params"]["outlet_width"])
        frame["point"] = point
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def tables(av: pd.DataFrame, confidence: float, n_resamples: int, seed: int):
    rows = []
    kept = av[av["index"] > 0]
    for width, group in kept.groupby("outlet_width", sort=True):
        sizes = group["size"].to_numpy()
        good = sizes[sizes > 0]
        row = {"outlet_width": int(width), "n_avalanches": int(good.size),
               "failed_pulses": int((sizes == 0).sum()), "runs": int(group["seed"].nunique())}  # fmt: skip
        if good.size:
            m = mean_size(good, confidence=confidence, n_resamples=n_resamples, seed=seed)
            # the tail: sizes at or above the median (the bulk below is not exponential)
            s_min = float(np.median(good))
            tail = fit_avalanche_tail(good, s_min=s_min, confidence=confidence)
            row.update(
                mean=m.estimate,
                mean_low=m.low,
                mean_high=m.high,
                mean_method=m.method,
                mean_se=float(good.std(ddof=1) / np.sqrt(good.size))
                if good.size > 1
                else float("nan"),
                tail_s_min=s_min,
                tail_rate=tail.rate,
                tail_low=tail.low,
                tail_high=tail.high,
                tail_n=tail.n_tail,
                tail_status=tail.status,
                tail_mean_excess=tail.mean_excess,
            )
        rows.append(row)
    stats = pd.DataFrame(rows)
    groups = {
        int(w): g["size"].to_numpy() for w, g in kept[kept["size"] > 0].groupby("outlet_width")
    }
    collapse = scaled_size_histograms(groups, bins=25, x_max=5.0)
    laws = pd.DataFrame()
    ok = stats.dropna(subset=["mean_se"]) if "mean_se" in stats else stats.iloc[:0]
    ok = ok[ok["n_avalanches"] >= 10]
    if len(ok) >= 4:
        cmp = compare_size_laws(ok["outlet_width"], ok["mean"], ok["mean_se"], confidence)
        law_rows = []
        for fit in (cmp.exp_law, cmp.divergence):
            for name, ci in fit.params.items():
                law_rows.append(
                    {
                        "law": fit.name,
                        "param": name,
                        "estimate": ci.estimate,
                        "low": ci.low,
                        "high": ci.high,
                        "method": ci.method,
                        "chi2": fit.chi2,
                        "dof": fit.dof,
                        "aic": fit.aic,
                        "status": fit.status,
                    }
                )
        laws = pd.DataFrame(law_rows)
        laws["delta_aic"] = cmp.delta_aic
        laws["preferred"] = cmp.preferred
        logging.info("size laws: delta AIC %.2f, preferred %s", cmp.delta_aic, cmp.preferred)
    return stats, collapse, laws


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    log_to(smk)
    check_points(smk.input, smk.params.points, smk.params.expect)
    av = load(list(smk.input), list(smk.params.points))
    stats, collapse, laws = tables(
        av, smk.params.confidence, smk.params.n_resamples, smk.params.seed
    )
    meta = {"sweep": smk.params.sweep, "confidence": smk.params.confidence}
    write_table(av, smk.output.runs, meta)
    write_table(stats, smk.output.stats, meta)
    write_table(collapse, smk.output.collapse, meta)
    write_table(laws, smk.output.laws, meta)
    logging.info("%s", stats.to_string())
