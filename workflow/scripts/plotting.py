"""Shared helpers of the figure scripts: style, deterministic saving, hexagonal rasters."""

import logging

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from cycler import cycler  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: E402
from workflow_io import log_to  # noqa: E402

from lga.render import LOCKED_CODE, PAD_CODE, WALL_CODE, raster_codes  # noqa: E402

HEX_DX = np.sqrt(3) / 2  # column spacing of the hexagonal lattice, in row spacings
WALL, LOCKED = -2, -1  # raster codes besides the particle count 0..7
WALL_COLOUR = "#4d4d4d"
LOCKED_COLOUR = "#e6550d"
#: particle counts 1..7: seaborn's "mako_r" palette of 9 colours without its two lightest
COUNT_COLOURS = ["#3eb4ad", "#3497a9", "#357aa2", "#395d9c", "#413f80", "#382a54", "#251729"]
#: seaborn's theme (context "paper", style "ticks", palette "deep") as the rcParams it sets,
#: so that a figure job does not import seaborn (0.9 s, most of it scipy.stats)
STYLE = {
    "axes.axisbelow": True,
    "axes.edgecolor": ".15",
    "axes.labelcolor": ".15",
    "axes.labelsize": 9.6,
    "axes.linewidth": 1.0,
    "axes.prop_cycle": cycler(color=["#4c72b0", "#dd8452", "#55a868", "#c44e52", "#8172b3",
                                     "#937860", "#da8bc3", "#8c8c8c", "#ccb974", "#64b5cd"]),
    "axes.titlesize": 9.6,
    "font.sans-serif": ["Arial", "DejaVu Sans", "Liberation Sans", "Bitstream Vera Sans",
                        "sans-serif"],
    "font.size": 9.6,
    "grid.color": ".8",
    "legend.fontsize": 8.8,
    "legend.title_fontsize": 9.6,
    "lines.linewidth": 1.2,
    "lines.markersize": 4.8,
    "lines.solid_capstyle": "round",
    "patch.edgecolor": "w",
    "patch.force_edgecolor": True,
    "patch.linewidth": 0.8,
    "text.color": ".15",
    "xtick.color": ".15",
    "xtick.labelsize": 8.8,
    "xtick.major.size": 4.8,
    "xtick.major.width": 1.0,
    "xtick.minor.size": 3.2,
    "xtick.minor.width": 0.8,
    "ytick.color": ".15",
    "ytick.labelsize": 8.8,
    "ytick.major.size": 4.8,
    "ytick.major.width": 1.0,
    "ytick.minor.size": 3.2,
    "ytick.minor.width": 0.8,
}  # fmt: skip


def setup(snakemake):
    """Log to the job's log file; set a fixed style and deterministic output."""
    log_to(snakemake)
    plt.rcParams.update(STYLE)
    plt.rcParams.update({"svg.hashsalt": "lga", "savefig.dpi": 150, "figure.dpi": 150})


def save(fig, png, pdf):
    """Write PNG and PDF with no time stamps, so reruns give identical files."""
    fig.savefig(png, metadata={"Software": None})
    fig.savefig(pdf, metadata={"CreationDate": None, "Creator": None, "Producer": None})
    plt.close(fig)
    logging.info("wrote %s and %s", png, pdf)


def describe(meta):
    """Short text of a run's main parameters, for figure titles."""
    params = meta.get("params", {})
    # mu only where the friction rule runs: `friction` true and mu > 0 (see lga scenes)
    friction = params.get("friction") and params.get("mu", 0) > 0
    keys = ("g", "p", "mu") if friction else ("g", "p")
    parts = [f"{key} = {params[key]:g}" for key in keys if key in params]
    if "density" in params:
        parts.append(f"density {100 * params['density']:.0f} %")
    if "H" in params and "W" in params:
        parts.append(f"{params['H']} x {params['W']}")
    return ", ".join(parts)


def hex_raster(cells, locked):
    """Doubled-row raster of one snapshot [H, W] -> [2H + 1, W] of raster codes.

    Each cell covers two raster rows; odd columns are shifted down by one raster row (half a
    cell), as on the hexagonal lattice (``lga.render.raster_codes``). Codes: particle count
    0..7, WALL, LOCKED; NaN pads.
    """
    codes = raster_codes(cells, locked).astype(float)
    out = codes.copy()
    out[codes == WALL_CODE] = WALL
    out[codes == LOCKED_CODE] = LOCKED
    out[codes == PAD_CODE] = np.nan
    return out


def cell_colours(with_locked):
    """Colour map, norm and labels of the raster codes."""
    colours = [WALL_COLOUR, LOCKED_COLOUR, "white", *COUNT_COLOURS]
    labels = ["wall", "locked", "0", *[str(k) for k in range(1, 8)]]
    codes = [WALL, LOCKED, *range(8)]
    if not with_locked:
        del colours[1], labels[1], codes[1]
    cmap = ListedColormap(colours)
    cmap.set_bad(alpha=0)
    bounds = [code - 0.5 for code in codes] + [codes[-1] + 0.5]
    return cmap, BoundaryNorm(bounds, cmap.N), codes, labels


def draw_cells(ax, cells, locked, cmap, norm):
    """Draw one snapshot in lattice coordinates (x = column * sqrt(3)/2, y = row, 0 on top)."""
    height, width = cells.shape
    ax.imshow(
        hex_raster(cells, locked),
        cmap=cmap,
        norm=norm,
        interpolation="nearest",
        extent=(0, width * HEX_DX, height + 0.5, 0),
    )
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)
