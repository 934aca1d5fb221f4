"""Start-up benchmark: cold compile per scene, the first `lga run jam`, import time, test suite.

    python benchmarks/startup.py [--out results/benchmarks] [--baseline REV] [--no-suite]

Measures the working tree ("after") and, with ``--baseline`` (default: the commit before the
shared-kernel rewrite), a git worktree of that revision ("before"), in the same run:

- cold compile per scene: a fresh ``NUMBA_CACHE_DIR``, one process per scene, the time of its
  first ``run_scene`` (10 steps; compiling, or loading, the kernel it needs);
- the first ``lga run jam --steps 10`` process with a cold and with a warm cache, and the split
  of a warm process into import, first kernel call (loading the cached kernel) and the rest;
- import time of ``lga.sim`` and of ``lga.cli`` (fresh processes);
- the fast test suite ``python -m pytest -q`` from a cold cache.

Every time is given as wall time and as CPU time (user + system of the child processes): the
machine is shared, and the CPU time is what another job's load changes least. Writes
``startup.json`` and ``startup.md``. Nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from speed import machine  # noqa: E402

BASELINE = "d4ee60e"  # the last commit with one compiled kernel per rule set
SCENES = ("box", "hopper", "pipe", "jam")

FIRST_RUN = """
import sys, time
t0 = time.perf_counter(); c0 = time.process_time()
from lga.sim import RunOptions, run_scene
t1 = time.perf_counter(); c1 = time.process_time()
run_scene(sys.argv[1], {}, RunOptions(steps=10, seeds=[0]))
t2 = time.perf_counter(); c2 = time.process_time()
run_scene(sys.argv[1], {}, RunOptions(steps=10, seeds=[1]))
t3 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2, c1 - c0, c2 - c1)
"""


def timed(cmd, cwd, env) -> dict:
    """Wall and CPU time (children's user + system) of one command; its stdout."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    res = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall": wall, "cpu": cpu, "rc": res.returncode, "stdout": res.stdout,
            "stderr": res.stderr[-2000:]}  # fmt: skip


def measure(tree: Path, suite: bool) -> dict:
    out: dict = {"tree": str(tree)}
    with tempfile.TemporaryDirectory() as tmp:

        def env(name):
            return dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / name))

        py = sys.executable
        out["compile"] = {}
        for scene in SCENES:
            r = timed([py, "-c", FIRST_RUN, scene], tree, env(f"scene_{scene}"))
            imp, first, second, cimp, cfirst = map(float, r["stdout"].split())
            out["compile"][scene] = {"first_run": first, "first_run_cpu": cfirst,
                                     "second_run": second, "import": imp}  # fmt: skip
            print(
                f"  {tree.name}: cold first run of {scene}: {first:.1f} s (CPU {cfirst:.1f} s)",
                flush=True,
            )
        cmd = [py, "-m", "lga", "run", "jam", "--steps", "10", "--seeds", "0"]
        cold = timed(cmd, tree, env("jam"))
        warm = [timed(cmd, tree, env("jam")) for _ in range(3)]
        warm_split = timed([py, "-c", FIRST_RUN, "jam"], tree, env("jam"))
        imp, first, second, _, _ = map(float, warm_split["stdout"].split())
        out["lga_run_jam"] = {
            "cold": {"wall": cold["wall"], "cpu": cold["cpu"], "rc": cold["rc"]},
            "warm": {"wall": min(w["wall"] for w in warm), "cpu": min(w["cpu"] for w in warm)},
            "warm_split": {"import lga.sim": imp, "first call (load cached kernel)": first,
                           "second call": second},
        }  # fmt: skip
        print(
            f"  {tree.name}: lga run jam cold {cold['wall']:.1f} s, warm "
            f"{out['lga_run_jam']['warm']['wall']:.2f} s",
            flush=True,
        )
        out["import"] = {}
        for mod in ("lga.sim", "lga.cli"):
            r = [timed([py, "-c", f"import {mod}"], tree, env("jam")) for _ in range(3)]
            out["import"][mod] = min(x["wall"] for x in r)
        if suite:
            r = timed([py, "-m", "pytest", "-q", "-p", "no:cacheprovider"], tree, env("suite"))
            tail = r["stdout"].strip().splitlines()[-1:] or [""]
            out["suite"] = {"wall": r["wall"], "cpu": r["cpu"], "rc": r["rc"], "summary": tail[0]}
            print(
                f"  {tree.name}: fast suite {r['wall']:.0f} s (CPU {r['cpu']:.0f} s): {tail[0]}",
                flush=True,
            )
    return out


def write_markdown(result: dict, path: Path) -> None:
    runs = result["runs"]
    names = list(runs)
    head = "| measure | " + " | ".join(f"{n}: wall (CPU), s" for n in names) + " |"
    lines = [head, "|---" * (len(names) + 1) + "|"]

    def row(label, get):
        cells = []
        for n in names:
            try:
                wall, cpu = get(runs[n])
                cells.append(f"{wall:.1f}" + (f" ({cpu:.1f})" if cpu is not None else ""))
            except KeyError:
                cells.append("-")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")

    for scene in SCENES:
        row(
            f"cold first run, {scene} (compile)",
            lambda r, s=scene: (r["compile"][s]["first_run"], r["compile"][s]["first_run_cpu"]),
        )
    row(
        "`lga run jam`, cold cache",
        lambda r: (r["lga_run_jam"]["cold"]["wall"], r["lga_run_jam"]["cold"]["cpu"]),
    )
    row(
        "`lga run jam`, warm cache",
        lambda r: (r["lga_run_jam"]["warm"]["wall"], r["lga_run_jam"]["warm"]["cpu"]),
    )
    for k in ("import lga.sim", "first call (load cached kernel)", "second call"):
        row(f"warm process: {k}", lambda r, k=k: (r["lga_run_jam"]["warm_split"][k], None))
    for mod in ("lga.sim", "lga.cli"):
        row(f"import {mod}", lambda r, m=mod: (r["import"][m], None))
    row("fast test suite, cold cache", lambda r: (r["suite"]["wall"], r["suite"]["cpu"]))
    for n in names:
        if "suite" in runs[n]:
            lines.append(f"\n{n}: suite `{runs[n]['suite']['summary']}`")
    m = result["machine"]
    lines += [
        "",
        f"Machine: {m['cpu']}, {m['cores']} cores, load average {m['load_average']}, "
        f"numba {m['numba']}, {m['date']}.",
    ]
    path.write_text("\n".join(lines) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default=str(ROOT / "results" / "benchmarks"))
    ap.add_argument("--baseline", default=BASELINE, help="revision to compare with ('' = none)")
    ap.add_argument("--no-suite", action="store_true", help="skip the fast test suite")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    runs = {}
    tmp = None
    try:
        if args.baseline:
            tmp = Path(tempfile.mkdtemp()) / "baseline"
            subprocess.run(
                ["git", "worktree", "add", "--detach", str(tmp), args.baseline],
                cwd=ROOT,
                check=True,
                capture_output=True,
            )
            runs[f"before ({args.baseline})"] = measure(tmp, not args.no_suite)
        runs["after (working tree)"] = measure(ROOT, not args.no_suite)
    finally:
        if tmp is not None:
            subprocess.run(["git", "worktree", "remove", "--force", str(tmp)], cwd=ROOT)
            shutil.rmtree(tmp.parent, ignore_errors=True)
    result = {"machine": machine(), "runs": runs}
    (out / "startup.json").write_text(json.dumps(result, indent=2))
    write_markdown(result, out / "startup.md")
    print((out / "startup.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
