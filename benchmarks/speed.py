"""Speed benchmark: site updates per second (SUPS) of every scene, 1 and 2 threads, the plain
NumPy reference in the same run, and random-bit precision; before and after in one run.

    python benchmarks/speed.py [--out results/benchmarks] [--quick] [--baseline REV]

Writes ``speed.json``, ``speed.md`` and ``speed.png``. Rates are the median and the best of
repeats (the best is the least disturbed run on a shared machine, whose speed varies by up to 2x
from minute to minute); compare ratios within one run. With ``--baseline`` (default: the commit
before the shared-kernel rewrite) the same cases are first measured on a git worktree of that
revision (``--tree``: this script run against another checkout), and the table gives both.
Start-up and compile times: ``benchmarks/startup.py``. Nothing here asserts a speed.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if "--tree" in sys.argv:  # measure another checkout (the baseline) with this script
    ROOT = Path(sys.argv[sys.argv.index("--tree") + 1]).resolve()
sys.path.insert(0, str(ROOT))

from lga import __version__  # noqa: E402
from lga.engine.simulate import Probabilities, simulate  # noqa: E402
from lga.model import scenes  # noqa: E402
from lga.model.geometry import Geometry  # noqa: E402
from tests import reference  # noqa: E402


def machine() -> dict:
    cpu = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba

    return {
        "cpu": cpu or platform.processor(),
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "lga": __version__,
        "platform": platform.platform(),
        "load_average": os.getloadavg(),
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }


BASELINE = "d4ee60e"  # the last commit with one compiled kernel per rule set

CASES = {
    # name: (scene, overrides, steps, replicas, close the outlet); the jam cases at the plain
    # lock with mu 0.02 (friction under load is benchmarks/phases.py's), so every revision since
    # the shared kernel runs the same rules
    "box 100x100 (g=p=0)": ("box", {}, 500, 8, False),
    "hopper 200x50": ("hopper", {"landing": 0.0}, 2000, 8, False),
    "pipe 200x10": ("pipe", {"landing": 0.0}, 5000, 8, False),
    "jam 200x20, all rules, rho=0.2": (
        "jam",
        {"density": 0.2, "landing": 0.0, "mu": 0.02},
        5000,
        8,
        False,
    ),
    "jam 200x20, all rules, closed": (
        "jam",
        {"density": 0.3, "landing": 0.0, "mu": 0.02},
        3000,
        8,
        True,
    ),
    "jam 200x20, all rules + landing, rho=0.2": (
        "jam",
        {"density": 0.2, "landing": 0.3, "mu": 0.02},
        5000,
        8,
        False,
    ),
    "jam 200x20, all rules + landing, closed": (
        "jam",
        {"density": 0.3, "landing": 0.3, "mu": 0.02},
        3000,
        8,
        True,
    ),
    # the discharge silo of Fig. 16 (docs/validation.md), a packing settled to 95 / 50 / 10 %:
    # empty space above the packing and a packing at rest are quiet words (docs/performance.md)
    **{
        f"silo 800x400, settled {round(100 * fill)} %": (
            "hopper",
            {
                "H": 800,
                "W": 400,
                "density": fill,
                "fill_mode": "settled",
                "funnel_slope": 0,
                "neck_length": 1,
                "outlet_width": 10,
                "friction": False,
            },
            200,
            2,
            False,
        )
        for fill in (0.95, 0.5, 0.1)
    },
    "box 2000x2000, g=0.2 p=0.1": (
        "box",
        {"H": 2000, "W": 2000, "g": 0.2, "p": 0.1, "density": 0.3, "fill_h": 1998, "fill_w": 1998},
        100,  # long enough that the per-call set-up (packing 4 M cells) is a small part
        2,
        False,
    ),
    # the same scene on a grid whose state stays in L2: the ratio to 2000 x 2000 is what memory
    # traffic costs the step (docs/performance.md, "Speed, part 3, third round")
    "box 200x200, g=0.2 p=0.1": (
        "box",
        {"H": 200, "W": 200, "g": 0.2, "p": 0.1, "density": 0.3, "fill_h": 198, "fill_w": 198},
        3000,
        2,
        False,
    ),
}


def setup(scene, over, replicas, close):
    """``(prm, geo, cells)`` of a case, or ``None`` when the measured tree lacks a rule the case
    turns on (a rule set to 0 that the tree does not know is left out: it is off there)."""
    try:
        prm = scenes.resolve(scene, over)
    except scenes.ParameterError:
        try:
            prm = scenes.resolve(scene, {key: value for key, value in over.items() if value})
        except scenes.ParameterError:
            return None
    geo = scenes.build(scene, prm)
    if close:
        solid = geo.solid.copy()
        solid[-1] = True
        geo = Geometry(
            solid=solid, fill=geo.fill & ~solid, friction_region=geo.friction_region & ~solid
        )
    rng = np.random.default_rng(0)
    place = scenes.settled_cells if prm.get("fill_mode") == "settled" else scenes.initial_cells
    cells = np.stack([place(geo, prm["density"], rng) for _ in range(replicas)])
    return prm, geo, cells


def probabilities(prm, bits=16):
    """The case's :class:`Probabilities` in the measured tree's own terms, or ``None`` when it
    sets a rule that tree does not have (an older baseline: a0e1ad2 has no landing)."""
    import dataclasses

    values = {"g": prm["g"], "p": prm["p"], "mu": prm["mu"],
              "wall_roughness": prm["wall_roughness"], "bits": bits,
              "landing": prm.get("landing", 0.0)}  # fmt: skip
    known = {f.name for f in dataclasses.fields(Probabilities)}
    if any(value and key not in known for key, value in values.items()):
        return None
    return Probabilities(**{key: value for key, value in values.items() if key in known})


def sups(prm, geo, cells, steps, threads, bits=16, repeats=5):
    probs = probabilities(prm, bits)
    seeds = np.arange(1, len(cells) + 1, dtype=np.uint64)
    simulate(geo, cells, seeds, 2, probs, friction=prm["friction"], threads=threads)  # compile
    rates = []
    for _ in range(repeats):
        t = time.perf_counter()
        out = simulate(
            geo,
            cells,
            seeds,
            steps,
            probs,
            friction=prm["friction"],
            threads=threads,
            record_every=1,
        )
        dt = time.perf_counter() - t
        rates.append(geo.solid.size * int(out.stop_step.sum()) / dt)
    return statistics.median(rates), rates


def reference_sups(prm, geo, cells, steps=20):
    maps = reference.neighbour_maps(geo)
    rng = np.random.default_rng(1)
    c = cells[0].copy()
    locked = np.zeros(geo.shape, bool)
    t = time.perf_counter()
    for _ in range(steps):
        dec = reference.decisions_from_rng(
            rng, geo.shape, prm["g"], prm["p"], prm["mu"], prm["wall_roughness"]
        )
        c, locked, _ = reference.step(
            c, locked, geo, dec, maps, gravity=prm["g"] > 0, friction=prm["friction"]
        )
    return geo.solid.size * steps / (time.perf_counter() - t)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default=str(ROOT / "results" / "benchmarks"))
    ap.add_argument("--quick", action="store_true", help="fewer repeats, skip the large grid")
    ap.add_argument("--baseline", default=BASELINE, help="revision to compare with ('' = none)")
    ap.add_argument("--tree", help="measure this checkout instead (used for the baseline)")
    ap.add_argument("--round", help="run every case once, write rates to this JSON (internal)")
    args = ap.parse_args(argv)
    if args.round:
        Path(args.round).write_text(json.dumps(one_round(args.quick)))
        return 0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    before = None
    if args.baseline and not args.tree:
        before = measure_baseline(args.baseline, args.quick)
    result = measure(args.quick)
    if before is not None:
        result["before"] = before
        result["baseline"] = args.baseline
        result["interleaved"] = interleaved(args.baseline, 3 if args.quick else 5, args.quick)
    (out / "speed.json").write_text(json.dumps(result, indent=2))
    if args.tree:
        return 0
    write_markdown(result, out / "speed.md")
    plot(result, out / "speed.png")
    print((out / "speed.md").read_text())
    return 0


def measure_baseline(rev: str, quick: bool) -> dict:
    """This script's cases on a git worktree of ``rev``, in a subprocess."""
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "baseline"
        subprocess.run(
            ["git", "worktree", "add", "--detach", str(tree), rev],
            cwd=ROOT,
            check=True,
            capture_output=True,
        )
        try:
            cmd = [sys.executable, __file__, "--tree", str(tree), "--out", tmp]
            subprocess.run(cmd + (["--quick"] if quick else []), check=True, cwd=tree)
            return json.loads((Path(tmp) / "speed.json").read_text())
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT)


