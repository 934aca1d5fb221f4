"""Fig. 20: the two-state (triangular fundamental diagram) reading of the pipe's waves: plug
and gap densities, the flux on each branch, the speeds of the upper and lower plug fronts and of
the Rankine-Hugoniot front between the branch states, against the mean density, and the wave
speed against gravity and dissipation."""

import matplotlib.pyplot as plt
import numpy as np
from plotting import save, setup

from lga.io import read_frame


def band(ax, x, t, col, **kw):
    err = np.vstack([t[col] - t[f"{col}_low"], t[f"{col}_high"] - t[col]])
    ax.errorbar(x, t[col], yerr=err, capsize=2, **kw)


def main(snakemake):
    setup(snakemake)
    dens = read_frame(snakemake.input.stats).sort_values("density")
    fit = read_frame(snakemake.input.fit)
    gp = read_frame(snakemake.input.gp)
    level = int(round(100 * snakemake.params.confidence))
    waves = dens[dens["waves"]]
    fig, axs = plt.subplots(2, 2, figsize=(10, 8))
    (a, b), (c, d) = axs

    band(a, waves["density"], waves, "rho_plug", marker="^", color="C3", label="plugs")
    band(a, waves["density"], waves, "rho_gap", marker="v", color="C0", label="gaps")
    x = np.linspace(waves["density"].min(), waves["density"].max(), 2)
    a.plot(x, x, color="0.6", ls=":", lw=1, label="mean density")
    a.set_xlabel("mean density")
    a.set_ylabel("local density (particles / cell)")
    a.set_title("(a) plug and gap densities")
    a.legend(fontsize=8)

    band(
        b,
        dens["density"],
        dens,
        "q",
        marker="o",
        color="k",
        ls="none",
        label=f"mean flux q ({level} % CI)",
    )
    b.plot(fit["density"], fit["q_fit"], color="0.5", lw=1)
    for _, r in waves.iterrows():
        b.plot([r["rho_gap"], r["rho_plug"]], [r["q_gap"], r["q_plug"]], color="C2", lw=0.8)
    b.plot(waves["rho_gap"], waves["q_gap"], "v", color="C0", ms=4, label="gap branch")
    b.plot(waves["rho_plug"], waves["q_plug"], "^", color="C3", ms=4, label="plug branch")
    b.set_xlabel("density")
    b.set_ylabel("flux q (particles / cell / step)")
    b.set_title("(b) flux per branch (green: gap-plug chords)")
    b.legend(fontsize=8)

    band(c, waves["density"], waves, "velocity", marker="o", color="k", label="c (ridge)")
    band(
        c,
        waves["density"] - 0.008,
        waves,
        "c_upper",
        marker="^",
        color="C3",
        ls="none",
        label="upper front",
    )
    band(
        c,
        waves["density"] + 0.008,
        waves,
        "c_lower",
        marker="v",
        color="C0",
        ls="none",
        label="lower front",
    )
    band(
        c,
        waves["density"],
        waves,
        "c_rh",
        marker="s",
        color="C2",
        ls="none",
        mfc="none",
        label="(q_plug - q_gap) / (rho_plug - rho_gap)",
    )
    cong = fit[fit["density"] >= waves["density"].min()]
    c.plot(cong["density"], cong["slope"], color="0.5", lw=1, label="dq/drho of the mean flux")
    c.axhline(0, color="0.8", lw=0.8)
    c.set_xlabel("mean density")
    c.set_ylabel("speed (rows / step, < 0 upward)")
    c.set_title("(c) front speeds")
    c.legend(fontsize=7)

    for (p, grp), marker in zip(gp.groupby("p"), "osD^v", strict=False):
        grp = grp.sort_values("g")
        band(d, grp["g"], grp, "velocity", marker=marker, label=f"c, p = {p:g}")
    d.set_xlabel("gravity g")
    d.set_ylabel("wave speed c (rows / step)")
    rho0 = float(snakemake.params.gp_density)
    d.set_title(f"(d) c against g and p (density {rho0:g})")
    d.legend(fontsize=8)
    fig.suptitle("Pipe waves: the two-state (triangular) reading")
    fig.tight_layout()
    save(fig, snakemake.output.png, snakemake.output.pdf)


main(snakemake)  # noqa: F821
