"""Adaptive sweeps against fixed grids: coverage of the interval, runs and wall time to a target.

    python benchmarks/adaptive.py coverage [--reps 1000] [--out results/benchmarks]
    python benchmarks/adaptive.py efficiency [--targets 0.01 0.005 0.0025] [--out ...]
    python benchmarks/adaptive.py pair --targets 0.005 --seeds 45 [--repeats 3]

``coverage``: the adaptive design (lga.sweeps.adapt.fit.simulate_slice: the workflow's
placement, round sizing, fit and stopping rule) against a synthetic logistic truth at the
twin's measured transition (rho_c = 0.253, w = 0.025), ``--reps`` repetitions for each rule of
``RULES`` (some rules take a share of them; ``--rules`` picks some by index): the default at
+-0.005 and +-0.01, the same without the small-sample factor, the default at the first study's
truth, and the first design (batches of 30). Writes ``adapt_coverage[_RULES].json`` and
``.md``: coverage with its Wilson interval, mean and 90th-percentile runs, rounds and the mean
final half-width.

``pair``: the wall time of the twin and of the hand-refined grid with ``--seeds`` seeds per
density, alternately, ``--repeats`` times each (run it under the machine's benchmark lock).

``efficiency``: on the jam scene of Fig. 13 (config/sweeps/jam_density.yaml), for each target
half-width of the 95 % CI of rho_c, the runs and the ``snakemake -j2`` wall time of

* the adaptive twin (config/sweeps/jam_adapt.yaml with ``halfwidth`` set to the target),
* the hand-refined grid of jam_density.yaml and a uniform 0.01 grid over 0.05-1.0, each with the
  fewest seeds per density (in steps of 5) whose profile-likelihood interval (the same interval
  as the adaptive one) meets the target. That number is found first by running seeds in blocks
  of 5 in this process (an oracle that favours the grids: a real user does not know it), then
  the grid is run through the workflow with that many seeds and timed.

Each workflow run is in a fresh copy of the workflow (``results/`` is not touched), with the
Numba cache shared and warm, and the config's ``bootstrap_resamples: 200``. Writes
``adapt_efficiency.json`` and ``.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from lga.analysis.stats import binomial_ci  # noqa: E402
from lga.sweeps.adapt.fit import profile_ci, simulate_slice  # noqa: E402
from lga.sweeps.design import Design  # noqa: E402

#: the twin's transition: the profile fit of 3200 runs (100 per density) on Fig. 13's grid
TRUTH = (0.253, 0.025)
#: the truth of the first coverage study (the jam scene before the issue-22 friction model)
OLD_TRUTH = (0.24, 0.017)


def machine() -> dict:
    return {"machine": platform.platform(), "cpus": os.cpu_count(), "load": os.getloadavg(),
            "python": platform.python_version()}  # fmt: skip


# ---------------------------------------------------------------------------- coverage
def coverage_rule(label: str, design: Design, reps: int, truth=TRUTH) -> dict:
    t0 = time.perf_counter()
    hits, runs, half, below, rounds = [], [], [], [], []
    for seed in range(reps):
        history, x, _ = simulate_slice(*truth, design, seed=10_000 + seed)
        last = history[-1]
        hits.append(last["low"] <= truth[0] <= last["high"])
        below.append(truth[0] < last["low"])
        runs.append(len(x))
        half.append(last["halfwidth"])
        rounds.append(len(history))
    ci = binomial_ci(int(np.sum(hits)), reps)
    row = {"rule": label, "reps": reps, "rho_c": truth[0], "w": truth[1],
           "coverage": float(np.mean(hits)), "coverage_low": ci.low, "coverage_high": ci.high,
           "truth_below_interval": float(np.mean(below)),
           "mean_runs": float(np.mean(runs)), "median_runs": float(np.median(runs)),
           "p90_runs": float(np.percentile(runs, 90)), "mean_rounds": float(np.mean(rounds)),
           "mean_halfwidth": float(np.mean(half)), "seconds": time.perf_counter() - t0}  # fmt: skip
    print(row, flush=True)
    return row


def resolution_for(resolution: float, halfwidth: float) -> float:
    """``resolution``, or the largest 1, 2 or 5 x 10^k below it that is at most ``halfwidth``
    (a sweep's resolution must be such a number and at most its target)."""
    steps = [m * 10.0**k for k in range(-6, 1) for m in (1, 2, 5)]
    return max(v for v in steps if v <= min(resolution, halfwidth) * (1 + 1e-9))


def twin(halfwidth: float, **changes) -> Design:
    """The design of config/sweeps/jam_adapt.yaml at ``halfwidth`` (``changes``: other fields)."""
    fields = {"seeds": 1, "batch": 30, "resolution": resolution_for(0.005, halfwidth), **changes}
    return Design(
        "density",
        0.05,
        1.0,
        halfwidth,
        0.05,
        fields.pop("seeds"),
        fields.pop("batch"),
        3000,
        **fields,
    )


#: rules of the coverage study: (label, design, truth, share of --reps)
RULES = [
    ("default (+-0.005, twin's truth)", twin(0.005), TRUTH, 1.0),
    ("default (+-0.01, twin's truth)", twin(0.01), TRUTH, 1.0),
    ("plain interval, no small-sample factor (+-0.005)", twin(0.005, small_sample=0.0), TRUTH, 1.0),
    ("plain interval, no small-sample factor (+-0.01)", twin(0.01, small_sample=0.0), TRUTH, 1.0),
    ("default (+-0.005, rho_c 0.24, w 0.017)", twin(0.005), OLD_TRUTH, 0.5),
    (
        "before: batches of 30, level 0.97, met twice, backbone x 3 (+-0.005, twin's truth)",
        twin(
            0.005,
            seeds=3,
            growth=0.0,
            calibration=0.6,
            confirm=2,
            resolution=0.001,
            small_sample=0.0,
        ),
        TRUTH,
        0.1,
    ),
    ("default (+-0.0025, twin's truth)", twin(0.0025), TRUTH, 0.25),
]


def coverage(reps: int, out: Path, only: list[int] | None = None) -> dict:
    from concurrent.futures import ProcessPoolExecutor

    rules = [r for i, r in enumerate(RULES) if only is None or i in only]
    with ProcessPoolExecutor(2) as pool:
        jobs = [
            pool.submit(coverage_rule, label, d, max(1, round(share * reps)), truth)
            for label, d, truth, share in rules
        ]
        rows = [job.result() for job in jobs]
    result = {"rows": rows, **machine()}
    tag = "" if only is None else "_" + "_".join(map(str, only))
    (out / f"adapt_coverage{tag}.json").write_text(json.dumps(result, indent=1))
    lines = [
        "Coverage of the 95 % profile-likelihood interval of the adaptive design "
        "(lga.sweeps.adapt.fit.simulate_slice) against a synthetic logistic truth.",
        "",
        "| rule | truth (rho_c, w) | repetitions | coverage [95 % CI] | truth below / above "
        "| mean runs (90th percentile) | mean rounds | mean half-width |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        above = 1 - r["coverage"] - r["truth_below_interval"]
        lines.append(
            f"| {r['rule']} | {r['rho_c']}, {r['w']} | {r['reps']} | {r['coverage']:.3f} "
            f"[{r['coverage_low']:.3f}, {r['coverage_high']:.3f}] | "
            f"{r['truth_below_interval']:.3f} / {above:.3f} | {r['mean_runs']:.0f} "
            f"({r['p90_runs']:.0f}) | {r['mean_rounds']:.1f} | {r['mean_halfwidth']:.4f} |"
        )
    (out / f"adapt_coverage{tag}.md").write_text("\n".join(lines) + "\n")
    return result


# ---------------------------------------------------------------------------- efficiency
def jam_sweep() -> dict:
    return yaml.safe_load((ROOT / "config" / "sweeps" / "jam_density.yaml").read_text())


def grids() -> dict[str, tuple[list[float], int]]:
    """The fixed grids and the most seeds per density tried for each (the uniform grid's
    search stops at 60 seeds, 5760 runs, to keep the benchmark within minutes)."""
    hand = [float(v) for v in jam_sweep()["axes"]["density"]]
    uniform = [round(0.05 + 0.01 * i, 2) for i in range(96)]
    return {"hand-refined": (hand, 200), "uniform 0.01": (uniform, 60)}


def seeds_needed(values, targets, block=5, k_max=300):
    """Fewest seeds per value (multiples of ``block``) whose profile interval meets each
    target; runs are made here, in blocks, with two worker processes."""
    from concurrent.futures import ProcessPoolExecutor

    sweep = jam_sweep()
    need: dict[float, int] = {}
    xs, ys = [], []
    t0 = time.perf_counter()
    with ProcessPoolExecutor(2) as pool:
        for k in range(block, k_max + 1, block):
            seeds = list(range(k - block, k))
            jobs = [pool.submit(run_point, sweep, v, seeds) for v in values]
            for v, job in zip(values, jobs, strict=True):
                xs += [v] * block
                ys += list(job.result())
            fit = profile_ci(np.array(xs), np.array(ys), 0.05, 1.0, w_min=0.001)
            print(f"  {k} seeds: {len(xs)} runs, half-width {fit['halfwidth']:.4f}", flush=True)
            for t in targets:
                if t not in need and fit["halfwidth"] <= t:
                    need[t] = k
            if len(need) == len(targets):
                break
    return need, time.perf_counter() - t0


def run_point(sweep, density, seeds):
    from lga.options import RunOptions
    from lga.sim import run_scene

    opts = RunOptions(sweep["steps"], seeds, 0, 16, 0, 0, quiet_steps=500, threads=1)
    res = run_scene("jam", {**sweep["set"], "density": density}, opts)
    return [bool(j) for j in res.summary()["jammed"]]


def workflow_run(sweep_name: str, sweep: dict) -> tuple[float, dict]:
    """``snakemake -j2`` of one sweep's critical table in a fresh copy of the workflow."""
    with tempfile.TemporaryDirectory(prefix="lga-adapt-bench-") as tmp:
        folder = Path(tmp)
        shutil.copy(ROOT / "Snakefile", folder / "Snakefile")
        shutil.copytree(
            ROOT / "workflow", folder / "workflow", ignore=shutil.ignore_patterns("__pycache__")
        )
        (folder / "config" / "sweeps").mkdir(parents=True)
        (folder / "config" / "sweeps" / f"{sweep_name}.yaml").write_text(yaml.safe_dump(sweep))
        config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
        config.update(
            figures=dict.fromkeys(config["figures"]),
            animations=dict.fromkeys(config["animations"]),
            bootstrap_resamples=200,
        )
        (folder / "config" / "config.yaml").write_text(yaml.safe_dump(config))
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        target = f"results/sweeps/{sweep_name}/critical.parquet"
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "snakemake", target, "-j2", "--quiet"],
                              cwd=folder, env=env, capture_output=True, text=True)  # fmt: skip
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            sys.stderr.write(proc.stdout[-3000:] + proc.stderr[-3000:])
            raise SystemExit(f"snakemake failed for {sweep_name}")
        import pandas as pd

        crit = pd.read_parquet(folder / target).iloc[0].to_dict()
        summary = pd.read_parquet(folder / f"results/sweeps/{sweep_name}/summary.parquet")
        if "rho_c_halfwidth" not in crit:  # a fixed grid: its profile interval, as above
            fit = profile_ci(
                summary["density"].to_numpy(), summary["jammed"].to_numpy(), 0.05, 1.0, w_min=0.001
            )
            crit.update(
                rho_c_halfwidth=fit["halfwidth"], profile_low=fit["low"], profile_high=fit["high"]
            )
        crit["runs"] = len(summary)
        return wall, {k: (v.item() if hasattr(v, "item") else v) for k, v in crit.items()}


