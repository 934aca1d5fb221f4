"""The interplay sweeps' tables (one job for all of them): per point (fill density, landing
and g, or p), the clog rate, the event-triggered outlet
density against random flowing times (permutation test), the clog hazard with and without a
dense outlet, the compaction front and the waves in bands of rows; every number with its
interval over runs (docs/outputs.md)."""

import logging

import numpy as np
import pandas as pd
from workflow_io import check_points, log_to

from lga import io
from lga.analysis import interplay as ip
from lga.analysis.waves import velocity_ci


def main(snakemake):
    log_to(snakemake)
    p = snakemake.params
    files = zip(snakemake.input.runs, snakemake.input.events, snakemake.input.profiles, strict=True)
    for name, sweep in p.sweeps.items():  # the inputs are in this order, point by point
        mine = [next(files) for _ in sweep["points"]]
        one_sweep(name, sweep, mine, p)


def one_sweep(name, sweep, files, p):
    """The three tables of one sweep from its points' files ``(runs, events, profiles)``."""
    m = p.measure
    conf = float(p.confidence)
    nres = int(p.n_resamples)
    seed = int(p.seed)
    axes = sweep["axes"]
    per_point = []
    for kind in range(3):  # each point's runs, events and profiles stand for the point
        check_points([f[kind] for f in files], sweep["points"], sweep["expect"])
    for fr, fe, fp in files:
        # the point job's permutation tests of its pooled windows (interplay_point.py)
        g, tests, pr = io.read_frame(fr), io.read_meta(fe)["triggered"], io.read_frame(fp)
        pr = pr.rename(columns={"density": "outlet_density"})
        for axis in axes:
            pr[axis] = float(g[axis].iloc[0])
        per_point.append((g, tests, pr))
    runs = pd.concat([g for g, _, _ in per_point], ignore_index=True)
    profiles = [pr for _, _, pr in per_point]
    rows = []

    def add(point, quantity, band, est, low, high, n, pvalue=np.nan):
        rows.append(
            {
                **point,
                "quantity": quantity,
                "band": band,
                "estimate": float(est),
                "low": float(low),
                "high": float(high),
                "n": int(n),
                "pvalue": float(pvalue),
            }
        )

    for g, tests, _ in per_point:
        d = {axis: float(g[axis].iloc[0]) for axis in axes}
        k, t = int(g.clogs.sum()), int(g.flowing_steps.sum())
        rate, lo, hi = ip.poisson_rate_ci(k, t, conf)
        add(d, "clog_rate", "", rate, lo, hi, k)
        add(
            d, "time_to_clog", "", 1 / rate if rate else np.inf, 1 / hi, 1 / lo if lo else np.inf, k
        )
        add(
            d,
            "flowing_fraction",
            "",
            *_ci(g.flowing_steps / float(sweep["steps"]), conf, seed, nres),
        )
        add(d, "flowing_density", "", *_ci(g.flowing_density, conf, seed, nres))
        for prefix in ("", "late_"):
            add(
                d, f"{prefix}event_density", "", *_ci(g[f"{prefix}event_density"], conf, seed, nres)
            )
            add(
                d,
                f"{prefix}control_density",
                "",
                *_ci(g[f"{prefix}control_density"], conf, seed, nres),
            )
            diff = velocity_ci(
                g[f"{prefix}event_density"] - g[f"{prefix}control_density"],
                conf,
                seed,
                nres,
                "omit",
            )
            perm = tests[f"{prefix}clog"]
            add(
                d,
                f"{prefix}triggered_difference",
                "",
                diff.estimate,
                diff.low,
                diff.high,
                perm["n_events"],
                perm["pvalue"],
            )
            cols = [g[f"{prefix}{c}"] for c in ("clogs_on", "steps_on", "clogs_off", "steps_off")]
            hr = ip.hazard_ratio(*cols, conf, nres, seed)
            add(
                d,
                f"{prefix}hazard_ratio",
                "",
                hr.ratio,
                hr.low,
                hr.high,
                hr.clogs_on + hr.clogs_off,
            )
            add(
                d,
                f"{prefix}hazard_ratio_exact",
                "",
                hr.ratio,
                hr.exact_low,
                hr.exact_high,
                hr.clogs_on + hr.clogs_off,
            )
            for hname, kk, tt in (
                ("hazard_dense", hr.clogs_on, cols[1].sum()),
                ("hazard_calm", hr.clogs_off, cols[3].sum()),
            ):
                r, lo, hi = ip.poisson_rate_ci(kk, tt, conf)
                add(d, f"{prefix}{hname}", "", r, lo, hi, kk)
        add(d, "front_predicted", "", *_ci(g.front_predicted, conf, seed, nres))
        add(d, "flux", "", *_ci(g.flux, conf, seed, nres))
        add(d, "front_speed", "", *_ci(g.front_speed, conf, seed, nres))
        for lo_, hi_ in m["bands"]:
            band = f"{lo_}-{hi_}"
            for q in ("velocity", "amplitude", "coherence", "alpha"):
                add(d, q, band, *_ci(g[f"{q}_{lo_}_{hi_}"], conf, seed, nres))
    stats_frame = pd.DataFrame(rows)
    meta = {"sweep": name, "points": list(sweep["points"]), "axes": list(axes),
            "measure": dict(m), "confidence": conf}  # fmt: skip
    out = sweep["tables"]
    io.write_table(runs, out["runs"], meta)
    io.write_table(stats_frame, out["stats"], meta)
    io.write_table(pd.concat(profiles, ignore_index=True), out["profiles"], meta)
    logging.info("%s: %d runs, %d rows", name, len(runs), len(stats_frame))


def _ci(values, conf, seed, nres):
    r = velocity_ci(np.asarray(values, dtype=float), conf, seed, nres, "omit")
    return r.estimate, r.low, r.high, r.n


main(snakemake)  # noqa: F821
