"""Snapshot figures (Figs. 6, 8, 10, 12): cell occupancy at increasing steps.

One row of panels per input file (sweep point), panels at evenly spaced snapshot steps of the
first seed. Cells are drawn on a doubled-row raster: odd columns sit half a cell lower.
"""

import logging

import matplotlib.pyplot as plt
import numpy as np
import plotting
from matplotlib.cm import ScalarMappable

from lga.io import read_snapshots

MAX_WIDTH, MAX_HEIGHT = 10.0, 8.5  # inches of the panel area


def panel_indices(cells, n_panels):
    """At most n_panels evenly spaced snapshot indices over the part of a run that changes.

    Snapshots after the state froze (the run stopped: container empty or jammed for good)
    repeat the last state and are left out, and so are empty containers.
    """
    changed = np.flatnonzero((cells[1:] != cells[:-1]).any(axis=(1, 2)))
    last = changed[-1] + 1 if len(changed) else 0
    keep = np.arange(last + 1)
    occupied = ((cells[keep] & 0x7F) != 0).any(axis=(1, 2))
    if occupied.any():
        keep = keep[occupied]
    stride = max(1, int(np.ceil((len(keep) - 1) / max(1, n_panels - 1))))
    return keep[::stride]


def plot(paths, labels, title, n_panels, png, pdf):
    runs = [read_snapshots(path) for path in paths]
    with_locked = any(run["locked"].any() for run in runs)
    cmap, norm, codes, code_names = plotting.cell_colours(with_locked)
    height, width = runs[0]["cells"].shape[2:]
    aspect = (height + 0.5) / (width * plotting.HEX_DX)
    ncols = n_panels if aspect > 1.5 or len(runs) > 1 else int(np.ceil(n_panels / 2))
    nrows_per_run = int(np.ceil(n_panels / ncols))
    nrows = nrows_per_run * len(runs)
    panel_w = min(2.6, MAX_WIDTH / ncols)
    panel_h = panel_w * aspect
    if panel_h * nrows > MAX_HEIGHT:
        panel_h = MAX_HEIGHT / nrows
        panel_w = panel_h / aspect
    narrow = panel_w < 0.8
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(max(6.0, ncols * (panel_w + 0.2) + 1.4), nrows * (panel_h + 0.3) + 0.6),
        squeeze=False,
        layout="constrained",
    )
    for ax in axes.flat:
        ax.set_axis_off()
    for r, (run, label) in enumerate(zip(runs, labels, strict=True)):
        picks = panel_indices(run["cells"][0], n_panels)
        logging.info("%s: seed %d, steps %s", label, run["seeds"][0], run["steps"][picks])
        for k, snap in enumerate(picks):
            ax = axes[r * nrows_per_run + k // ncols, k % ncols]
            ax.set_axis_on()
            plotting.draw_cells(ax, run["cells"][0, snap], run["locked"][0, snap], cmap, norm)
            step = run["steps"][snap]
            ax.set_title(f"{step}" if narrow else f"step {step}", fontsize=7 if narrow else 8)
            if len(runs) > 1 and k == 0:
                ax.set_ylabel(label, fontsize=8)
    mappable = ScalarMappable(norm=norm, cmap=cmap)
    bar = fig.colorbar(mappable, ax=axes, shrink=0.6, ticks=codes, aspect=30)
    bar.ax.set_yticklabels(code_names, fontsize=7)
    bar.set_label("particles per cell")
    seed = runs[0]["seeds"][0]
    fig.suptitle(f"{title} (seed {seed}{'; step above each panel' if narrow else ''})", fontsize=10)
    plotting.save(fig, png, pdf)


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    plotting.setup(smk)
    plot(
        paths=list(smk.input),
        labels=smk.params.labels,
        title=smk.params.title,
        n_panels=smk.params.panels,
        png=smk.output.png,
        pdf=smk.output.pdf,
    )