def twin_sweep(target: float) -> dict:
    """config/sweeps/jam_adapt.yaml at another target (``max_runs`` 6000, no comparison), with
    its resolution unless that is coarser than the target: then the largest 1, 2 or 5 x 10^k
    that is not (what a sweep accepts; 0.0025 itself is not such a number)."""
    adapt = yaml.safe_load((ROOT / "config" / "sweeps" / "jam_adapt.yaml").read_text())
    adapt["adapt"].pop("compare", None)
    res = resolution_for(float(adapt["adapt"].get("resolution", 0.001)), target)
    return {**adapt, "adapt": {**adapt["adapt"], "halfwidth": target, "max_runs": 6000,
                               "resolution": res}}  # fmt: skip


def efficiency(targets: list[float], out: Path, grids_from: str | None = None) -> dict:
    """``grids_from``: a previous adapt_efficiency.json whose fixed-grid rows are kept (the
    grids do not depend on the adaptive code); only the adaptive design is run again."""
    rows = []
    for t in targets:
        wall, crit = workflow_run("twin", twin_sweep(t))
        rows.append(
            {
                "design": "adaptive",
                "target": t,
                "runs": crit["runs"],
                "wall": wall,
                "halfwidth": crit["rho_c_halfwidth"],
                "rho_c": crit["rho_c"],
                "rounds": crit["rounds"],
            }
        )
        print(rows[-1], flush=True)
    if grids_from:
        old = json.loads(Path(grids_from).read_text())
        rows += [r for r in old["rows"] if r["design"] != "adaptive"]
    for label, (values, k_max) in grids().items() if not grids_from else ():
        print(label, flush=True)
        need, search = seeds_needed(values, targets, k_max=k_max)
        for t in targets:
            if t not in need:
                rows.append(
                    {
                        "design": label,
                        "target": t,
                        "runs": None,
                        "wall": None,
                        "more_than_runs": k_max * len(values),
                    }
                )
                continue
            sweep = {**jam_sweep(), "seeds": need[t], "axes": {"density": values},
                     "outputs": ["summary"]}  # fmt: skip
            wall, crit = workflow_run("grid", sweep)
            rows.append(
                {
                    "design": label,
                    "target": t,
                    "seeds": need[t],
                    "runs": crit["runs"],
                    "wall": wall,
                    "halfwidth": crit["rho_c_halfwidth"],
                    "rho_c": crit["rho_c"],
                    "search_seconds": search,
                }
            )
            print(rows[-1], flush=True)
    result = {"rows": rows, **machine()}
    (out / "adapt_efficiency.json").write_text(json.dumps(result, indent=1))
    by = {(r["design"], r["target"]): r for r in rows}
    lines = [
        "Runs and `snakemake -j2` wall time to a 95 % CI of rho_c of +-target (jam scene of "
        "Fig. 13, 5000 steps); grids with the fewest seeds per density (steps of 5) that reach "
        "the target.",
        "",
        "| target | adaptive runs (s) | hand-refined runs (s) | uniform 0.01 runs (s) | "
        "runs vs hand / uniform | time vs hand |",
        "|---|---|---|---|---|---|",
    ]
    for t in targets:
        a, h, u = (by.get((d, t), {}) for d in ("adaptive", "hand-refined", "uniform 0.01"))

        def cell(r):
            if r.get("runs"):
                return f"{r['runs']} ({r['wall']:.1f})"
            return f"> {r['more_than_runs']} (not run)" if r.get("more_than_runs") else ""

        u_runs = u.get("runs") or u.get("more_than_runs")
        bound = "" if u.get("runs") else "< "
        ratio = (
            f"{a['runs'] / h['runs']:.2f} / {bound}{a['runs'] / u_runs:.2f}"
            if h.get("runs") and u_runs
            else ""
        )
        time_ratio = f"{a['wall'] / h['wall']:.2f}" if h.get("wall") else ""
        lines.append(f"| {t} | {cell(a)} | {cell(h)} | {cell(u)} | {ratio} | {time_ratio} |")
    (out / "adapt_efficiency.md").write_text("\n".join(lines) + "\n")
    return result


