"""Fig. 14: jam probability against the outlet width, and the (density, width) phase diagram.

Left: fraction of jammed runs against the outlet width D, one curve per density, with its
Wilson interval, the fitted logistic P(jam | D) and D_c with its interval at P = 1/2 (no
interval where the logistic's goodness of fit rejects it at 1 - confidence). Right:
the jammed fraction over the (density, D) grid as a colour map, with D_c(rho) (fit along D at
each density) and rho_c(D) (fit along density at each width) with their intervals.
"""

import matplotlib.pyplot as plt
import numpy as np
import plotting
import seaborn as sns

from lga.io import read_frame


def rejected(widths, confidence):
    """Rows whose logistic in D is rejected by its goodness of fit (``d_c_gof_p``)."""
    if "d_c_gof_p" not in widths:
        return np.zeros(len(widths), dtype=bool)
    return (widths["d_c_gof_p"] < 1 - confidence).to_numpy()


def label(value, bracket, status, gof_p=None):
    if gof_p is not None:
        return f"{value:.2f} (logistic rejected, p = {gof_p:.3f})"
    return f"{value:.2f} [{bracket[0]:.2f}, {bracket[1]:.2f}]" + (
        "" if status == "ok" else f" ({status})"
    )


def draw_curves(ax, stats, widths, colours, level, confidence):
    refused = rejected(widths, confidence)
    for (rho, group), colour in zip(stats.groupby("density", sort=True), colours, strict=True):
        group = group.sort_values("outlet_width")
        yerr = np.clip(
            [group["jam_prob"] - group["jam_low"], group["jam_high"] - group["jam_prob"]], 0, None
        )
        row = np.flatnonzero((widths["density"] == rho).to_numpy())[0]
        fit = widths.iloc[row]
        gof_p = float(fit["d_c_gof_p"]) if refused[row] else None
        ax.errorbar(
            group["outlet_width"],
            group["jam_prob"],
            yerr=yerr,
            color=colour,
            marker="o",
            markersize=3,
            capsize=2,
            linestyle="none",
        )
        bracket = (fit["d_c_low"], fit["d_c_high"])
        text = rf"$\rho$ = {rho:g}: $D_c$ = " + label(fit["d_c"], bracket, fit["d_c_status"], gof_p)
        if fit["d_c_status"] == "ok":
            d = np.linspace(0, group["outlet_width"].max() + 1, 300)
            w = max(fit["d_c_width"], 1e-9)
            ax.plot(d, 1 / (1 + np.exp((d - fit["d_c"]) / w)), color=colour, lw=1, label=text)
        else:
            ax.plot([], [], color=colour, lw=1, ls=":", label=text)
        ax.errorbar(
            [fit["d_c"]],
            [0.5],
            xerr=None
            if gof_p is not None
            else [[fit["d_c"] - bracket[0]], [bracket[1] - fit["d_c"]]],
            color=colour,
            marker="D",
            markersize=4,
            capsize=3,
        )
    ax.set_xlabel("outlet width $D$ (cells)")
    ax.set_ylabel("P(jam)")
    ax.set_ylim(-0.03, 1.03)
    ax.set_xlim(0.5, stats["outlet_width"].max() + 1)
    ax.legend(
        title=rf"logistic fit, $D_c$ [{level} CI]",
        fontsize=6,
        title_fontsize=7,
        loc="upper right",
    )


def draw_map(fig, ax, stats, widths, critical, confidence):
    rhos = np.sort(stats["density"].unique())
    ds = np.sort(stats["outlet_width"].unique())
    grid = stats.pivot(index="outlet_width", columns="density", values="jam_prob")
    grid = grid.reindex(index=ds, columns=rhos)

    def edges(v):
        mid = (v[1:] + v[:-1]) / 2
        return np.concatenate(([v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]))

    mesh = ax.pcolormesh(edges(rhos), edges(ds), grid.to_numpy(), cmap="Greys", vmin=0, vmax=1)
    fig.colorbar(mesh, ax=ax, label="jammed fraction", shrink=0.8)
    refused = rejected(widths, confidence)
    ok = (widths["d_c_status"] == "ok").to_numpy()
    marks = ((ok & ~refused, "o", "fit"), (~ok, "^", "bracket"), (ok & refused, "x", "rejected"))
    for mask, marker, name in marks:
        sub = widths[mask]
        if sub.empty:
            continue
        ax.errorbar(
            sub["density"],
            sub["d_c"],
            yerr=None
            if name == "rejected"
            else np.clip([sub["d_c"] - sub["d_c_low"], sub["d_c_high"] - sub["d_c"]], 0, None),
            color="C3",
            marker=marker,
            markersize=4,
            capsize=2,
            linestyle="none",
            label=rf"$D_c(\rho)$ ({name})",
        )
    crit = critical.sort_values("outlet_width")
    okc = crit["rho_c_status"] == "ok"
    ax.plot(crit["rho_c"][okc], crit["outlet_width"][okc], color="C0", lw=1)
    for mask, marker, name in ((okc, "s", "fit"), (~okc, ">", "bracket")):
        sub = crit[mask]
        ax.errorbar(
            sub["rho_c"],
            sub["outlet_width"],
            xerr=np.clip(
                [sub["rho_c"] - sub["rho_c_low"], sub["rho_c_high"] - sub["rho_c"]], 0, None
            ),
            color="C0",
            marker=marker,
            markersize=4,
            capsize=2,
            linestyle="none",
            label=rf"$\rho_c(D)$ ({name})",
        )
    ok_w = widths[ok].sort_values("density")
    ax.plot(ok_w["density"], ok_w["d_c"], color="C3", lw=1)
    ax.set_xlim(edges(rhos)[0], edges(rhos)[-1])
    ax.set_ylim(edges(ds)[0], edges(ds)[-1])
    ax.set_xlabel(r"fill density $\rho$")
    ax.set_ylabel("outlet width $D$ (cells)")
    ax.legend(fontsize=6, loc="upper left")


def plot(stats_path, critical_path, width_path, confidence, png, pdf):
    stats = read_frame(stats_path)
    critical = read_frame(critical_path)
    widths = read_frame(width_path)
    level = f"{100 * confidence:g} %"
    colours = sns.color_palette("viridis", stats["density"].nunique())
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.5), layout="constrained")
    draw_curves(left, stats, widths, colours, level, confidence)
    runs = int(stats["n_runs"].min())
    left.set_title(f"Jam probability against outlet width ({runs} runs per point)", fontsize=9)
    draw_map(fig, right, stats, widths, critical, confidence)
    right.set_title(
        r"Phase diagram: jammed fraction, $D_c(\rho)$ and $\rho_c(D)$" + f" ({level} CI)",
        fontsize=9,
    )
    plotting.save(fig, png, pdf)


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    plotting.setup(smk)
    plot(
        smk.input.stats,
        smk.input.critical,
        smk.input.width,
        smk.params.confidence,
        smk.output.png,
        smk.output.pdf,
    )
