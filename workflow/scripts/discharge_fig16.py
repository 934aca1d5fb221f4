"""Fig. 16: discharge rate against outlet width with the Beverloo fits (beta free and 3/2) on
the wall-free widths, each with its goodness of fit (a rejected fit shows no interval), the fit
over all widths for comparison, the wall check, and the rate against fill height."""

import matplotlib.pyplot as plt
import numpy as np
from plotting import save, setup

from lga.io import read_frame


def beverloo(D, row):
    return row["C"] * np.maximum(D - row["k"], 1e-12) ** row["beta"]


def fit_label(row, name):
    """Legend text of one fit: its goodness of fit, and its interval only if not rejected."""
    gof = f"chi2/dof = {row['chi2']:.1f}/{int(row['dof'])}"
    if np.isfinite(row["pvalue"]):
        gof += f", p = {row['pvalue']:.2g}"
    if row["rejected"]:
        return f"{name}: rejected ({gof})"
    if row.name == "free":  # the row of a table indexed by fit
        return (
            f"{name}: beta = {row['beta']:.3f} [{row['beta_low']:.3f}, "
            f"{row['beta_high']:.3f}], k = {row['k']:.2f}; {gof}"
        )
    return f"{name}: k = {row['k']:.2f}; {gof}"


def errorbars(ax, x, t, **kw):
    err = np.vstack([t["Q"] - t["Q_low"], t["Q_high"] - t["Q"]])
    ax.errorbar(x, t["Q"], yerr=err, capsize=2, ls="none", **kw)


def main(snakemake):
    setup(snakemake)
    width = read_frame(snakemake.input.width).sort_values("outlet_width")
    fit = read_frame(snakemake.input.fit)
    walls = read_frame(snakemake.input.walls)
    height = read_frame(snakemake.input.height).sort_values("fill_height")
    level = int(round(100 * snakemake.params.confidence))
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))

    W0 = int(width["W"].iloc[0])
    errorbars(
        ax, width["outlet_width"], width, marker="o", color="k", label=f"W = {W0} ({level} % CI)"
    )
    for (W, grp), marker in zip(walls.groupby("W"), ("v", "^", "s", "D"), strict=False):
        grp = grp.sort_values("outlet_width")
        errorbars(
            ax,
            grp["outlet_width"] + 0.25,
            grp,
            marker=marker,
            mfc="none",
            color="0.4",
            label=f"W = {W} (wall check)",
        )
    D = np.linspace(width["outlet_width"].min() * 0.9, width["outlet_width"].max() * 1.03, 200)
    wall_free = fit[fit["range"] == "wall-free"].set_index("fit")
    every = fit[fit["range"] == "all"].set_index("fit")
    shown = wall_free if len(wall_free) else every
    D_max = shown["max_width"].iloc[0] if len(wall_free) else width["outlet_width"].max()
    Dfit = D[D <= D_max]
    free, fixed = shown.loc["free"], shown.loc["fixed"]
    where = f"D <= {D_max:g}" if len(wall_free) else "all D"
    ax.plot(Dfit, beverloo(Dfit, free), color="C0", label=fit_label(free, f"beta free, {where}"))
    ax.plot(
        Dfit,
        beverloo(Dfit, fixed),
        color="C3",
        ls="--",
        label=fit_label(fixed, f"beta = 3/2, {where}"),
    )
    if len(wall_free) and every["n_widths"].iloc[0] > free["n_widths"]:
        ax.plot(
            D,
            beverloo(D, every.loc["free"]),
            color="C0",
            ls=":",
            lw=1,
            label=fit_label(every.loc["free"], "beta free, all D (walls included)"),
        )
    if len(wall_free):
        ax.axvspan(D_max + 0.5, D.max(), color="0.92", zorder=0)
    ax.set_xlabel("outlet width D (cells)")
    ax.set_ylabel("discharge rate Q (particles / step)")
    ax.set_title("Q = C (D - k)^beta")
    ax.legend(fontsize=6, loc="lower right")

    D5 = int(height["outlet_width"].iloc[0])
    Wh = int(height["W"].iloc[0])
    errorbars(bx, height["fill_height_W"], height, marker="o", color="k")
    bx.plot(height["fill_height_W"], height["Q"], color="k", lw=0.8)
    bx.axvline(1.0, color="0.6", ls=":", lw=1)
    bx.set_xlabel("initial fill height / container width")
    bx.set_ylabel("discharge rate Q (particles / step)")
    bx.set_ylim(0, None)
    bx.set_title(f"fill height, D = {D5}, W = {Wh}")
    fig.suptitle("Silo discharge (flat bottom, settled packing, no friction)")
    fig.tight_layout()
    save(fig, snakemake.output.png, snakemake.output.pdf)


main(snakemake)  # noqa: F821
