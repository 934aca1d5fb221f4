"""End-to-end wall time of the workflow at paper scale, cold and warm Numba cache.

    python benchmarks/endtoend.py [--target paper|all] [--configfile config/config.yaml]
                                  [--sweeps-of REV] [--out results/benchmarks]

``--target paper`` (the default) makes the paper's figures (Figs. 6-13 and the animations),
``all`` every figure (Figs. 6-24: the paper's and the studies beyond it, whose sweeps are most
of the work). ``--sweeps-of REV`` keeps only the sweep files that commit REV had (``git
ls-tree``), in their current form: an earlier set of sweeps with the current code (e.g.
``--target all --sweeps-of 4e137e9``: the sweeps of Figs. 6-19;
docs/history/performance-rounds.md).

Copies the workflow into a temporary folder (so results/ is not touched), runs
``snakemake -j2`` there with an empty Numba cache (cold: every kernel compiles), deletes the
results and runs it again with the cache kept (warm). Writes ``endtoend.json`` and
``endtoend.md`` with the times, the work done (sweep points = simulation jobs, runs, simulated
steps: the config's sweeps expanded by lga.sweeps.spec, as the workflow expands them), the number of
Parquet files written and the machine's load, and where the warm run's time goes: per kind of
job (simulation, aggregate tables, figures, animations) the number of jobs and their summed wall
time (from Snakemake's metadata: each job's start and the time its last output was written), and
of the simulation jobs' time the part spent simulating (the "N runs in X s" lines of their logs);
the rest of a simulation job is its start-up (Python, imports, loading the kernel from the cache)
and writing.
"""

from __future__ import annotations

import argparse
import base64
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run(folder: Path, cache: Path, configfile: str, target: str) -> tuple[float, str]:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    t = time.perf_counter()
    proc = subprocess.run(
        # the target first: --quiet takes any number of words
        [sys.executable, "-m", "snakemake", target, "-j2", "--configfile", configfile,
         "--quiet", "all"],
        cwd=folder, env=env, capture_output=True, text=True, check=False,
    )  # fmt: skip
    dt = time.perf_counter() - t
    if proc.returncode != 0:
        sys.stderr.write(proc.stdout[-3000:] + proc.stderr[-3000:])
        raise SystemExit(f"snakemake failed in {folder}")
    return dt, proc.stdout + proc.stderr


def kind(rule: str) -> str:
    if rule.startswith("simulate"):
        return "simulation"
    if rule.startswith("fig") or rule.startswith("clog_fig") or rule.startswith("snapshot"):
        return "figure"
    return "animation" if rule.startswith("animation") else "table"


def job_times(folder: Path) -> dict:
    """Jobs and summed wall seconds per kind of job of the last run in ``folder``, and the
    seconds the simulation jobs spent simulating (their logs' "runs in X s" lines)."""
    jobs: dict[int, dict] = {}
    for record in (folder / ".snakemake" / "metadata").iterdir():
        try:
            meta = json.loads(record.read_text())
            base64.b64decode(record.name, validate=True)
        except ValueError:
            continue
        job = jobs.setdefault(
            meta["job_hash"],
            {"rule": meta["rule"], "start": meta["starttime"], "end": meta["endtime"]},
        )
        job["end"] = max(job["end"], meta["endtime"])
    out: dict = {}
    rules: dict = {}
    for job in jobs.values():
        row = out.setdefault(kind(job["rule"]), {"jobs": 0, "seconds": 0.0})
        row["jobs"] += 1
        row["seconds"] += job["end"] - job["start"]
        rules.setdefault(job["rule"], []).append(round(job["end"] - job["start"], 2))
    simulating = 0.0
    for log in (folder / "results" / "logs" / "simulate").rglob("*.log"):
        simulating += sum(float(t) for t in re.findall(r"runs in ([0-9.]+) s", log.read_text()))
    out.setdefault("simulation", {"jobs": 0, "seconds": 0.0})["simulating_seconds"] = simulating
    out["per_rule"] = dict(sorted(rules.items()))
    return out


