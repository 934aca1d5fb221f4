"""Fig. 22: the jamming phase diagram rho_c(g, p) from the adaptive sweep jam_phase.

Left: rho_c on the (g, p) grid (colour) with each slice's value and CI half-width; a slice that
did not reach its target is marked with an asterisk. Right: rho_c against g, one line per p,
with its 95 % profile-likelihood interval.
"""

import matplotlib.pyplot as plt
import numpy as np
import plotting

from lga.io import read_frame


def draw(crit):
    gs = np.sort(crit["g"].unique())
    ps = np.sort(crit["p"].unique())
    grid = crit.pivot(index="p", columns="g", values="rho_c").reindex(index=ps, columns=gs)
    fig, (left, right) = plt.subplots(1, 2, figsize=(9.0, 3.8), layout="constrained")
    image = left.imshow(grid.to_numpy(), origin="lower", cmap="viridis", aspect="auto")
    fig.colorbar(image, ax=left, label="critical density rho_c")
    left.set_xticks(range(len(gs)), [f"{g:g}" for g in gs])
    left.set_yticks(range(len(ps)), [f"{p:g}" for p in ps])
    left.set_xlabel("gravity g")
    left.set_ylabel("dissipation p")
    for _, row in crit.iterrows():
        i, j = list(ps).index(row["p"]), list(gs).index(row["g"])
        mark = "" if row["target_met"] else "*"
        left.text(
            j,
            i,
            f"{row['rho_c']:.3f}\n+-{row['rho_c_halfwidth']:.3f}{mark}",
            ha="center",
            va="center",
            fontsize=6,
            color="w",
        )
    left.set_title("rho_c(g, p), 95 % CI half-width")
    for k, p in enumerate(ps):
        part = crit[crit["p"] == p].sort_values("g")
        err = [part["rho_c"] - part["rho_c_low"], part["rho_c_high"] - part["rho_c"]]
        right.errorbar(
            part["g"] + 0.002 * (k - len(ps) / 2),
            part["rho_c"],
            yerr=np.clip(np.asarray(err, float), 0, None),
            marker="o",
            markersize=3,
            capsize=2,
            label=f"p = {p:g}",
        )
    right.set_xlabel("gravity g")
    right.set_ylabel("critical density rho_c")
    right.legend(fontsize=7)
    right.set_title(f"{int(crit['rho_c_n_runs'].sum())} runs in {len(crit)} slices")
    return fig


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    plotting.setup(smk)
    plotting.save(draw(read_frame(smk.input.critical)), smk.output.png, smk.output.pdf)
