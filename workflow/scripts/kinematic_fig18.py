"""Fig. 18: the pipe's spectrum exponent against density and landing, and the checks of
dissipation (p) and wall roughness."""

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import TwoSlopeNorm
from plotting import save, setup

from lga.io import read_frame


def main(snakemake):
    setup(snakemake)
    grid = read_frame(snakemake.input.grid)
    checks = read_frame(snakemake.input.checks)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))

    dens = np.sort(grid["density"].unique())
    land = np.sort(grid["landing"].unique())
    alpha = np.full((land.size, dens.size), np.nan)
    for _, r in grid.iterrows():
        alpha[np.searchsorted(land, r["landing"]), np.searchsorted(dens, r["density"])] = r["alpha"]
    lo, hi = np.nanmin(alpha), np.nanmax(alpha)
    norm = TwoSlopeNorm(4 / 3, min(lo, 4 / 3 - 0.05), max(hi, 4 / 3 + 0.05))
    im = ax.imshow(alpha, cmap="RdBu_r", norm=norm, origin="lower", aspect="auto")
    for _, r in grid.iterrows():
        i, j = np.searchsorted(land, r["landing"]), np.searchsorted(dens, r["density"])
        half = 0.5 * (r["alpha_high"] - r["alpha_low"])
        mark = "" if r["waves"] else f"\n{'no waves' if r['pattern'] == 'none' else r['pattern']}"
        ax.text(
            j,
            i,
            f"{r['alpha']:.2f}\n+-{half:.2f}{mark}",
            ha="center",
            va="center",
            fontsize=6,
            bbox={"fc": "white", "ec": "none", "alpha": 0.7, "pad": 1},
        )
    ax.set_xticks(range(dens.size), [f"{d:g}" for d in dens])
    ax.set_yticks(range(land.size), [f"{v:g}" for v in land])
    ax.set_xlabel("density")
    ax.set_ylabel("landing")
    ax.set_title("spectrum exponent alpha, P(f) ~ f^-alpha (4/3 = white)")
    fig.colorbar(im, ax=ax, label="alpha")

    checks = checks.sort_values(["density", "p", "wall_roughness"])
    labels = [f"rho {r.density:g}\np {r.p:g}, r {r.wall_roughness:g}" for r in checks.itertuples()]
    x = np.arange(len(checks))
    err = np.vstack([checks["alpha"] - checks["alpha_low"], checks["alpha_high"] - checks["alpha"]])
    bx.errorbar(
        x - 0.1,
        checks["alpha"],
        yerr=err,
        marker="o",
        ls="none",
        color="C0",
        capsize=2,
        label="alpha",
    )
    bx.axhline(4 / 3, color="C0", ls=":", lw=1)
    cx = bx.twinx()
    err = np.vstack(
        [
            checks["coherence"] - checks["coherence_low"],
            checks["coherence_high"] - checks["coherence"],
        ]
    )
    cx.errorbar(
        x + 0.1,
        checks["coherence"],
        yerr=err,
        marker="s",
        ls="none",
        color="C3",
        capsize=2,
        label="coherence",
    )
    cx.axhline(snakemake.params.coherence_min, color="C3", ls=":", lw=1)
    cx.set_ylim(-0.05, 1.05)
    cx.set_ylabel("ridge coherence after 500 steps", color="C3")
    for xi, (_, r) in zip(x, checks.iterrows(), strict=True):
        bx.text(
            xi,
            0.02,
            f"{r['velocity']:+.3f}\n{r['pattern']}",
            transform=bx.get_xaxis_transform(),
            ha="center",
            fontsize=6,
        )
    bx.set_xticks(x, labels, fontsize=6)
    bx.set_ylabel("spectrum exponent alpha", color="C0")
    bx.set_title("dissipation p and wall roughness r (numbers: speed, rows/step)")
    fig.suptitle("Pipe: where the spectrum is near f^-4/3 and where waves vanish")
    fig.tight_layout()
    save(fig, snakemake.output.png, snakemake.output.pdf)


main(snakemake)  # noqa: F821
