"""Fig. 15: time to the first clog from a fresh fill, per outlet width.

One panel per density (the sweep's other axis): the Kaplan-Meier survival function of the
first-clog step for each outlet width D (steps, with the pointwise interval as a band) and the
fitted exponential S(t) = exp(-t / tau) (dashed). Last two panels: tau against D with its
exact interval (a triangle where no run clogged: tau is then a lower bound), and the p-value
of the likelihood-ratio test of the exponential against a Weibull law, with the fitted Weibull
shape k in the table clog_time.parquet.
"""

import math

import matplotlib.pyplot as plt
import numpy as np
import plotting
import seaborn as sns
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from workflow_io import read_meta

from lga.io import read_frame


def groups(table, by):
    return table.groupby(by, sort=True) if by else [((), table)]


def draw_survival(ax, curves, fits, norm, cmap):
    for d, curve in curves.groupby("outlet_width", sort=True):
        colour = cmap(norm(d))
        t = curve["time"].to_numpy()
        ax.step(t, curve["survival"], where="post", color=colour, lw=1)
        ax.fill_between(t, curve["low"], curve["high"], step="post", color=colour, alpha=0.12, lw=0)
        fit = fits[fits["outlet_width"] == d].iloc[0]
        if fit["tau_status"] == "ok":
            tt = np.linspace(0, t.max(), 200)
            ax.plot(tt, np.exp(-tt / fit["tau"]), color=colour, lw=0.8, ls="--")
    ax.set_yscale("log")
    ax.set_ylim(max(0.5 / curves["at_risk"].max(), 1e-3), 1.15)
    ax.set_xlim(left=0)
    ax.set_xlabel("step of the first clog $t$")
    ax.set_ylabel("S(t) = P(no clog before t)")


def plot(fits_path, survival_path, confidence, png, pdf):
    fits = read_frame(fits_path)
    curves = read_frame(survival_path)
    by = [c for c in read_meta(fits_path, b"lga_sweep")["by"] if c != "outlet_width"]
    keys = [key for key, _ in groups(fits, by)]
    n_panels = len(keys) + 2
    cols = n_panels if n_panels <= 4 else math.ceil(n_panels / 2)
    rows = math.ceil(n_panels / cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(3.2 * cols, 2.9 * rows), squeeze=False, layout="constrained"
    )
    axes = axes.ravel()
    widths = np.sort(fits["outlet_width"].unique())
    cmap = sns.color_palette("viridis", as_cmap=True)
    norm = Normalize(widths.min(), max(widths.max(), widths.min() + 1))
    palette = sns.color_palette("rocket", len(keys))
    level = f"{100 * confidence:g} %"
    tau_ax, gof_ax = axes[len(keys)], axes[len(keys) + 1]
    for i, (key, group) in enumerate(groups(fits, by)):
        key = key if isinstance(key, tuple) else (key,)
        where = ", ".join(f"{c} = {v:g}" for c, v in zip(by, key, strict=True))
        mask = np.ones(len(curves), dtype=bool)
        for column, value in zip(by, key, strict=True):
            mask &= (curves[column] == value).to_numpy()
        draw_survival(axes[i], curves[mask], group, norm, cmap)
        runs = int(group["n_runs"].max())
        axes[i].set_title(f"{where or 'all runs'} ({runs} runs per width)", fontsize=8)
        group = group.sort_values("outlet_width")
        colour = palette[i]
        ok = group["tau_status"] != "no-clog"
        tau_ax.errorbar(
            group["outlet_width"][ok],
            group["tau"][ok],
            yerr=np.clip(
                [group["tau"][ok] - group["tau_low"][ok], group["tau_high"][ok] - group["tau"][ok]],
                0,
                None,
            ),
            color=colour,
            marker="o",
            markersize=3,
            capsize=2,
            label=where,
        )
        tau_ax.plot(
            group["outlet_width"][~ok],
            group["tau"][~ok],
            color=colour,
            marker="^",
            markersize=4,
            linestyle="none",
        )
        tested = group["gof_status"] != "too-few-clogs"
        gof_ax.plot(
            group["outlet_width"][tested],
            np.clip(group["gof_p_value"][tested], 1e-16, 1),
            color=colour,
            marker="o",
            markersize=3,
            label=where,
        )
    tau_ax.set_yscale("log")
    tau_ax.set_xlabel("outlet width $D$ (cells)")
    tau_ax.set_ylabel(r"mean time to clog $\tau$ (steps)")
    tau_ax.set_title(rf"$\tau$ [{level} CI]; $\blacktriangle$: no clog, lower bound", fontsize=8)
    tau_ax.legend(fontsize=6)
    gof_ax.axhline(0.05, color="grey", lw=0.8, ls=":")
    gof_ax.set_yscale("log")
    gof_ax.set_ylim(1e-16, 2)
    gof_ax.set_xlabel("outlet width $D$ (cells)")
    gof_ax.set_ylabel("p-value, exponential vs Weibull")
    gof_ax.set_title("goodness of fit (likelihood ratio; >= 3 clogs)", fontsize=8)
    gof_ax.legend(fontsize=6)
    for ax in axes[n_panels:]:
        ax.set_visible(False)
    fig.colorbar(
        ScalarMappable(norm=norm, cmap=cmap),
        ax=axes[: len(keys)].tolist(),
        label="outlet width $D$",
        shrink=0.6,
    )
    plotting.save(fig, png, pdf)


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    plotting.setup(smk)
    plot(smk.input.fits, smk.input.survival, smk.params.confidence, smk.output.png, smk.output.pdf)
