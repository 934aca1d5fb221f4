"""Figure of an adaptive sweep: where the runs went and how the CI shrank against runs.

Left: the runs of every round along the adapted axis (stacked histogram, one colour per round;
all slices together) with each slice's final interval. Right: half-width of the 95 % CI of the
critical value against the runs so far, one line per slice, the target dashed; the fixed sweep
named by key `adapt/compare` (if any) is drawn beside it at its runs and half-width.
"""

import matplotlib.pyplot as plt
import numpy as np
import plotting

from lga.io import read_frame


def draw(crit, rounds, summary, axis, compare, sweep):
    fig, (left, right) = plt.subplots(1, 2, figsize=(9.0, 3.6), layout="constrained")
    lo = min(crit["rho_c_low"].min(), summary[axis].min())
    hi = max(crit["rho_c_high"].max(), summary[axis].max())
    bins = np.linspace(lo, hi, 96)
    n_rounds = int(summary["round"].max()) + 1
    stacks = [summary.loc[summary["round"] == r, axis].to_numpy() for r in range(n_rounds)]
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, n_rounds))
    labels = [f"round {r}" if r else "round 0 (backbone)" for r in range(n_rounds)]
    left.hist(stacks, bins=bins, stacked=True, color=colours, label=labels)
    for _, row in crit.iterrows():
        left.axvspan(row["rho_c_low"], row["rho_c_high"], color="C3", alpha=0.15, lw=0)
    left.set_xlabel(axis)
    left.set_ylabel("runs")
    left.set_title(f"{sweep}: where the runs went ({len(summary)} runs)")
    left.legend(fontsize=6, ncol=2 if n_rounds > 6 else 1)

    for name, part in rounds.groupby("slice", sort=True):
        right.plot(
            part["runs"],
            part["rho_c_halfwidth"],
            marker="o",
            markersize=2,
            lw=0.8,
            label=name if crit.shape[0] <= 6 else None,
        )
    target = float(crit["target_halfwidth"].iloc[0])
    right.axhline(target, color="k", ls="--", lw=0.8, label=f"target {target:g}")
    if compare is not None:
        for _, row in compare.iterrows():
            half = 0.5 * (row["rho_c_high"] - row["rho_c_low"])
            right.plot(
                [row["rho_c_n_runs"]], [half], "s", color="C3", label=f"fixed grid {row['sweep']}"
            )
    right.set_xscale("log")
    right.set_yscale("log")
    right.set_xlabel("runs")
    right.set_ylabel(f"half-width of the 95 % CI of the critical {axis}")
    text = [
        f"{r['slice']}: {r['rho_c']:.4f} [{r['rho_c_low']:.4f}, {r['rho_c_high']:.4f}], "
        f"{r['rho_c_n_runs']} runs"
        for _, r in crit.head(4).iterrows()
    ]
    if compare is not None:
        text += [
            f"fixed: {r['rho_c']:.4f} [{r['rho_c_low']:.4f}, {r['rho_c_high']:.4f}], "
            f"{r['rho_c_n_runs']} runs"
            for _, r in compare.iterrows()
        ]
    right.text(0.02, 0.02, "\n".join(text), transform=right.transAxes, fontsize=6, va="bottom")
    right.legend(fontsize=6, loc="upper right")
    right.set_title("CI half-width against runs")
    return fig


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    plotting.setup(smk)
    crit = read_frame(smk.input.critical)
    compare = read_frame(smk.input.compare[0]) if smk.params.compare else None
    fig = draw(
        crit,
        read_frame(smk.input.rounds),
        read_frame(smk.input.summary),
        smk.params.axis,
        compare,
        smk.params.sweep,
    )
    plotting.save(fig, smk.output.png, smk.output.pdf)
