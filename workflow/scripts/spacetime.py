"""Fig. 11: space-time diagram of the pipe's row density (rows down, steps across).

Top: the whole run. Middle: its last `zoom` steps, where the slope of the stripes (the speed
of the density waves; up = negative slope) can be read. Bottom: the power spectrum of the
density of one pipe segment with the fitted power law over the protocol's fit range, and the
measured wave speed with its CI over the sweep's runs (the waves table).
"""

import matplotlib.pyplot as plt
import numpy as np
import plotting

from lga.analysis import protocol, spectra, waves
from lga.io import read_frame, read_meta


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


def spectrum(ax, grid):
    """Welch spectrum of the segment density with the fitted power law (lga.analysis.waves protocol)."""
    rho = grid.to_numpy().T[protocol.PIPE_SKIP :]  # (T, H)
    seg = spectra.segment_density(rho, protocol.PIPE_SEGMENT)
    freqs, power = spectra.power_spectrum(seg, nperseg=min(protocol.PIPE_NPERSEG, seg.size))
    fit = spectra.spectrum_exponent(freqs, power, *protocol.PIPE_FIT)
    ax.loglog(freqs[1:], power[1:], lw=0.8, color="0.3", label="segment density, this run")
    f = np.geomspace(*protocol.PIPE_FIT, 20)
    ax.loglog(
        f,
        fit.amplitude * f ** (-fit.alpha),
        "r-",
        lw=2,
        label=f"fit: f^-{fit.alpha:.2f} (s.e. {fit.stderr:.2f})",
    )
    ax.loglog(
        f,
        fit.amplitude * f ** (-4 / 3) * (f[0] ** (4 / 3 - fit.alpha)),
        "b--",
        lw=1,
        label="f^-4/3 (Peng and Herrmann)",
    )
    ax.axvspan(*protocol.PIPE_FIT, color="r", alpha=0.07)
    ax.set_xlabel("frequency (1 / step)")
    ax.set_ylabel("power")
    ax.legend(fontsize=7, loc="lower left")


def plot(path, waves_path, zoom, png, pdf):
    seeds = read_frame(path, columns=["seed"])["seed"].to_numpy()
    seed = int(seeds.min())
    table = read_frame(path, filters=[("seed", "==", seed)])
    grid = table.pivot(index="row", columns="step", values="density").sort_index()
    low, high = np.nanpercentile(grid.to_numpy(), [1, 99])  # robust colour range
    fig, (top, bottom, spec) = plt.subplots(
        3, 1, figsize=(9, 9.5), layout="constrained", height_ratios=(1, 1, 1.1)
    )
    image = draw(top, grid, low, high)
    last = grid.columns[-min(zoom, grid.shape[1]) :]
    draw(bottom, grid[last], low, high)
    top.set_title("whole run", fontsize=9)
    bottom.set_title(f"last {len(last)} steps", fontsize=9)
    bottom.set_xlabel("step")
    fig.colorbar(image, ax=[top, bottom], label="row density (1st-99th percentile)", extend="both")
    spectrum(spec, grid)
    table = read_frame(waves_path)
    v = waves.velocity_ci(table["velocity"].to_numpy())
    a = waves.velocity_ci(table["alpha"].to_numpy())
    spec.set_title(
        f"segment rows {protocol.PIPE_SEGMENT.start}-{protocol.PIPE_SEGMENT.stop - 1}, seed {seed}; "
        f"over the point's {v.n} runs: wave speed {v.estimate:.3f} [{v.low:.3f}, {v.high:.3f}] "
        f"rows/step, exponent {a.estimate:.2f} [{a.low:.2f}, {a.high:.2f}] (95 % CI, {v.method})",
        fontsize=8,
    )
    meta = plotting.describe(read_meta(path))
    fig.suptitle(f"Pipe: row density vs time, seed {seed} ({meta})", fontsize=10)
    plotting.save(fig, png, pdf)


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    plotting.setup(smk)
    plot(smk.input.spacetime, smk.input.waves, smk.params.zoom, smk.output.png, smk.output.pdf)
