"""Fig. 21: avalanches and clog times with the protocol's additions removed: the
mean avalanche size against the outlet width in the funnel and the flat-bottomed silo with the
laws ln <s> = a + c D^n (n free and n = 2), and the time to clog in the recirculating steady
state against the fresh fill (mean and Weibull shape)."""

import matplotlib.pyplot as plt
import numpy as np
from plotting import save, setup

from lga.io import read_frame


def law_curve(laws, name, D):
    sel = laws[laws["law"] == name].set_index("param")
    n = sel.loc["n", "estimate"] if "n" in sel.index else float(name.split("-")[1])
    return np.exp(sel.loc["a", "estimate"] + sel.loc["c", "estimate"] * D**n), sel.iloc[0]


def law_label(row, name, n_text):
    gof = f"chi2/dof = {row['chi2']:.1f}/{int(row['dof'])}, p = {row['pvalue']:.2g}"
    return f"{name} {n_text}: " + ("rejected, " if row["rejected"] else "") + gof


def main(snakemake):
    setup(snakemake)
    level = int(round(100 * snakemake.params.confidence))
    fresh = read_frame(snakemake.input.fresh)
    rho = float(snakemake.params.density)
    if "density" in fresh:
        fresh = fresh[np.isclose(fresh["density"], rho)]
    fresh = fresh.sort_values("outlet_width")
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(15, 4.5))
    for geom, color in (("funnel", "C0"), ("flat", "C3")):
        sizes = read_frame(snakemake.input[geom]).sort_values("outlet_width")
        laws = read_frame(snakemake.input[f"{geom}_laws"])
        s = sizes.dropna(subset=["mean"])
        err = np.vstack([s["mean"] - s["mean_low"], s["mean_high"] - s["mean"]])
        a.errorbar(
            s["outlet_width"],
            s["mean"],
            yerr=err,
            marker="o",
            ls="none",
            color=color,
            capsize=2,
            label=f"{geom} ({level} % CI)",
        )
        if len(laws):
            D = np.linspace(s["outlet_width"].min(), s["outlet_width"].max(), 100)
            y, row = law_curve(laws, "power-n", D)
            nci = laws[(laws["law"] == "power-n") & (laws["param"] == "n")].iloc[0]
            a.plot(
                D,
                y,
                color=color,
                lw=1,
                label=law_label(
                    row, geom, f"n = {nci['estimate']:.2f} [{nci['low']:.2f}, {nci['high']:.2f}]"
                ),
            )
            y2, row2 = law_curve(laws, "power-2", D)
            a.plot(D, y2, color=color, lw=1, ls="--", label=law_label(row2, geom, "n = 2"))
        t = sizes.dropna(subset=["tau"])
        err = np.vstack([t["tau"] - t["tau_low"], t["tau_high"] - t["tau"]])
        b.errorbar(
            t["outlet_width"],
            t["tau"],
            yerr=err,
            marker="o",
            color=color,
            capsize=2,
            label=f"steady state, {geom}",
        )
        ok = t[t["gof_status"] == "ok"]
        rej = ok["gof_p_value"] < 1 - snakemake.params.confidence
        c.plot(
            ok["outlet_width"][rej],
            ok["weibull_shape"][rej],
            "o",
            color=color,
            label=f"steady, {geom}: exponential rejected",
        )
        c.plot(
            ok["outlet_width"][~rej],
            ok["weibull_shape"][~rej],
            "o",
            color=color,
            mfc="none",
            label=f"steady, {geom}: not rejected",
        )
    f = fresh[np.isfinite(fresh["tau_high"])]
    err = np.vstack([f["tau"] - f["tau_low"], f["tau_high"] - f["tau"]])
    b.errorbar(
        f["outlet_width"],
        f["tau"],
        yerr=err,
        marker="s",
        color="k",
        capsize=2,
        label=f"fresh fill (Fig. 15), funnel, rho = {rho:g}",
    )
    fo = fresh[fresh["gof_status"] == "ok"]
    c.plot(fo["outlet_width"], fo["weibull_shape"], "s", color="k", label="fresh fill (Fig. 15)")
    c.axhline(1.0, color="0.6", ls=":", lw=1)
    a.set_yscale("log")
    a.set_xlabel("outlet width D (cells)")
    a.set_ylabel("mean avalanche size <s> (particles)")
    a.set_title("(a) <s> = exp(a + c D^n), censored runs included")
    a.legend(fontsize=6)
    b.set_yscale("log")
    b.set_xlabel("outlet width D (cells)")
    b.set_ylabel("mean time to clog (flowing steps)")
    b.set_title("(b) time to clog")
    b.legend(fontsize=7)
    c.set_xlabel("outlet width D (cells)")
    c.set_ylabel("Weibull shape k (1 = exponential)")
    c.set_title("(c) memoryless or not")
    c.legend(fontsize=6)
    fig.tight_layout()
    save(fig, snakemake.output.png, snakemake.output.pdf)


main(snakemake)  # noqa: F821
