"""Where the time of a jam step goes: local rules, friction, landing, streaming, bookkeeping.

    python benchmarks/phases.py [--out results/benchmarks] [--trials 7]

Runs the jam scene (all rules; flowing at rho = 0.2 and with the outlet closed at rho = 0.3, each
with landing off and on; the friction under load against the plain lock at landing 0.3, flowing
and closed at rho = 0.3 and 0.6; and the closed jam with collisions and streaming only, the floor of a
step on that grid) through the kernel itself: ``lga.engine.kernels.run`` given a ``ticks`` array
makes :func:`lga.engine.kernels.step` read the CPU's time-stamp counter around each phase, so the phases
timed are the ones a run executes (one replica at a time, same arguments). Reports the best of
``--trials`` sweeps over 8 replicas, in microseconds per step, assuming the counter ticks at the
nominal clock read from /proc/cpuinfo. Writes ``phases.json`` and ``phases.md``. Nothing is
asserted.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from speed import machine, setup  # noqa: E402

from lga.engine import kernels as K  # noqa: E402
from lga.engine.simulate import Probabilities, rules_for, simulate  # noqa: E402

PHASES = K.PHASES


def nominal_hz() -> float:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("cpu MHz"):
            return float(line.split(":")[1]) * 1e6
    raise RuntimeError("no clock rate in /proc/cpuinfo")


def timed_run(geo, cells, probs, friction, steps, ticks):
    """One kernel run of every replica with phase timing; returns the steps simulated."""
    rules = rules_for(geo, probs, friction)
    n = 0
    for rep in range(len(cells)):
        out = simulate(
            geo,
            cells[rep : rep + 1],
            np.array([rep + 1], np.uint64),
            steps,
            probs,
            friction=friction,
            rules=rules,
            ticks=ticks,
        )
        n += int(out.stop_step[0])
    return n


def measure(name, density, close, steps, trials, landing, rules_off=False, load=False):
    """One case; ``rules_off``: g = p = mu = roughness = 0 and no friction on the same grid and
    state, i.e. collisions and streaming only, the floor of a step on this grid. ``load``: the
    load-dependent lock at the scene's defaults (else ``load_ref = 0``, the plain lock, at the
    same mu)."""
    off = {"g": 0.0, "p": 0.0, "mu": 0.0, "wall_roughness": 0.0} if rules_off else {}
    prm, geo, cells = setup("jam", {"density": density, **off}, 8, close)
    extra = {}
    if load:
        extra = {k: prm[k] for k in ("load_ref", "load_exponent", "load_saturation")}
    probs = Probabilities(
        prm["g"], prm["p"], prm["mu"], prm["wall_roughness"], 16, landing, **extra
    )
    friction = prm["friction"] and not rules_off
    hz = nominal_hz()
    best = None
    timed_run(geo, cells[:1], probs, friction, 2, np.zeros(len(PHASES), np.int64))
    for _ in range(trials):
        ticks = np.zeros(len(PHASES), np.int64)
        n = timed_run(geo, cells, probs, friction, steps, ticks)
        per_step = ticks / n / hz * 1e6
        best = per_step if best is None else np.minimum(best, per_step)
    total = float(best.sum())
    return {"case": name, "us_per_step": dict(zip(PHASES, map(float, best), strict=True)),
            "total_us_per_step": total, "sups": geo.solid.size / total * 1e6}  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default=str(ROOT / "results" / "benchmarks"))
    ap.add_argument("--trials", type=int, default=7)
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows = []
    for landing in (0.0, 0.3, 0.5):  # off, the default, the largest calibrated
        tag = f", landing={landing:g}"
        rows.append(
            measure("jam 200x20, all rules, rho=0.2" + tag, 0.2, False, 5000, args.trials, landing)
        )
        rows.append(
            measure("jam 200x20, all rules, closed" + tag, 0.3, True, 3000, args.trials, landing)
        )
    for density, close, steps in ((0.2, False, 5000), (0.3, True, 3000), (0.6, True, 3000)):
        where = "closed" if close else "rho=0.2"
        for load in (False, True):
            tag = f", {where}" + (f", rho={density:g}" if close else "") + ", landing=0.3, "
            tag += "load (defaults)" if load else "no load (load_ref=0)"
            rows.append(
                measure(
                    "jam 200x20, all rules" + tag,
                    density,
                    close,
                    steps,
                    args.trials,
                    0.3,
                    load=load,
                )
            )
    rows.append(
        measure(
            "jam 200x20, closed, collisions and streaming only (floor)",
            0.3,
            True,
            3000,
            args.trials,
            0.0,
            rules_off=True,
        )
    )
    result = {"machine": machine(), "cases": rows, "seconds": time.perf_counter() - t0}
    (out / "phases.json").write_text(json.dumps(result, indent=2))
    lines = ["| case | " + " | ".join(PHASES) + " | total (us/step) | M SUPS |",
             "|---" * (len(PHASES) + 3) + "|"]  # fmt: skip
    for r in rows:
        ph = " | ".join(f"{r['us_per_step'][p]:.2f}" for p in PHASES)
        lines.append(
            f"| {r['case']} | {ph} | {r['total_us_per_step']:.2f} | {r['sups'] / 1e6:.0f} |"
        )
    lines += ["", f"Best of {args.trials} trials (8 replicas each); {result['machine']['date']}."]
    (out / "phases.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
