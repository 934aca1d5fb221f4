"""Fig. 7: ensemble Shannon entropy of the box vs step, with its equilibrium expectation."""

import matplotlib.pyplot as plt
import plotting

from lga.io import read_frame


def plot(path, png, pdf):
    table = read_frame(path)
    runs = int(table["runs"].iloc[0])
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.2), sharex=True, layout="constrained")
    panels = [
        ("entropy", "expected_entropy", r"$-\sum_i P_i \ln P_i$ (Eq. 1)"),
        (
            "binary_entropy",
            "expected_binary_entropy",
            r"$-\sum_i [P_i \ln P_i + (1-P_i)\ln(1-P_i)]$",
        ),
    ]
    for ax, (column, expected, label), colour in zip(axes, panels, ("C0", "C1"), strict=True):
        ax.plot(table["step"], table[column], color=colour, label="simulation")
        ax.plot(
            table["step"],
            table[expected],
            color="black",
            linestyle="--",
            linewidth=1,
            label=f"equilibrium, {runs} runs",
        )
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("step")
        ax.set_ylabel("entropy (nats)")
        ax.set_ylim(bottom=0)
        ax.legend(loc="lower right", fontsize=8)
    fig.suptitle(f"Box: Shannon entropy of the cell occupancy over {runs} runs", fontsize=10)
    plotting.save(fig, png, pdf)


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    plotting.setup(smk)
    plot(smk.input[0], smk.output.png, smk.output.pdf)