def one_round(quick: bool) -> dict:
    """Every case once in this process (``--round``): thread CPU time of one run after a
    2-step warm-up, and a digest of the final state and trace (to check that two trees give
    the same result)."""
    import hashlib

    result = {}
    for name, (scene, over, steps, reps, close) in CASES.items():
        if quick and "2000x2000" in name:
            continue
        if "2000x2000" in name:
            reps = 1
        case = setup(scene, over, reps, close)
        probs = None if case is None else probabilities(case[0])
        if probs is None:  # a rule the measured tree does not have
            continue
        prm, geo, cells = case
        seeds = np.arange(1, reps + 1, dtype=np.uint64)
        simulate(geo, cells, seeds, 2, probs, friction=prm["friction"], threads=1)
        t = time.thread_time()
        out = simulate(geo, cells, seeds, steps, probs, friction=prm["friction"], threads=1)
        dt = time.thread_time() - t
        digest = hashlib.sha1(out.final.tobytes() + out.rec_out.tobytes()).hexdigest()
        result[name] = {"rate": geo.solid.size * int(out.stop_step.sum()) / dt, "digest": digest}
    return result


def interleaved(rev: str, rounds: int, quick: bool) -> list[dict]:
    """Before and after, one process per tree and round, the trees alternating.

    Each tree has its own Numba cache (compiled in a first round that is not counted); each
    round is a fresh process that runs every case once and reports thread CPU time, which the
    load of other jobs on a shared machine changes least. Processes, not one process with both
    packages: two copies of the kernel in one process differed by 4-8 % with identical code
    (an A/A run), the second-loaded copy being the slower. Also checks that both
    trees give the same final states and traces.
    """
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) / "baseline"
        subprocess.run(
            ["git", "worktree", "add", "--detach", str(base), rev],
            cwd=ROOT,
            check=True,
            capture_output=True,
        )
        try:
            trees = {"before": base, "after": ROOT}
            rates: dict = {tag: {} for tag in trees}
            digests: dict = {}
            for r in range(rounds + 1):  # round 0 compiles
                for tag, tree in trees.items():
                    f = Path(tmp) / f"{tag}_{r}.json"
                    cmd = [sys.executable, __file__, "--tree", str(tree), "--round", str(f)]
                    env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / f"cache_{tag}"))
                    subprocess.run(
                        cmd + (["--quick"] if quick else []), cwd=tree, env=env, check=True
                    )
                    for case, v in json.loads(f.read_text()).items():
                        digests[tag, case] = v["digest"]
                        if r > 0:
                            rates[tag].setdefault(case, []).append(v["rate"])
            rows = []
            for case in rates["after"]:
                if case not in rates["before"]:  # a rule the baseline does not have
                    continue
                b, a = rates["before"][case], rates["after"][case]
                row = {"case": case, "before": statistics.median(b), "before_best": max(b),
                       "after": statistics.median(a), "after_best": max(a),
                       "identical": digests["before", case] == digests["after", case]}  # fmt: skip
                rows.append(row)
                print(
                    f"interleaved {case}: before {row['before'] / 1e6:.0f}, after "
                    f"{row['after'] / 1e6:.0f} M/s (CPU time), identical {row['identical']}",
                    flush=True,
                )
            return rows
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(base)], cwd=ROOT)


