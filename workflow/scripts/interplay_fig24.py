"""Fig. 24: jamming and density waves in one container. (a) The outlet
density before each clog against random flowing times (event-triggered average); (b) the clog
rate with and without a dense outlet; (c) the wave speed in bands of rows against the distance
from the outlet, with the compaction front and the free pipe's speed; (d) the wave amplitude
and coherence against the fill density; (e) the time to clog at fill 0.7 against landing and g,
(f) the compaction front against the wave speed; (g) the time to clog and the wave speed against
the dissipation p; (h) rho_c against landing, g and p."""

import matplotlib.pyplot as plt
import numpy as np
from plotting import save, setup

from lga.io import read_frame


def err(sel):
    """Error bars from the interval columns; an unbounded side is drawn to the estimate."""
    lo = (sel["estimate"] - sel["low"]).to_numpy(dtype=float)
    hi = (sel["high"] - sel["estimate"]).to_numpy(dtype=float)
    return np.nan_to_num(np.vstack([lo, hi]), nan=0.0, posinf=0.0, neginf=0.0)


def finite(sel):
    return sel[np.isfinite(sel["estimate"].to_numpy(dtype=float))]


def main(snakemake):
    setup(snakemake)
    st = read_frame(snakemake.input.stats)
    pr = read_frame(snakemake.input.profiles)
    c = float(snakemake.params.wave_speed)
    dens = sorted(st.density.unique())
    colors = {d: plt.cm.viridis(i / max(len(dens) - 1, 1)) for i, d in enumerate(dens)}
    fig, ax = plt.subplots(2, 4, figsize=(22, 9))
    a, b, cc, dd, ee, ff, gg, hh = ax.ravel()
    for d in dens:
        for kind, ls in (("clog", "-"), ("random", ":")):
            s = pr[(pr.density == d) & (pr.kind == kind)]
            if not len(s):
                continue
            w = s.groupby("lag").apply(
                lambda x: np.average(x.outlet_density, weights=x["count"]), include_groups=False
            )
            a.plot(
                w.index,
                w.values,
                ls=ls,
                color=colors[d],
                label=f"fill {d:g}" if kind == "clog" else None,
            )
    a.set_xlabel("steps before the last exit of a clog (solid) / a random flowing time (dotted)")
    a.set_ylabel("outlet-region density (particles per cell)")
    a.set_title("(a) event-triggered outlet density")
    a.legend(fontsize=8)
    for q, mk, lab in (
        ("hazard_dense", "o", "dense outlet (upper quartile)"),
        ("hazard_calm", "s", "rest of the flowing time"),
    ):
        s = finite(st[st.quantity == q].sort_values("density"))
        s = s[s.estimate > 0]
        b.errorbar(s.density, s.estimate, yerr=err(s), marker=mk, capsize=3, label=lab)
    b.set_yscale("log")
    b.set_xlabel("fill density")
    b.set_ylabel("clogs per flowing step (exact 95 % CI)")
    b.set_title("(b) clog hazard")
    b.legend(fontsize=8)
    vel = st[st.quantity == "velocity"].copy()
    vel["mid"] = vel.band.map(lambda t: np.mean([float(v) for v in t.split("-")]))
    for d in dens:
        s = finite(vel[vel.density == d].sort_values("mid"))
        cc.errorbar(
            s.mid,
            s.estimate,
            yerr=err(s),
            marker="o",
            capsize=3,
            color=colors[d],
            label=f"fill {d:g}",
        )
    cc.axhline(c, color="k", ls="--", lw=1, label=f"free pipe c = {c:g}")
    fr = finite(st[st.quantity == "front_speed"])
    for _, r in fr.iterrows():
        cc.errorbar(
            [2],
            [r.estimate],
            yerr=[[r.estimate - r.low], [r.high - r.estimate]],
            marker="v",
            color=colors[r.density],
            capsize=3,
        )
    cc.annotate(
        "compaction front\nfrom the arch",
        (2, fr.estimate.min()),
        xytext=(30, -0.07),
        fontsize=8,
        arrowprops={"arrowstyle": "->", "lw": 0.5},
    )
    cc.set_xlabel("distance of the band's centre from the outlet (rows)")
    cc.set_ylabel("speed (rows/step, negative = upward; 95 % CI over runs)")
    cc.set_title("(c) waves in the flowing column and the compaction front")
    cc.legend(fontsize=8)
    for q, mk in (("amplitude", "o"), ("coherence", "s")):
        s = st[(st.quantity == q)]
        for band, g in s.groupby("band"):
            g = finite(g.sort_values("density"))
            dd.errorbar(
                g.density,
                g.estimate,
                yerr=err(g),
                marker=mk,
                capsize=2,
                label=f"{q}, rows {band} above the outlet",
            )
    dd.set_xlabel("fill density")
    dd.set_ylabel("amplitude (particles per cell) / coherence")
    dd.set_title("(d) wave amplitude and coherence")
    dd.legend(fontsize=6, ncol=2, loc="upper left")
    par = read_frame(snakemake.input.params)
    for g_, grp in par.groupby("g"):
        t = finite(grp[grp.quantity == "time_to_clog"].sort_values("landing"))
        ee.errorbar(t.landing, t.estimate, yerr=err(t), marker="o", capsize=3, label=f"g = {g_:g}")
        lb = grp[(grp.quantity == "time_to_clog") & ~np.isfinite(grp.estimate)]
        ee.scatter(lb.landing, lb.low, marker="^", s=50, facecolors="none", edgecolors="k")
    ee.set_yscale("log")
    ee.set_xlabel("landing")
    ee.set_ylabel("flowing steps per clog (exact 95 % CI; open triangles: no clog, lower bound)")
    ee.set_title("(e) time to clog at fill 0.7 against landing and g")
    ee.legend(fontsize=8)
    keys = ["landing", "g", "estimate", "low", "high"]
    fs = par[par.quantity == "front_speed"][keys]
    vs = par[(par.quantity == "velocity") & (par.band == "100-200")][keys]
    both = fs.merge(vs, on=["landing", "g"], suffixes=("_f", "_v")).set_index(["landing", "g"])
    # points whose band speed is not an upward wave (free fall mixed in) are left out
    both = both[np.isfinite(both.estimate_f) & (both.estimate_v < 0) & (both.high_v < 0)]
    for (lan, g_), r in both.iterrows():
        ff.errorbar(
            r.estimate_v,
            r.estimate_f,
            xerr=[[r.estimate_v - r.low_v], [r.high_v - r.estimate_v]],
            yerr=[[r.estimate_f - r.low_f], [r.high_f - r.estimate_f]],
            marker="o",
            capsize=2,
            label=f"landing {lan:g}, g {g_:g}",
        )
    for _, r in fr.iterrows():
        v = vel[(vel.density == r.density) & (vel.band == "100-200")]
        if len(v):
            ff.scatter(v.estimate, [r.estimate], marker="v", color=colors[r.density])
    lim = np.array([-0.2, 0.0])
    ff.plot(lim, lim, "k--", lw=1, label="front = wave speed")
    ff.set_xlim(-0.22, 0.0)
    ff.set_ylim(-0.22, 0.0)
    ff.set_xlabel("wave speed, rows 100-200 above the outlet (rows/step)")
    ff.set_ylabel("compaction front speed (rows/step)")
    ff.set_title("(f) compaction front against the waves (triangles: fill scan)")
    ff.legend(fontsize=7)
    time_and_speed_against_p(gg, read_frame(snakemake.input.p))
    rho_c_panel(hh, read_frame(snakemake.input.rhoc))
    fig.tight_layout()
    save(fig, snakemake.output.png, snakemake.output.pdf)


