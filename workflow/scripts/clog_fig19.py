"""Fig. 19: avalanche sizes between clogs against the outlet width.

(a) The size distribution n(s) per width on a log-linear scale with the fitted exponential
tail; (b) the collapse of P(s / <s>) with exp(-x) for reference; (c) <s> against D with its
95 % CI and the two fitted laws, exp(a + c D^2) and A (D_c - D)^-gamma, compared by AIC.
"""

import matplotlib.pyplot as plt
import numpy as np
import plotting

from lga.io import read_frame


def law_curve(laws, name, d):
    p = laws[laws["law"] == name].set_index("param")["estimate"]
    if name == "exp-d2":
        return np.exp(p["a"] + p["c"] * d**2)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(d < p["D_c"], p["A"] * (p["D_c"] - d) ** (-p["gamma"]), np.nan)


def plot(runs, stats, collapse, laws, png, pdf):
    av = read_frame(runs)
    st = read_frame(stats).sort_values("outlet_width")
    col = read_frame(collapse)
    lw = read_frame(laws)
    widths = st["outlet_width"].to_numpy()
    cmap = plt.get_cmap("viridis")
    colour = {w: cmap(i / max(len(widths) - 1, 1)) for i, w in enumerate(widths)}
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(15, 4.6), layout="constrained")
    kept = av[(av["index"] > 0) & (av["size"] > 0)]
    # (a) shows every other width up to the fourth (on one size axis the widest ones would
    # squeeze the others to the left edge; (b) shows them all)
    shown = set(widths[::2][:4])
    for _, row in st.iterrows():
        w = int(row["outlet_width"])
        if w not in shown:
            continue
        s = kept.loc[kept["outlet_width"] == w, "size"].to_numpy()
        if s.size < 5:
            continue
        edges = np.linspace(0, np.quantile(s, 0.995), 30)
        hist, _ = np.histogram(s, bins=edges)
        centre = 0.5 * (edges[1:] + edges[:-1])
        dens = hist / (s.size * np.diff(edges))
        a.semilogy(
            centre[hist > 0],
            dens[hist > 0],
            "o",
            ms=3,
            color=colour[w],
            label=f"D = {w} ({s.size})",
        )
        if row.get("tail_status") == "ok":
            x = np.linspace(row["tail_s_min"], edges[-1], 50)
            frac = row["tail_n"] / s.size
            lam = row["tail_rate"]
            a.semilogy(
                x,
                frac * (1 - np.exp(-lam)) * np.exp(-lam * (x - row["tail_s_min"])),
                "-",
                color=colour[w],
                lw=1,
            )
    a.set_xlabel("avalanche size s (particles)")
    a.set_ylabel("n(s)")
    a.set_title("(a) size distribution; lines: exponential tail fits (s >= median)", fontsize=9)
    a.legend(fontsize=7, title="outlet width (avalanches)", title_fontsize=7)
    for w, g in col.groupby("group"):
        g = g[g["count"] > 0]
        b.errorbar(
            g["x"],
            g["density"],
            yerr=g["density_se"],
            fmt="o-",
            ms=3,
            lw=0.8,
            color=colour.get(int(w), "k"),
            label=f"D = {int(w)}",
        )
    x = np.linspace(0, 5, 50)
    b.semilogy(x, np.exp(-x), "k--", lw=1, label="exp(-x)")
    b.set_yscale("log")
    b.set_xlabel("s / <s>")
    b.set_ylabel("P(s / <s>)")
    b.set_title("(b) collapse of the scaled sizes", fontsize=9)
    b.legend(fontsize=7, ncol=2)
    c.errorbar(
        widths,
        st["mean"],
        yerr=[st["mean"] - st["mean_low"], st["mean_high"] - st["mean"]],
        fmt="ko",
        ms=4,
        capsize=3,
        label="<s> (95 % CI)",
    )
    if len(lw):
        d = np.linspace(widths.min(), widths.max() + 0.5, 200)
        dd = lw["delta_aic"].iloc[0]
        c.semilogy(d, law_curve(lw, "exp-d2", d), "r-", label="exp(a + c D^2)")
        c.semilogy(d, law_curve(lw, "divergence", d), "b--", label="A (D_c - D)^-gamma")
        pref = lw["preferred"].iloc[0]
        status = lw.loc[lw["law"] == "divergence", "status"].iloc[0]
        note = "" if status == "ok" else f"\ndivergence fit: {status} (best D_c at the search end)"
        c.set_title(
            f"(c) mean avalanche; AIC(div) - AIC(exp) = {dd:.1f}, {pref} preferred{note}",
            fontsize=8,
        )
    c.set_yscale("log")
    c.set_xlabel("outlet width D (cells)")
    c.set_ylabel("<s> (particles)")
    c.legend(fontsize=7)
    fig.suptitle(
        "Avalanches between clogs (recirculating inlet, clogs broken by an air pulse)", fontsize=10
    )
    plotting.save(fig, png, pdf)


if __name__ == "__main__":
    # `snakemake` is defined by Snakemake's script directive.
    smk = snakemake  # noqa: F821
    plotting.setup(smk)
    plot(
        smk.input.runs,
        smk.input.stats,
        smk.input.collapse,
        smk.input.laws,
        smk.output.png,
        smk.output.pdf,
    )
