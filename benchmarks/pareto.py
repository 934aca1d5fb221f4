"""Run time against error for the jam sweep (Fig. 13) and the entropy plateau (Fig. 7).

    python benchmarks/pareto.py [--out results/benchmarks]

A high-fidelity reference (100 seeds x 5000 steps on a fine density grid) gives rho_c, the
peak-flow density and the flow curve; every cheaper setting (fewer seeds, fewer steps, coarser
density spacing, fewer random bits, fewer bootstrap resamples, a shorter container) is timed and
compared with it. Writes ``pareto.json``, ``pareto.md`` and ``pareto.png``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from lga.analysis.stats import peak_flow_density, point_stats  # noqa: E402
from lga.analysis.transition import critical_density  # noqa: E402
from lga.options import RunOptions  # noqa: E402
from lga.sim import run_scene  # noqa: E402
from lga.sweeps.spec import expand, read_schema  # noqa: E402

SWEEP_SCHEMA = ROOT / "workflow" / "schemas" / "sweep.schema.yaml"

FINE = np.round(
    np.r_[np.arange(0.05, 0.15, 0.05), np.arange(0.15, 0.30, 0.01), np.arange(0.30, 1.001, 0.05)], 2
)


def sweep(grid, seeds, steps, bits=16, over=None, threads=2):
    """Summary rows of a jam sweep over the densities ``grid`` and its run time.

    The setting is written as a sweep file would be and expanded by lga.sweeps.spec as the workflow
    expands it (checked first, then its points with the values `lga run` would get).
    """
    spec = expand(
        {"scene": "jam", "steps": steps, "seeds": seeds, "precision_bits": bits,
         "set": dict(over or {}), "axes": {"density": [float(rho) for rho in grid]}},
        read_schema(SWEEP_SCHEMA), name="pareto",
    )  # fmt: skip
    frames = []
    t = time.perf_counter()
    for point in spec.points:
        options = RunOptions(
            steps=spec.steps,
            seeds=list(range(spec.seeds)),
            bits=spec.precision_bits,
            record_every=0,
            quiet_steps=spec.quiet_steps,
            threads=threads,
        )
        res = run_scene(spec.scene, spec.params(point), options)
        s = res.summary()
        frames.append(
            pd.DataFrame(
                {
                    "density": res.params["density"],
                    "seed": s["seed"],
                    "flow_rate": s["flow_rate"],
                    "jammed": s["jammed"],
                }
            )
        )
    return pd.concat(frames, ignore_index=True), time.perf_counter() - t


def evaluate(summary, resamples):
    t = time.perf_counter()
    crit = critical_density(summary, n_resamples=resamples, seed=0)
    peak = peak_flow_density(summary, n_resamples=resamples, seed=0)
    pts = point_stats(summary, n_resamples=min(resamples, 500))
    return crit, peak, pts, time.perf_counter() - t


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default=str(ROOT / "results" / "benchmarks"))
    ap.add_argument("--reference-seeds", type=int, default=100)
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    ref_summary, ref_time = sweep(FINE, args.reference_seeds, 5000)
    ref_crit, ref_peak, ref_pts, _ = evaluate(ref_summary, 1000)
    ref_flow = ref_pts.set_index("density")["flow_mean"]
    print(
        f"reference: rho_c {ref_crit['rho_c']:.4f} [{ref_crit['low']:.4f}, "
        f"{ref_crit['high']:.4f}], peak {ref_peak['rho_peak']:.3f}, {ref_time:.1f} s",
        flush=True,
    )

    coarse5 = np.round(np.arange(0.05, 1.001, 0.05), 2)
    coarse10 = np.round(np.arange(0.1, 1.001, 0.1), 2)
    settings = []
    for seeds in (3, 5, 10, 30):
        for steps in (1000, 2000, 5000):
            settings.append(
                {
                    "seeds": seeds,
                    "steps": steps,
                    "grid": "fine",
                    "bits": 16,
                    "resamples": 1000,
                    "H": 200,
                }
            )
    for grid in ("0.05", "0.1"):
        for seeds in (5, 30):
            settings.append(
                {
                    "seeds": seeds,
                    "steps": 5000,
                    "grid": grid,
                    "bits": 16,
                    "resamples": 1000,
                    "H": 200,
                }
            )
    for bits in (4, 8, 12):
        settings.append(
            {"seeds": 30, "steps": 5000, "grid": "fine", "bits": bits, "resamples": 1000, "H": 200}
        )
    for resamples in (100, 300):
        settings.append(
            {
                "seeds": 30,
                "steps": 5000,
                "grid": "fine",
                "bits": 16,
                "resamples": resamples,
                "H": 200,
            }
        )
    for H in (100, 50):
        settings.append(
            {"seeds": 30, "steps": 5000, "grid": "fine", "bits": 16, "resamples": 1000, "H": H}
        )
    grids = {"fine": FINE, "0.05": coarse5, "0.1": coarse10}
    rows = []
    for st in settings:
        summary, t_sim = sweep(
            grids[st["grid"]], st["seeds"], st["steps"], st["bits"], {"H": st["H"]}
        )
        crit, peak, pts, t_stat = evaluate(summary, st["resamples"])
        flow = pts.set_index("density")["flow_mean"]
        common = flow.index.intersection(ref_flow.index)
        flow_err = float(np.sqrt(np.mean((flow[common] - ref_flow[common]) ** 2)))
        row = {**st, "seconds": t_sim + t_stat, "sim_seconds": t_sim, "stat_seconds": t_stat,
               "rho_c": crit["rho_c"], "rho_c_low": crit["low"], "rho_c_high": crit["high"],
               "rho_c_status": crit["status"], "rho_c_error": abs(crit["rho_c"] - ref_crit["rho_c"]),
               "rho_c_ci_width": crit["high"] - crit["low"], "rho_peak": peak["rho_peak"],
               "rho_peak_error": abs(peak["rho_peak"] - ref_peak["rho_peak"]),
               "flow_rmse": flow_err}  # fmt: skip
        rows.append(row)
        print(
            json.dumps({k: (round(v, 4) if isinstance(v, float) else v) for k, v in row.items()}),
            flush=True,
        )

    entropy_rows = []
    ref_e = None
    for runs in (100, 50, 20, 10):
        for steps in (1000, 600, 300):
            t = time.perf_counter()
            res = run_scene(
                "box",
                {},
                RunOptions(
                    steps=steps, seeds=list(range(runs)), record_every=0, entropy=True, threads=2
                ),
            )
            e = res.entropy()
            dt = time.perf_counter() - t
            plateau = float(e["entropy"][-100:].mean())
            expected = float(e["expected_entropy"][0])
            entropy_rows.append(
                {
                    "runs": runs,
                    "steps": steps,
                    "seconds": dt,
                    "plateau": plateau,
                    "expected": expected,
                    "relative_error": abs(plateau / expected - 1),
                }
            )
            if ref_e is None:
                ref_e = plateau
    result = {"reference": {"seeds": args.reference_seeds, "steps": 5000, "grid": FINE.tolist(),
                            "rho_c": ref_crit, "peak": ref_peak, "seconds": ref_time},
              "jam": rows, "entropy": entropy_rows}  # fmt: skip
    (out / "pareto.json").write_text(json.dumps(result, indent=2, default=float))
    write_markdown(result, out / "pareto.md")
    plot(result, out / "pareto.png")
    return 0


def write_markdown(result, path):
    ref = result["reference"]
    lines = [f"Reference: {ref['seeds']} seeds x {ref['steps']} steps, fine grid: rho_c = "
             f"{ref['rho_c']['rho_c']:.4f} [{ref['rho_c']['low']:.4f}, {ref['rho_c']['high']:.4f}],"
             f" peak-flow density {ref['peak']['rho_peak']:.3f}, {ref['seconds']:.0f} s.", "",
             "| seeds | steps | grid | bits | resamples | H | time (s) | rho_c error | rho_c CI width "
             "| peak error | flow RMSE |", "|---|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in result["jam"]:
        lines.append(
            f"| {r['seeds']} | {r['steps']} | {r['grid']} | {r['bits']} | {r['resamples']}"
            f" | {r['H']} | {r['seconds']:.1f} | {r['rho_c_error']:.4f} | "
            f"{r['rho_c_ci_width']:.4f} | {r['rho_peak_error']:.3f} | {r['flow_rmse']:.4f} |"
        )
    lines += [
        "",
        "| runs | steps | time (s) | entropy plateau | expected | relative error |",
        "|---|---|---|---|---|---|",
    ]
    for r in result["entropy"]:
        lines.append(
            f"| {r['runs']} | {r['steps']} | {r['seconds']:.1f} | {r['plateau']:.1f} | "
            f"{r['expected']:.1f} | {r['relative_error']:.4f} |"
        )
    path.write_text("\n".join(lines) + "\n")


def plot(result, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = pd.DataFrame(result["jam"])
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for ax, col, label in zip(
        axes[:2],
        ("rho_c_error", "flow_rmse"),
        ("|rho_c - reference|", "flow-curve RMSE"),
        strict=True,
    ):
        for grid, grp in rows.groupby("grid"):
            ax.scatter(grp["seconds"], grp[col] + 1e-5, label=f"grid {grid}")
        # Pareto front
        srt = rows.sort_values("seconds")
        best = np.minimum.accumulate(srt[col].to_numpy())
        ax.step(srt["seconds"], best + 1e-5, where="post", color="k", lw=1, label="Pareto front")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("run time (s, 2 threads)")
        ax.set_ylabel(label)
        ax.legend(fontsize=8)
    ent = pd.DataFrame(result["entropy"])
    axes[2].scatter(ent["seconds"], ent["relative_error"] + 1e-6)
    for _, r in ent.iterrows():
        axes[2].annotate(
            f"{r['runs']}x{r['steps']}", (r["seconds"], r["relative_error"] + 1e-6), fontsize=7
        )
    axes[2].set_xscale("log")
    axes[2].set_yscale("log")
    axes[2].set_xlabel("run time (s)")
    axes[2].set_ylabel("entropy plateau relative error")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    sys.exit(main())
