"""Fig. 9: hopper outflow per step and its running mean, and the particles left.

The running mean is trailing (pandas ``rolling``); its first window-1 values average what is
there so far.
"""

import matplotlib.pyplot as plt
import plotting

from lga.io import read_frame, read_meta


def plot(path, window, png, pdf):
    trace = read_frame(path)
    seed = int(trace["seed"].min())
    run = trace[trace["seed"] == seed].sort_values("step")
    interval = int(run["step"].diff().min()) if len(run) > 1 else 1
    per_step = run["outflow"] / interval
    rows = max(1, window // interval)
    seeds = trace["seed"].nunique()

    fig, (top, bottom) = plt.subplots(
        2, 1, figsize=(7, 4.5), sharex=True, height_ratios=(2, 1), layout="constrained"
    )
    top.plot(run["step"], per_step, color="0.7", linewidth=0.6, label="outflow per step")
    top.plot(
        run["step"],
        per_step.rolling(rows, min_periods=1).mean(),
        color="C0",
        linewidth=1.4,
        label=f"{rows * interval}-step running mean",
    )
    if seeds > 1:
        mean = trace.groupby("step")["outflow"].mean() / interval
        top.plot(
            mean.index,
            mean.rolling(rows, min_periods=1).mean(),
            color="C3",
            linewidth=1,
            linestyle="--",
            label=f"running mean over {seeds} runs",
        )
    top.set_ylabel("particles leaving per step")
    top.set_ylim(bottom=0)
    top.legend(loc="upper right", fontsize=8)
    for s, group in trace.groupby("seed"):
        bottom.plot(
            group["step"],
            group["particles"],
            color="C0" if s == seed else "0.8",
            linewidth=1 if s == seed else 0.6,
            zorder=3 if s == seed else 2,
        )
    bottom.set_xlabel("step")
    bottom.set_ylabel("particles in hopper")
    bottom.set_ylim(bottom=0)
    title = f"Hopper outflow ({plotting.describe(read_meta(path))})"
    if seeds > 1:
        title += f"; seed {seed} in colour, {seeds} runs"
    fig.suptitle(title, fontsize=10)
    plotting.save(fig, png, pdf)


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    plotting.setup(smk)
    plot(smk.input[0], smk.params.window, smk.output.png, smk.output.pdf)
