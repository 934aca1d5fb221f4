"""Fig. 13: flow rate and jam probability vs density, with the fitted critical density.

Left axis: mean flow rate per density with its confidence interval, and the paper's curve (read
off its Fig. 13, scaled to our peak) with the RMSE of the two normalised curves. Right axis: fraction of
jammed runs with its interval, the fitted logistic P(jam | rho), and rho_c with its interval.
One panel per combination of the sweep's other axes.
"""

import matplotlib.pyplot as plt
import numpy as np
import plotting

from lga.analysis.reference import FIG13_FLOW, fig13_shape
from lga.io import SWEEP_KEY, read_frame, read_meta

FLOW, JAM = "C0", "C3"


def errors(frame, estimate, low, high):
    """Asymmetric error bar lengths, never negative."""
    lengths = [frame[estimate] - frame[low], frame[high] - frame[estimate]]
    return np.clip(np.asarray(lengths, dtype=float), 0, None)


def draw(ax, stats, crit, confidence):
    level = f"{100 * confidence:g} %"
    ax.errorbar(
        stats["density"],
        stats["flow_mean"],
        yerr=errors(stats, "flow_mean", "flow_low", "flow_high"),
        color=FLOW,
        marker="o",
        markersize=3,
        capsize=2,
        label=f"flow rate ({level} CI)",
    )
    if np.isfinite(crit["rho_peak"]):
        ax.errorbar(
            [crit["rho_peak"]],
            [crit["flow_peak"]],
            xerr=[
                [crit["rho_peak"] - crit["rho_peak_low"]],
                [crit["rho_peak_high"] - crit["rho_peak"]],
            ],
            color="black",
            marker="D",
            markersize=4,
            capsize=3,
            linestyle="none",
            label=(
                rf"peak flow at $\rho$ = {crit['rho_peak']:.3f} "
                f"[{crit['rho_peak_low']:.3f}, {crit['rho_peak_high']:.3f}]"
            ),
        )
    shape = fig13_shape(stats["density"], stats["flow_mean"])
    ref = np.array(sorted(FIG13_FLOW))
    ax.plot(
        ref,
        [FIG13_FLOW[x] * shape["peak"] for x in ref],
        color="0.5",
        marker="x",
        linestyle=":",
        linewidth=1,
        label=(
            f"paper, read off, scaled to our peak (RMSE {shape['rmse']:.3f}, "
            f"tail {shape['tail']:.3f} of the peak)"
        ),
    )
    ax.set_xlabel(r"density $\rho$")
    ax.set_ylabel("flow rate (particles per step)", color=FLOW)
    ax.set_xlim(0, 1.02)
    ax.set_ylim(bottom=0)

    twin = ax.twinx()
    twin.errorbar(
        stats["density"],
        stats["jam_prob"],
        yerr=errors(stats, "jam_prob", "jam_low", "jam_high"),
        color=JAM,
        marker="s",
        markersize=3,
        capsize=2,
        linestyle="none",
        label=f"jammed fraction ({level} CI)",
    )
    low, high = crit["rho_c_low"], crit["rho_c_high"]
    if crit["rho_c_status"] == "ok":
        rho = np.linspace(0, 1, 400)
        width = max(crit["rho_c_width"], 1e-9)
        twin.plot(
            rho,
            1 / (1 + np.exp(-(rho - crit["rho_c"]) / width)),
            color=JAM,
            linewidth=1,
            label=rf"logistic fit, $w$ = {crit['rho_c_width']:.3f}",
        )
        twin.axvline(crit["rho_c"], color=JAM, linestyle="--", linewidth=1)
        band = rf"$\rho_c$ = {crit['rho_c']:.3f} [{low:.3f}, {high:.3f}]"
    else:
        band = rf"$\rho_c$ in [{low:.3f}, {high:.3f}] (bracket: {crit['rho_c_status']}, no fit)"
    twin.axvspan(low, high, color=JAM, alpha=0.15, linewidth=0, label=band)
    twin.set_ylim(-0.03, 1.03)
    twin.set_ylabel("P(jam)", color=JAM)

    handles, labels = [], []
    for axis in (ax, twin):
        h, lab = axis.get_legend_handles_labels()
        handles += h
        labels += lab
    ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncols=2, fontsize=7)


def plot(stats_path, critical_path, confidence, png, pdf):
    stats = read_frame(stats_path)
    critical = read_frame(critical_path)
    by = read_meta(critical_path, SWEEP_KEY)["by"]
    fig, axes = plt.subplots(
        len(critical), 1, figsize=(7, 4 * len(critical)), squeeze=False, layout="constrained"
    )
    for ax, (_, crit) in zip(axes[:, 0], critical.iterrows(), strict=True):
        mask = np.ones(len(stats), dtype=bool)
        for column in by:
            mask &= (stats[column] == crit[column]).to_numpy()
        group = stats[mask].sort_values("density")
        draw(ax, group, crit, confidence)
        runs = int(group["n_runs"].min())
        where = ", ".join(f"{column} = {crit[column]}" for column in by)
        ax.set_title(
            f"Jamming: {runs} runs per density" + (f" ({where})" if where else ""), fontsize=10
        )
    plotting.save(fig, png, pdf)


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    plotting.setup(smk)
    plot(smk.input.stats, smk.input.critical, smk.params.confidence, smk.output.png, smk.output.pdf)
