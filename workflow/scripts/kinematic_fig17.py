"""Fig. 17: flux against density in the pipe with its smoothing fit, and the measured wave
speed against the slope of the fit (kinematic-wave theory: c = dq/drho)."""

import matplotlib.pyplot as plt
import numpy as np
from plotting import save, setup

from lga.io import read_frame


def main(snakemake):
    setup(snakemake)
    stats = read_frame(snakemake.input.stats).sort_values("density")
    curve = read_frame(snakemake.input.fit)
    comp = read_frame(snakemake.input.compare).sort_values("density")
    level = int(round(100 * snakemake.params.confidence))
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))

    err = np.vstack([stats["q"] - stats["q_low"], stats["q_high"] - stats["q"]])
    ax.errorbar(
        stats["density"],
        stats["q"],
        yerr=err,
        marker="o",
        ls="none",
        color="k",
        capsize=2,
        label=f"measured ({level} % CI over runs)",
    )
    ax.plot(curve["density"], curve["q_fit"], color="C0", label="polynomial fit (AIC)")
    ax.fill_between(
        curve["density"],
        curve["q_fit_low"],
        curve["q_fit_high"],
        color="C0",
        alpha=0.25,
        lw=0,
        label=f"fit {level} % band (bootstrap)",
    )
    ax.set_xlabel("density rho")
    ax.set_ylabel("flux q = J / cells per row (particles / cell / step)")
    ax.set_title("flux-density relation, positive = downward")
    ax.legend(fontsize=7)

    bx.plot(curve["density"], curve["slope"], color="C0", label="dq/drho of the fit")
    bx.fill_between(
        curve["density"], curve["slope_low"], curve["slope_high"], color="C0", alpha=0.25, lw=0
    )
    styles = (("waves", "o", "k", "density waves"), ("free fall", "^", "C2", "free-falling pattern"),
              ("none", "x", "C3", "no coherent waves"))  # fmt: skip
    for pattern, marker, colour, label in styles:
        sel = comp[comp["pattern"] == pattern]
        if sel.empty:
            continue
        err = np.vstack(
            [sel["velocity"] - sel["velocity_low"], sel["velocity_high"] - sel["velocity"]]
        )
        bx.errorbar(
            sel["density"],
            sel["velocity"],
            yerr=err,
            marker=marker,
            ls="none",
            color=colour,
            capsize=2,
            label=f"measured c, {label}",
        )
    bx.axhline(0, color="0.7", lw=0.8)
    bx.set_xlabel("density rho")
    bx.set_ylabel("speed (rows / step, positive = downward)")
    bx.set_title("wave speed c against dq/drho")
    bx.legend(fontsize=7)
    fig.suptitle("Pipe: kinematic waves (200 x 10, g 0.2, p 0.1, landing 0.3)")
    fig.tight_layout()
    save(fig, snakemake.output.png, snakemake.output.pdf)


main(snakemake)  # noqa: F821
