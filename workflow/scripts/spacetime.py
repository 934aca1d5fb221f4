"""Fig. 11: space-time diagram of the pipe's row density (rows down, steps across).

Top: the whole run. Bottom: its last `zoom` steps, where the slope of the stripes (the speed
of the density waves; up = negative slope) can be read.
"""

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import plotting
import pyarrow.parquet as pq
from workflow_io import read_meta


def draw(ax, grid, low, high):
    steps = grid.columns.to_numpy()
    rows = grid.index.to_numpy()
    image = ax.imshow(
        grid.to_numpy(),
        aspect="auto",
        cmap="viridis",
        vmin=low,
        vmax=high,
        interpolation="antialiased",
        extent=(steps[0] - 0.5, steps[-1] + 0.5, rows[-1] + 0.5, rows[0] - 0.5),
    )
    ax.set_ylabel("row (0 = top)")
    return image


def plot(path, zoom, png, pdf):
    seeds = pq.read_table(path, columns=["seed"])["seed"].to_numpy()
    seed = int(seeds.min())
    table = pd.read_parquet(path, filters=[("seed", "==", seed)])
    grid = table.pivot(index="row", columns="step", values="density").sort_index()
    low, high = np.nanpercentile(grid.to_numpy(), [1, 99])  # robust colour range
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6.5), layout="constrained")
    image = draw(top, grid, low, high)
    last = grid.columns[-min(zoom, grid.shape[1]) :]
    draw(bottom, grid[last], low, high)
    top.set_title("whole run", fontsize=9)
    bottom.set_title(f"last {len(last)} steps", fontsize=9)
    bottom.set_xlabel("step")
    fig.colorbar(image, ax=[top, bottom], label="row density (1st-99th percentile)", extend="both")
    meta = plotting.describe(read_meta(path))
    fig.suptitle(f"Pipe: row density vs time, seed {seed} ({meta})", fontsize=10)
    plotting.save(fig, png, pdf)


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    plotting.setup(smk)
    plot(smk.input[0], smk.params.zoom, smk.output.png, smk.output.pdf)
