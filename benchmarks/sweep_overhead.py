"""Overhead per sweep point of the workflow: large jam sweeps through ``snakemake -j2``.

    python benchmarks/sweep_overhead.py [--sweeps jam400,jam12000] [--per-job auto]
                                        [--out results/benchmarks]
    python benchmarks/sweep_overhead.py --dry-run-only --sweeps jam400,jam12000,jam100000 \
                                        [--before DIR] [--repeats 1]

For each sweep (``jam400``: density 20 x g 5 x p 4, 1 seed x 300 steps; ``jam12000``: density 40
x g 10 x p 10 x outlet_width 3, 4 seeds x 1000 steps; ``jam3000``: the same with g 5 x p 5, a
quarter of it) the script writes the sweep file into a temporary copy of the workflow (figures
and animations off) and measures there

* the DAG: wall time and peak memory (max RSS) of ``snakemake -n`` (parsing, expanding the
  sweep, building the DAG);
* the simulations: wall time of ``snakemake -j2 --omit-from aggregate`` (every point's
  files, no aggregate tables), with the number of jobs it ran;
* the aggregate tables: ``snakemake -j2`` afterwards (summary, stats, critical density);
* the pure simulation: every point through ``lga.sim.run_scene`` in this process, one after
  the other on one core, without writing files (the kernel loaded once before the clock starts).

``--per-job`` sets the sweep key ``points_per_job`` (``auto``, or 1 for one job per point).
Writes ``sweep_overhead.json`` and ``sweep_overhead.md`` to ``--out``.

``--chunk-cost N`` runs the first N points of ``jam400`` in this process, alternately as a chunk
job without manifests runs them (``lga batch``'s loop) and as one with manifests
(``lga.sweeps.batch.run_chunk``: the same files plus a record per point and the manifest), twice
each, and writes the seconds per point to ``sweep_chunk_cost.json`` and ``.md``.

``--dry-run-only`` measures only the DAG (``snakemake -n``: wall time, peak memory, jobs), of
this tree's workflow and package and, with ``--before DIR`` (a checkout of another commit,
e.g. ``git archive 7712661 | tar -x -C DIR``), of DIR's, alternating before and after
``--repeats`` times per sweep in the same run; ``jam100000`` is one density axis of 100,000
values (1 seed x 300 steps). Writes ``sweep_dag.json`` and ``sweep_dag.md``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]

JAM = {"H": 200, "W": 20, "mu": 0.02, "wall_roughness": 0.5, "friction": True,
       "friction_region": "narrow", "neck_length": 4, "funnel_slope": 1}  # fmt: skip


def grid(n, low, high, digits=4):
    return [round(low + (high - low) * k / (n - 1), digits) for k in range(n)]


SWEEPS = {
    "jam400": {
        "scene": "jam", "steps": 300, "seeds": 1, "set": {**JAM, "outlet_width": 6},
        "axes": {"density": grid(20, 0.05, 1.0), "g": grid(5, 0.1, 0.3), "p": grid(4, 0.05, 0.2)},
    },
    "jam3000": {
        "scene": "jam", "steps": 1000, "seeds": 4, "set": JAM,
        "axes": {"density": grid(40, 0.025, 1.0), "g": grid(5, 0.1, 0.3),
                 "p": grid(5, 0.05, 0.25), "outlet_width": [4, 6, 8]},
    },
    "jam12000": {
        "scene": "jam", "steps": 1000, "seeds": 4, "set": JAM,
        "axes": {"density": grid(40, 0.025, 1.0), "g": grid(10, 0.1, 0.3),
                 "p": grid(10, 0.05, 0.25), "outlet_width": [4, 6, 8]},
    },
    "jam100000": {
        "scene": "jam", "steps": 300, "seeds": 1, "set": {**JAM, "outlet_width": 6},
        "axes": {"density": grid(100_000, 0.05, 1.0, digits=7)},
    },
}  # fmt: skip

MEASURE = (
    "import resource, subprocess, sys, time; t = time.perf_counter(); "
    "r = subprocess.run(sys.argv[1:], capture_output=True, text=True); "
    "jobs = [l.split()[-1] for l in r.stdout.splitlines() if l.startswith('total')] or ['-1']; "
    "print(time.perf_counter() - t, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, "
    "jobs[-1], r.returncode); "
    "sys.stderr.write(r.stdout[-4000:] + r.stderr[-4000:] if r.returncode else '')"
)


LAST_JOBS = [-1]  # jobs of the last run, from its job counts ("total N"), -1 if not printed


def snakemake(folder: Path, *args: str, code: Path | None = None) -> tuple[float, float]:
    """Wall seconds and peak memory (MB) of one snakemake run in ``folder`` (with the package
    of the tree ``code`` first on the path, if given)."""
    # the kernel's usual cache (lga/engine/kernels/__pycache__), warm after the first run
    env = dict(os.environ)
    if code is not None:
        env["PYTHONPATH"] = str(code)
    cmd = [sys.executable, "-m", "snakemake", "--workflow-profile", "none", *args]
    proc = subprocess.run([sys.executable, "-c", MEASURE, *cmd], cwd=folder, env=env,
                          capture_output=True, text=True, check=False)  # fmt: skip
    wall, rss, jobs, code = proc.stdout.split()[-4:]
    if int(code) != 0:
        sys.stderr.write(proc.stderr)
        raise SystemExit(f"snakemake {' '.join(args)} failed in {folder}")
    LAST_JOBS[0] = int(jobs)
    return float(wall), int(rss) / 1024


def make_workflow(folder: Path, name: str, sweep: dict, code: Path = ROOT) -> None:
    shutil.copy(code / "Snakefile", folder)
    shutil.copytree(
        code / "workflow", folder / "workflow", ignore=shutil.ignore_patterns("__pycache__")
    )
    (folder / "sweeps").mkdir()
    (folder / "sweeps" / f"{name}.yaml").write_text(yaml.safe_dump(sweep))
    defaults = yaml.safe_load((code / "config" / "config.yaml").read_text())
    config = {
        "sweeps_dir": "sweeps",
        "figures": {fig: None for fig in defaults["figures"]},
        "animations": {name: None for name in defaults["animations"]},
    }
    (folder / "config").mkdir()
    (folder / "config" / "config.yaml").write_text(yaml.safe_dump(config))


def pure_simulation(sweep: dict) -> float:
    """Seconds to run every point of ``sweep`` with lga.sim.run_scene in this process."""
    from lga.options import RunOptions
    from lga.sim import run_scene
    from lga.sweeps.points import expand_points, format_value

    fixed = {key: format_value(value) for key, value in sweep["set"].items()}
    points = list(expand_points(sweep["axes"]).values())
    seeds = list(range(sweep["seeds"]))
    run_scene(sweep["scene"], {**fixed, **points[0]}, RunOptions(10, seeds, record_every=0))
    t = time.perf_counter()
    for values in points:
        opts = RunOptions(sweep["steps"], seeds, record_every=0)
        run_scene(sweep["scene"], {**fixed, **values}, opts)
    return time.perf_counter() - t


def measure(name: str, per_job, tmp: Path) -> dict:
    sweep = {**SWEEPS[name], "outputs": ["summary"], "points_per_job": per_job}
    folder = tmp / name
    folder.mkdir()
    make_workflow(folder, name, sweep)
    from lga.sweeps.jobs import points_per_job
    from lga.sweeps.spec import load_sweeps, read_schema

    expanded = load_sweeps(
        folder / "sweeps", read_schema(ROOT / "workflow" / "schemas" / "sweep.schema.yaml")
    )[name]
    n = len(expanded.points)
    size = points_per_job(expanded)
    dag, dag_mb = snakemake(folder, "-n", "--quiet", "--cores", "2")
    sims, _ = snakemake(folder, "-j2", "--quiet", "--omit-from", "aggregate")
    done = list((folder / "results" / "sweeps" / name).glob("*/summary.parquet"))
    assert len(done) == n, f"{len(done)} of {n} points written"
    aggregate, _ = snakemake(folder, "-j2", "--quiet")
    pure = pure_simulation(sweep)
    return {
        "sweep": name,
        "points": n,
        "seeds": sweep["seeds"],
        "steps": sweep["steps"],
        "points_per_job": per_job,
        "points_per_job_resolved": size,
        "simulation_jobs": -(-n // size),
        "dag_seconds": dag,
        "dag_peak_mb": dag_mb,
        "simulate_seconds": sims,
        "aggregate_seconds": aggregate,
        "pure_simulation_seconds": pure,
        "ratio_to_pure_plus_dag": sims / (pure + dag),
    }


def dry_runs(names: list[str], before: Path | None, repeats: int, tmp: Path) -> list[dict]:
    """DAG wall time and peak memory of each sweep, after (this tree) and before (``before``),
    alternating, ``repeats`` times each."""
    trees = [("after", ROOT)] + ([("before", before)] if before is not None else [])
    rows = []
    for name in names:
        sweep = {**SWEEPS[name], "outputs": ["summary"], "points_per_job": "auto"}
        n = math.prod(len(v) for v in sweep["axes"].values())
        folders = {}
        for label, code in trees:
            folders[label] = tmp / f"{name}_{label}"
            folders[label].mkdir()
            make_workflow(folders[label], name, sweep, code)
        for rep in range(repeats):
            for label, code in trees if rep % 2 == 0 else trees[::-1]:
                args = ("-n", "--quiet", "rules", "--cores", "2")
                wall, mb = snakemake(folders[label], *args, code=code)
                row = {"sweep": name, "points": n, "code": label, "repeat": rep,
                       "jobs": LAST_JOBS[0], "dag_seconds": wall, "dag_peak_mb": mb,
                       "load_average": os.getloadavg()[0]}  # fmt: skip
                rows.append(row)
                print(json.dumps(row), flush=True)
    return rows


def write_dry_runs(rows: list[dict], out: Path, before: Path | None) -> None:
    result = {"rows": rows, "before": str(before) if before else None, "cores": os.cpu_count(),
              "date": time.strftime("%Y-%m-%d %H:%M:%S")}  # fmt: skip
    (out / "sweep_dag.json").write_text(json.dumps(result, indent=2))
    lines = [
        "| sweep | points | code | jobs | `snakemake -n` wall (s) | peak (MB) | load average |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['sweep']} | {r['points']:,} | {r['code']} | {r.get('jobs', '')} | "
            f"{r['dag_seconds']:.1f} | {r['dag_peak_mb']:.0f} | {r['load_average']:.1f} |"
        )
    lines.append(f"\nBefore: {result['before']}; {result['cores']} cores, {result['date']}.")
    (out / "sweep_dag.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def chunk_cost(n: int, out: Path, tmp: Path) -> None:
    """Seconds per point of N jam400 points through lga.sweeps.batch.run and lga.sweeps.batch.run_chunk."""
    from lga.sweeps import batch
    from lga.sweeps.points import expand_points, format_value

    sweep = SWEEPS["jam400"]
    fixed = {key: format_value(value) for key, value in sweep["set"].items()}
    points = list(expand_points(sweep["axes"]).items())[:n]
    axes = {"density": sorted({v["density"] for _, v in points}, key=float),
            "g": sorted({v["g"] for _, v in points}, key=float),
            "p": sorted({v["p"] for _, v in points}, key=float)}  # fmt: skip
    points = list(expand_points(axes).items())
    sets = [a for k, v in fixed.items() for a in ("--set", f"{k}={v}")]
    steps = str(sweep["steps"])
    from lga.options import RunOptions
    from lga.sim import run_scene

    run_scene(sweep["scene"], {**fixed, **points[0][1]}, RunOptions(10, [0], record_every=0))
    rows = []
    for rep in range(2):
        for way in ("files", "manifests") if rep == 0 else ("manifests", "files"):
            root = tmp / f"{way}{rep}"
            t = time.perf_counter()
            if way == "files":
                args = [sweep["scene"], *sets, "--axes", json.dumps(axes), "--outputs",
                        "summary", "--steps", steps, "--root", str(root)]  # fmt: skip
                with open(os.devnull, "w") as sink:
                    stdout, sys.stdout = sys.stdout, sink
                    try:
                        batch.main(args)
                    finally:
                        sys.stdout = stdout
            else:
                with open(os.devnull, "w") as sink:
                    batch.run_chunk(
                        scene=sweep["scene"],
                        fixed=fixed,
                        points=points,
                        outputs=["summary"],
                        seeds=1,
                        steps=sweep["steps"],
                        master_seed=0,
                        precision_bits=16,
                        record_every=1,
                        snapshot_every=100,
                        quiet_steps=500,
                        model="m",
                        root=root,
                        manifest=root / "chunks" / "chunk0.json",
                        out=sink,
                    )
            wall = time.perf_counter() - t
            rows.append(
                {
                    "way": way,
                    "repeat": rep,
                    "points": len(points),
                    "seconds_per_point": wall / len(points),
                    "load_average": os.getloadavg()[0],
                }
            )
            print(json.dumps(rows[-1]), flush=True)
    (out / "sweep_chunk_cost.json").write_text(json.dumps(rows, indent=2))
    lines = [
        "| chunk job | repeat | points | ms per point | load average |",
        "|---|---|---|---|---|",
    ]
    lines += [
        f"| {r['way']} | {r['repeat']} | {r['points']} | {1e3 * r['seconds_per_point']:.1f} "
        f"| {r['load_average']:.1f} |"
        for r in rows
    ]
    (out / "sweep_chunk_cost.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sweeps", default="jam400,jam12000")
    ap.add_argument("--per-job", default="auto", help="points_per_job: auto or a number")
    ap.add_argument("--out", default=str(ROOT / "results" / "benchmarks"))
    ap.add_argument("--dry-run-only", action="store_true", help="measure only the DAG")
    ap.add_argument("--before", help="another tree (workflow and package) to compare with")
    ap.add_argument("--repeats", type=int, default=1, help="dry runs per sweep and tree")
    ap.add_argument("--chunk-cost", type=int, help="points of jam400 run both ways in-process")
    args = ap.parse_args(argv)
    per_job = args.per_job if args.per_job == "auto" else int(args.per_job)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.chunk_cost:
        with tempfile.TemporaryDirectory() as tmp:
            chunk_cost(args.chunk_cost, out, Path(tmp))
        return 0
    if args.dry_run_only:
        before = Path(args.before).resolve() if args.before else None
        with tempfile.TemporaryDirectory() as tmp:
            rows = dry_runs(args.sweeps.split(","), before, args.repeats, Path(tmp))
        write_dry_runs(rows, out, before)
        return 0
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.sweeps.split(","):
            rows.append(measure(name, per_job, Path(tmp)))
            print(json.dumps(rows[-1]), flush=True)
    result = {"rows": rows, "load_average": os.getloadavg(), "cores": os.cpu_count(),
              "date": time.strftime("%Y-%m-%d %H:%M:%S")}  # fmt: skip
    (out / "sweep_overhead.json").write_text(json.dumps(result, indent=2))
    lines = [
        "| sweep | points | jobs | DAG (s, peak MB) | simulations `-j2` (s) | aggregate (s) "
        "| pure simulation, 1 core (s) | simulations / (pure + DAG) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['sweep']} | {r['points']} | {r['simulation_jobs']} "
            f"({r['points_per_job_resolved']} points each) | {r['dag_seconds']:.1f}, "
            f"{r['dag_peak_mb']:.0f} | {r['simulate_seconds']:.1f} | "
            f"{r['aggregate_seconds']:.1f} | {r['pure_simulation_seconds']:.1f} | "
            f"{r['ratio_to_pure_plus_dag']:.2f} |"
        )
    lines.append(
        f"\nLoad average {result['load_average']} on {result['cores']} cores, {result['date']}."
    )
    (out / "sweep_overhead.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