def pair(target: float, seeds: int, repeats: int, out: Path) -> dict:
    """Wall time of the adaptive twin at ``target`` against the hand-refined grid with
    ``seeds`` runs per density (the number the efficiency search found for that target), run
    alternately ``repeats`` times each in this process: the ratio is measured under the same
    load. Writes ``adapt_pair_TARGET.json``."""
    twin = twin_sweep(target)
    hand = [float(v) for v in jam_sweep()["axes"]["density"]]
    grid = {**jam_sweep(), "seeds": seeds, "axes": {"density": hand}, "outputs": ["summary"]}
    rows = []
    for i in range(repeats):
        for label, name, sweep in (("adaptive", "twin", twin), ("hand-refined", "grid", grid)):
            load = os.getloadavg()[0]
            wall, crit = workflow_run(name, sweep)
            rows.append(
                {
                    "design": label,
                    "repeat": i,
                    "wall": wall,
                    "runs": crit["runs"],
                    "halfwidth": crit["rho_c_halfwidth"],
                    "load_before": load,
                }
            )
            print(rows[-1], flush=True)
    walls = {d: [r["wall"] for r in rows if r["design"] == d] for d in ("adaptive", "hand-refined")}
    ratios = [a / h for a, h in zip(walls["adaptive"], walls["hand-refined"], strict=True)]
    result = {"target": target, "seeds": seeds, "rows": rows, "ratios": ratios, **machine()}
    (out / f"adapt_pair_{target}.json").write_text(json.dumps(result, indent=1))
    print(f"adaptive / hand-refined wall time: {', '.join(f'{r:.2f}' for r in ratios)}")
    return result


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["coverage", "efficiency", "pair"])
    ap.add_argument("--reps", type=int, default=1000)
    ap.add_argument("--targets", type=float, nargs="+", default=[0.01, 0.005, 0.0025])
    ap.add_argument("--out", default=str(ROOT / "results" / "benchmarks"))
    ap.add_argument("--grids-from", help="keep the fixed-grid rows of this efficiency JSON")
    ap.add_argument("--rules", type=int, nargs="+", help="coverage: indices into RULES")
    ap.add_argument("--seeds", type=int, default=45, help="pair: the hand grid's seeds")
    ap.add_argument("--repeats", type=int, default=3, help="pair: runs of each design")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.what == "coverage":
        coverage(args.reps, out, args.rules)
    elif args.what == "pair":
        pair(args.targets[0], args.seeds, args.repeats, out)
    else:
        efficiency(args.targets, out, args.grids_from)
    return 0


if __name__ == "__main__":
    sys.exit(main())