def workload(configfile: str, root: Path = ROOT) -> dict:
    """Sweeps, simulation jobs (sweep points), runs and simulated steps under ``configfile``
    in the workflow copy ``root``: its config/config.yaml updated by it as Snakemake does,
    sweeps and overrides by lga.sweeps.spec. Every sweep counts (target ``all``)."""
    from snakemake.utils import update_config

    from lga.sweeps.jobs import chunks
    from lga.sweeps.spec import load_sweeps, read_schema, read_yaml

    config = read_yaml(root / "config" / "config.yaml")
    update_config(config, read_yaml(root / configfile))  # an absolute path stays as it is
    schema = read_schema(root / "workflow" / "schemas" / "sweep.schema.yaml")
    sweeps = load_sweeps(root / config["sweeps_dir"], schema, config.get("sweep_overrides"))
    return {
        "sweeps": len(sweeps),
        "points": sum(len(sw.points) for sw in sweeps.values()),
        "simulation_jobs": sum(len(chunks(sw)) for sw in sweeps.values()),
        "runs": sum(len(sw.points) * sw.seeds for sw in sweeps.values()),
        "run_steps": sum(len(sw.points) * sw.seeds * sw.steps for sw in sweeps.values()),
    }


def keep_sweeps_of(rev: str, folder: Path) -> None:
    """Remove from the copy ``folder`` every sweep file that commit ``rev`` did not have."""
    listing = subprocess.run(
        ["git", "ls-tree", "--name-only", rev, "config/sweeps/"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    then = {Path(name).name for name in listing.split()}
    if not then:
        raise SystemExit(f"--sweeps-of {rev}: that commit has no sweep files")
    for path in (folder / "config" / "sweeps").glob("*.yaml"):
        if path.name not in then:
            path.unlink()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--target", default="paper", choices=["paper", "all"])
    ap.add_argument("--configfile", default="config/config.yaml")
    ap.add_argument(
        "--sweeps-of",
        metavar="REV",
        help="keep only the sweep files this commit had (as they are today)",
    )
    ap.add_argument("--out", default=str(ROOT / "results" / "benchmarks"))
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "wf"
        folder.mkdir()
        shutil.copy(ROOT / "Snakefile", folder)
        shutil.copytree(
            ROOT / "workflow", folder / "workflow", ignore=shutil.ignore_patterns("__pycache__")
        )
        shutil.copytree(ROOT / "config", folder / "config")
        if args.sweeps_of:
            keep_sweeps_of(args.sweeps_of, folder)
        work = workload(args.configfile, folder) if args.target == "all" else {}
        cache = Path(tmp) / "numba_cache"
        cold, _ = run(folder, cache, args.configfile, args.target)
        shutil.rmtree(folder / "results")
        shutil.rmtree(folder / ".snakemake", ignore_errors=True)
        warm, log = run(folder, cache, args.configfile, args.target)
        times = job_times(folder)
        n_parquet = sum(1 for _ in (folder / "results").rglob("*.parquet"))
    result = {
        "target": args.target,
        "configfile": args.configfile,
        "sweeps_of": args.sweeps_of,
        "cold_cache_seconds": cold,
        "warm_cache_seconds": warm,
        **work,
        "parquet_files": n_parquet,
        "warm_job_times": times,
        "load_average": os.getloadavg(),
        "cores": os.cpu_count(),
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }
    stem = "endtoend" if args.target == "paper" else f"endtoend_{args.target}"
    if args.sweeps_of:
        stem += f"_sweeps_of_{args.sweeps_of}"
    (out / f"{stem}.json").write_text(json.dumps(result, indent=2))
    parts = ", ".join(
        f"{name} {row['jobs']} jobs {row['seconds']:.0f} s"
        for name, row in sorted(times.items())
        if name != "per_rule"
    )
    per_rule = "\n".join(
        f"| {rule} | {len(t)} | {sum(t):.1f} |" for rule, t in times["per_rule"].items()
    )
    size = (
        (
            f"{work['simulation_jobs']} simulation jobs ({work['points']} sweep points), "
            f"{work['runs']} runs, {work['run_steps']} run steps; "
        )
        if work
        else ""
    )
    sweeps_of = f" with the sweep files of {args.sweeps_of}" if args.sweeps_of else ""
    (out / f"{stem}.md").write_text(
        f"`snakemake -j2 --configfile {args.configfile} {args.target}`{sweeps_of}: cold Numba cache "
        f"{cold:.0f} s, warm cache {warm:.0f} s; {size}"
        f"{n_parquet} Parquet files; warm run, summed job wall times: {parts} (of which "
        f"simulating {times['simulation']['simulating_seconds']:.0f} s); "
        f"load average {result['load_average']} on {result['cores']} cores, {result['date']}.\n"
        f"\nWarm run, per rule:\n\n| rule | jobs | summed wall time (s) |\n|---|---|---|\n"
        f"{per_rule}\n"
    )
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
