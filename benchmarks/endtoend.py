"""End-to-end wall time of the workflow: every figure at paper scale, cold and warm Numba cache.

    python benchmarks/endtoend.py [--configfile config/config.yaml] [--out results/benchmarks]

Copies the workflow into a temporary folder (so results/ is not touched), runs
``snakemake -j2`` there with an empty Numba cache (cold: every kernel compiles), deletes the
results and runs it again with the cache kept (warm). Writes ``endtoend.json`` and
``endtoend.md`` with the times, the work done (sweep points = simulation jobs, runs, simulated
steps: the config's sweeps expanded by lga.sweep, as the workflow expands them), the number of
Parquet files written and the machine's load.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run(folder: Path, cache: Path, configfile: str) -> tuple[float, str]:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    t = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "snakemake", "-j2", "--configfile", configfile, "--quiet", "all"],
        cwd=folder, env=env, capture_output=True, text=True, check=False,
    )  # fmt: skip
    dt = time.perf_counter() - t
    if proc.returncode != 0:
        sys.stderr.write(proc.stdout[-3000:] + proc.stderr[-3000:])
        raise SystemExit(f"snakemake failed in {folder}")
    return dt, proc.stdout + proc.stderr


def workload(configfile: str) -> dict:
    """Sweeps, simulation jobs (sweep points), runs and simulated steps under ``configfile``:
    config/config.yaml updated by it as Snakemake does, sweeps and overrides by lga.sweep."""
    from snakemake.utils import update_config

    from lga.sweep import load_sweeps, read_schema, read_yaml

    config = read_yaml(ROOT / "config" / "config.yaml")
    update_config(config, read_yaml(ROOT / configfile))  # an absolute path stays as it is
    schema = read_schema(ROOT / "workflow" / "schemas" / "sweep.schema.yaml")
    sweeps = load_sweeps(ROOT / config["sweeps_dir"], schema, config.get("sweep_overrides"))
    return {
        "sweeps": len(sweeps),
        "simulation_jobs": sum(len(sw.points) for sw in sweeps.values()),
        "runs": sum(len(sw.points) * sw.seeds for sw in sweeps.values()),
        "run_steps": sum(len(sw.points) * sw.seeds * sw.steps for sw in sweeps.values()),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--configfile", default="config/config.yaml")
    ap.add_argument("--out", default=str(ROOT / "results" / "benchmarks"))
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    work = workload(args.configfile)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "wf"
        folder.mkdir()
        shutil.copy(ROOT / "Snakefile", folder)
        shutil.copytree(ROOT / "workflow", folder / "workflow",
                        ignore=shutil.ignore_patterns("__pycache__"))  # fmt: skip
        shutil.copytree(ROOT / "config", folder / "config")
        cache = Path(tmp) / "numba_cache"
        cold, _ = run(folder, cache, args.configfile)
        shutil.rmtree(folder / "results")
        shutil.rmtree(folder / ".snakemake", ignore_errors=True)
        warm, log = run(folder, cache, args.configfile)
        n_parquet = sum(1 for _ in (folder / "results").rglob("*.parquet"))
    result = {
        "configfile": args.configfile,
        "cold_cache_seconds": cold,
        "warm_cache_seconds": warm,
        **work,
        "parquet_files": n_parquet,
        "load_average": os.getloadavg(),
        "cores": os.cpu_count(),
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }
    (out / "endtoend.json").write_text(json.dumps(result, indent=2))
    (out / "endtoend.md").write_text(
        f"`snakemake -j2 --configfile {args.configfile}` (every figure): cold Numba cache "
        f"{cold:.0f} s, warm cache {warm:.0f} s; {work['simulation_jobs']} simulation jobs, "
        f"{work['runs']} runs, {work['run_steps']} run steps; {n_parquet} Parquet files; "
        f"load average {result['load_average']} on {result['cores']} cores, {result['date']}.\n"
    )
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