def measure(quick: bool) -> dict:
    repeats = 3 if quick else 7
    # repeats go round-robin over the cases, so a slow spell of the shared machine (they last
    # minutes) does not fall on the repeats of one case only
    todo = {}
    for name, (scene, over, steps, reps, close) in CASES.items():
        if quick and "2000x2000" in name:
            continue
        case = setup(scene, over, reps, close)
        if case is None or probabilities(case[0]) is None:  # a rule the tree does not have
            continue
        prm, geo, cells = case
        for threads in (1, 2):
            sups(prm, geo, cells, 2, threads, repeats=1)  # compile / warm up
        todo[name] = (prm, geo, cells, steps, {1: [], 2: []})
    for _ in range(repeats):
        for prm, geo, cells, steps, rates in todo.values():
            for threads in (1, 2):
                rates[threads] += sups(prm, geo, cells, steps, threads, repeats=1)[1]
    rows = []
    for name, (prm, geo, cells, steps, rates) in todo.items():
        row = {"case": name, "cells": int(geo.solid.size), "steps": steps, "replicas": len(cells)}
        for threads in (1, 2):
            row[f"sups_{threads}t"] = statistics.median(rates[threads])
            row[f"sups_{threads}t_best"] = max(rates[threads])
            row[f"sups_{threads}t_all"] = rates[threads]
        if geo.solid.size <= 20_000:
            row["sups_numpy_reference"] = reference_sups(prm, geo, cells)
            row["speedup_vs_reference"] = row["sups_1t"] / row["sups_numpy_reference"]
        rows.append(row)
        print(
            f"{name}: {row['sups_1t'] / 1e6:.0f} (best {row['sups_1t_best'] / 1e6:.0f}) M/s "
            f"(1 thread), {row['sups_2t'] / 1e6:.0f} M/s (2), reference "
            f"{row.get('sups_numpy_reference', float('nan')) / 1e6:.2f} M/s",
            flush=True,
        )
    # random-bit precision on the jam scene (closed: every rule on all the time)
    prm, geo, cells = setup("jam", {"density": 0.3, "landing": 0.0, "mu": 0.02}, 8, True)
    precision = []
    for bits in (4, 8, 12, 16, 24, 32):
        med, _ = sups(prm, geo, cells, 3000, 1, bits=bits, repeats=repeats)
        probs = Probabilities(prm["g"], prm["p"], prm["mu"], prm["wall_roughness"], bits)
        real = probs.realised()
        err = max(abs(real[k] - prm[k]) for k in ("g", "p", "mu", "wall_roughness"))
        precision.append(
            {"bits": bits, "sups_1t": med, "max_probability_error": err, "realised": real}
        )
        print(
            f"bits={bits}: {med / 1e6:.0f} M/s, max |realised - requested| = {err:.2e}", flush=True
        )
    return {"machine": machine(), "cases": rows, "precision": precision, "tree": str(ROOT)}


