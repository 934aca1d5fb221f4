"""Where the time of a jam step goes: local rules, friction, streaming, bookkeeping.

    python benchmarks/phases.py [--out results/benchmarks] [--trials 7]

Runs the jam scene (all rules; flowing at rho = 0.2 and with the outlet closed at rho = 0.3) with
an instrumented copy of the kernel's step loop (one replica at a time, the same phase functions
as ``lga.kernels``) that reads the CPU's time-stamp counter around each phase. Reports the best
of ``--trials`` sweeps over 8 replicas, in microseconds per step, assuming the counter ticks at
the nominal clock read from /proc/cpuinfo. Writes ``phases.json`` and ``phases.md``. Nothing is
asserted.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from speed import machine, setup  # noqa: E402

from lga import kernels as K  # noqa: E402
from lga.engine import Probabilities, _static_arrays, pack_cells, pad_planes  # noqa: E402

PHASES = ("local rules", "friction", "streaming", "bookkeeping")


@intrinsic
def _tsc(typingctx):
    def codegen(context, builder, signature, args):
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.IntType(64), []), "llvm.readcyclecounter"
        )
        return builder.call(fn, [])

    return types.int64(), codegen


@njit
def _run(S0, steps, w, nw, h, t, geo, wp_start, wp, er, ec, k0, k1, out_flag, ticks):
    tg, tp, t3, tmu, trough = t
    wall, opn, region, flags, nbwall, exitm, valid = geo
    size = S0.shape[1]
    rng = np.uint64(7)
    pool = np.zeros(K.RNG_WORDS - 1, np.uint64)
    dec = np.zeros((1, 1, 1, 1), np.uint64)
    buf = np.zeros((2, 7, size), np.uint64)
    buf[0] = S0
    L = np.zeros(size, np.uint64)
    lcol = np.zeros(w + 2, np.uint64)
    yl = np.zeros(size, np.uint64)
    yr = np.zeros(size, np.uint64)
    comp = np.zeros(size, np.uint64)
    scr = np.zeros((4, 7), np.uint64)
    lb0 = max(k0 - 1, 0)
    lb1 = min(k1 + 1, nw)
    cur = 0
    particles = K.count(buf[0], 0, 7, w, nw)
    last = 0
    done = 0
    moving = 0
    for step in range(1, steps + 1):
        S = buf[cur]
        N = buf[1 - cur]
        c0 = _tsc()
        rng = K.local_rules(True, True, True, True, False, S, L, rng, pool, dec, 0, w, nw, 16,
                            tg, tp, t3)  # fmt: skip
        c1 = _tsc()
        rng = K.friction(False, False, False, S, L, lcol, wall, region, rng, pool, dec, 0, h, w,
                         nw, 16, tmu, k0, k1, yl, yr, comp)  # fmt: skip
        c2 = _tsc()
        if out_flag:
            o, rng = K.stream(True, True, True, False, False, False, S, N, L, lcol, nbwall, exitm,
                              flags, opn, wp_start, wp, rng, pool, dec, 0, h, w, nw, 16, trough,
                              scr, lb0, lb1)  # fmt: skip
        else:
            o, rng = K.stream(True, True, False, False, False, False, S, N, L, lcol, nbwall,
                              exitm, flags, opn, wp_start, wp, rng, pool, dec, 0, h, w, nw, 16,
                              trough, scr, lb0, lb1)  # fmt: skip
        c3 = _tsc()
        cur = 1 - cur
        S = N
        particles -= o
        if o > 0:
            last = step
        stop = False
        if out_flag:
            if particles == 0:
                stop = True
            elif step % K.JAM_CHECK_EVERY == 0 and step - last >= K.JAM_CHECK_EVERY:
                stop = K.jam_is_permanent(S, L, wall, er, ec, h, w, nw)
        moving += particles - K.count(S, 0, 1, w, nw)
        c4 = _tsc()
        ticks[0] += c1 - c0
        ticks[1] += c2 - c1
        ticks[2] += c3 - c2
        ticks[3] += c4 - c3
        done = step
        if stop:
            break
    return done, moving


def nominal_hz() -> float:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("cpu MHz"):
            return float(line.split(":")[1]) * 1e6
    raise RuntimeError("no clock rate in /proc/cpuinfo")


def measure(name, density, close, steps, trials):
    prm, geo, cells = setup("jam", {"density": density}, 8, close)
    t = Probabilities(prm["g"], prm["p"], prm["mu"], prm["wall_roughness"], 16).thresholds()
    tt = (t["tg"], t["tp"], t["t3"], t["tmu"], t["trough"])
    geo_planes, wp_start, wp, er, ec, k0, k1 = _static_arrays(geo)
    H, W = geo.shape
    nw = (H + 63) // 64
    out_flag = bool(geo.exit_directions().any())
    args = (W, nw, H, tt, geo_planes, wp_start, wp, er, ec, k0, k1, out_flag)
    _run(pad_planes(pack_cells(cells[0])), 2, *args, np.zeros(4, np.int64))  # compile
    hz = nominal_hz()
    best = None
    for _ in range(trials):
        ticks = np.zeros(4, np.int64)
        n = 0
        for rep in range(len(cells)):
            n += _run(pad_planes(pack_cells(cells[rep])), steps, *args, ticks)[0]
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
    rows = [measure("jam 200x20, all rules, rho=0.2", 0.2, False, 5000, args.trials),
            measure("jam 200x20, all rules, closed", 0.3, True, 3000, args.trials)]  # fmt: skip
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