def time_and_speed_against_p(ax, par):
    """(g) Flowing steps per clog (exact interval) and the wave speed 100-200 rows up, vs p."""
    t = par[par.quantity == "time_to_clog"].sort_values("p")
    ok = finite(t)
    ax.errorbar(
        ok.p,
        ok.estimate,
        yerr=err(ok),
        marker="o",
        capsize=3,
        color="C0",
        label="flowing steps per clog",
    )
    lb = t[~np.isfinite(t.estimate)]
    ax.scatter(lb.p, lb.low, marker="^", s=50, facecolors="none", edgecolors="C0")
    ax.set_yscale("log")
    ax.set_xlabel("dissipation p (fill 0.7, landing 0.3, g 0.2)")
    ax.set_ylabel("flowing steps per clog (exact 95 % CI)", color="C0")
    tw = ax.twinx()
    v = finite(par[(par.quantity == "velocity") & (par.band == "100-200")].sort_values("p"))
    tw.errorbar(
        v.p,
        v.estimate,
        yerr=err(v),
        marker="s",
        capsize=3,
        color="C3",
        label="wave speed, rows 100-200",
    )
    tw.set_ylabel("wave speed 100-200 rows up (rows/step)", color="C3")
    ax.set_title("(g) time to clog and wave speed against p")


def rho_c_panel(ax, rc):
    """(h) rho_c with its interval per (landing, g, p); open symbols: logistic rejected (then
    no interval: it would be the uncertainty of a model the data reject) or not fitted."""
    labels, xs = [], []
    for i, (_, r) in enumerate(rc.sort_values(["p", "g", "landing"]).iterrows()):
        labels.append(f"l {r.landing:g}, g {r.g:g}, p {r.p:g}")
        xs.append(i)
        fitted = r.status == "ok"
        face = "none" if bool(r.rejected) or not fitted else f"C{int(r.g * 10) % 10}"
        yerr = None if bool(r.rejected) else [[r.rho_c - r.low], [r.high - r.rho_c]]
        ax.errorbar(
            [i],
            [r.rho_c],
            yerr=yerr,
            marker="o" if fitted else "s",
            mfc=face,
            color=f"C{int(r.g * 10) % 10}",
            capsize=3,
        )
    ax.set_xticks(xs, labels, rotation=60, ha="right", fontsize=7)
    ax.set_ylabel("rho_c (95 % interval)")
    ax.set_title(
        "(h) onset of clogging (open: logistic rejected, no bar, or not fitted)", fontsize=9
    )


main(snakemake)  # noqa: F821