def write_markdown(result, path):
    before = {r["case"]: r for r in result.get("before", {}).get("cases", [])}
    lines = ["| case | cells | 1 thread, median (best), M SUPS | 2 threads, median (best) | "
             "before: 1 thread, median (best) | after / before (best, 1 thread) | "
             "NumPy reference | ratio to reference |",
             "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in result["cases"]:
        ref = r.get("sups_numpy_reference")
        b = before.get(r["case"])
        old = (
            f"{b['sups_1t'] / 1e6:.0f} ({b['sups_1t_best'] / 1e6:.0f}) | "
            f"{r['sups_1t_best'] / b['sups_1t_best']:.2f} |"
            if b
            else "- | - |"
        )
        lines.append(
            f"| {r['case']} | {r['cells']} | {r['sups_1t'] / 1e6:.0f} ({r['sups_1t_best'] / 1e6:.0f})"
            f" | {r['sups_2t'] / 1e6:.0f} ({r['sups_2t_best'] / 1e6:.0f}) | {old} "
            + (f"{ref / 1e6:.2f} | {r['speedup_vs_reference']:.0f}x |" if ref else "- | - |")
        )
    lines += ["", "| precision bits | 1 thread (M SUPS) | max probability error |", "|---|---|---|"]
    for p in result["precision"]:
        lines.append(
            f"| {p['bits']} | {p['sups_1t'] / 1e6:.0f} | {p['max_probability_error']:.1e} |"
        )
    if result.get("interleaved"):
        lines += [
            "",
            "Before and after in alternating processes (one per tree and round), thread "
            "CPU time (M SUPS, 1 thread; the comparison the machine's load disturbs least):",
            "",
            "| case | before, median (best) | after, median (best) | after / before "
            "(medians) | same result |",
            "|---|---|---|---|---|",
        ]
        for r in result["interleaved"]:
            lines.append(
                f"| {r['case']} | {r['before'] / 1e6:.0f} ({r['before_best'] / 1e6:.0f}) | "
                f"{r['after'] / 1e6:.0f} ({r['after_best'] / 1e6:.0f}) | "
                f"{r['after'] / r['before']:.2f} | {r['identical']} |"
            )
    m = result["machine"]
    if before:
        lines += ["", f"Before: revision {result['baseline']}, measured in the same run."]
    lines += [
        "",
        f"Machine: {m['cpu']}, {m['cores']} cores, load average {m['load_average']}, "
        f"numba {m['numba']}, {m['date']}.",
    ]
    path.write_text("\n".join(lines) + "\n")


def plot(result, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = result["cases"]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.5), gridspec_kw={"width_ratios": [2, 1]})
    y = np.arange(len(cases))
    ax.barh(y - 0.2, [c["sups_1t"] / 1e6 for c in cases], 0.4, label="1 thread")
    ax.barh(y + 0.2, [c["sups_2t"] / 1e6 for c in cases], 0.4, label="2 threads")
    ax.set_yticks(y, [c["case"] for c in cases])
    ax.set_xlabel("million site updates per second")
    ax.axvline(1000, color="k", ls=":", lw=1, label="target 1 G/s")
    ax.legend(loc="lower right")
    ax.invert_yaxis()
    p = result["precision"]
    bx.plot([q["max_probability_error"] for q in p], [q["sups_1t"] / 1e6 for q in p], "o-")
    for q in p:
        bx.annotate(f"{q['bits']} bits", (q["max_probability_error"], q["sups_1t"] / 1e6))
    bx.set_xscale("log")
    bx.set_xlabel("max |realised - requested probability|")
    bx.set_ylabel("M SUPS (jam, closed, 1 thread)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    sys.exit(main())
