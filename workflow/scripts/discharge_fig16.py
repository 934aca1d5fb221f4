"""Fig. 16: discharge rate against outlet width with the Beverloo fits (beta free and 3/2),
the wall check, and the rate against fill height."""

import matplotlib.pyplot as plt
import numpy as np
from plotting import save, setup

from lga.io import read_frame


def beverloo(D, row):
    return row["C"] * np.maximum(D - row["k"], 1e-12) ** row["beta"]


def errorbars(ax, x, t, **kw):
    err = np.vstack([t["Q"] - t["Q_low"], t["Q_high"] - t["Q"]])
    ax.errorbar(x, t["Q"], yerr=err, capsize=2, ls="none", **kw)


def main(snakemake):
    setup(snakemake)
    width = read_frame(snakemake.input.width).sort_values("outlet_width")
    fit = read_frame(snakemake.input.fit).set_index("fit")
    walls = read_frame(snakemake.input.walls)
    height = read_frame(snakemake.input.height).sort_values("fill_height")
    level = int(round(100 * snakemake.params.confidence))
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))

    W0 = int(width["W"].iloc[0])
    errorbars(ax, width["outlet_width"], width, marker="o", color="k",
              label=f"W = {W0} ({level} % CI)")  # fmt: skip
    for (W, grp), marker in zip(walls.groupby("W"), ("v", "^", "s", "D"), strict=False):
        grp = grp.sort_values("outlet_width")
        errorbars(ax, grp["outlet_width"] + 0.25, grp, marker=marker, mfc="none", color="0.4",
                  label=f"W = {W} (wall check)")  # fmt: skip
    D = np.linspace(width["outlet_width"].min() * 0.9, width["outlet_width"].max() * 1.03, 200)
    free, fixed = fit.loc["free"], fit.loc["fixed"]
    ax.plot(D, beverloo(D, free), color="C0",
            label=(f"beta free: {free['beta']:.2f} [{free['beta_low']:.2f}, "
                   f"{free['beta_high']:.2f}], k = {free['k']:.1f}"))  # fmt: skip
    ax.plot(D, beverloo(D, fixed), color="C3", ls="--",
            label=f"beta = 3/2, k = {fixed['k']:.1f}; dAIC = {free['delta_aic']:.1f}")  # fmt: skip
    ax.set_xlabel("outlet width D (cells)")
    ax.set_ylabel("discharge rate Q (particles / step)")
    ax.set_title("Q = C (D - k)^beta")
    ax.legend(fontsize=7, loc="upper left")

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
