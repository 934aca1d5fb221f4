"""What a row-band layout and counter-based random bits would buy the step (a design probe).

    python probes/layout_probe.py [--out results/benchmarks] [--trials 9]

The kernel stores a plane column by column (``[W + 2, NW + 2]`` padded words; a word is 64 rows
of one column) and deals random bits from per-probability pools of one SplitMix64 stream in
word order (``lga.engine.bitops.take``). The open question of "Speed, part 3" is whether the same
step with the words of a row band side by side (``[NW + 2, W + 2]``), so that a loop over the
columns has unit stride, would let LLVM vectorise the word loop and run the step twice as
fast, and what random bits that allows. Answering it with the real kernel is the rewrite
itself; this probe answers it on the floor of a step (collisions and streaming, as
``benchmarks/phases.py`` defines it: head-on pairs and symmetric triples, a 1/3 and a 1/2
decision) on a periodic grid without walls, in six variants:

- ``columns, pool (today)``: today's layout and random bits (a column's words in turn);
- ``bands, pool``: the row-band layout with the same pools in one loop (band by band: another
  random stream, the same bits per decision);
- ``bands, pool, split loops``: per band, the candidates in one loop, the pools dealt word by
  word in a second (the only serial one: a popcount and a bit deposit per decision), the rule
  applied in a third; the same random stream as ``bands, pool``, bit for bit;
- ``bands, counter, 16 bits``: every decision word from a hash of (seed, step, word, kind,
  round) (the SplitMix64 finaliser of a counter), realised exactly as
  ``lga.engine.bitops.bernoulli`` does but with all 16 rounds (no early exit, no data-dependent
  branch), so that no state passes from word to word;
- ``bands, counter, 8 bits``: the same at 8 bits (a realised 1/3 of 85/256 instead of
  21845/65536: a model change);
- ``bands, no random``: the decisions fixed: the layout alone, a bound for any random bits.

Streaming is the same code in the five row-band variants: per band and plane one loop over
the columns, the two column parities' neighbours selected by a mask. Checked in the same run:
every variant conserves particles, the two layouts move free particles alike, the split loops
give the pools' stream. Reports site updates per second (thread CPU time, best of
``--trials`` taken round robin over the variants, since this machine's speed drifts over
minutes) on a grid that stays in L2 (256 x 200) and one that does not (2048 x 2048), and
whether LLVM emitted vector instructions for each loop. Writes ``layout_probe.json`` and
``layout_probe.md``. Nothing is asserted.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))  # speed.machine: the machine and load of the run

from speed import machine  # noqa: E402

from lga.engine.bitops import ONES, U0, dn, take, threshold, up  # noqa: E402

BITS = 16
TH = threshold(0.5, BITS)
T3 = threshold(1.0 / 3.0, BITS)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_G = np.uint64(0x9E3779B97F4A7C15)


@njit(inline="always")
def _hash(key):
    """The SplitMix64 finaliser of a 64-bit counter: 64 random bits, no state."""
    z = key * _G
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


@njit(inline="always")
def _head_on(n1, n2, n3, n4, n5, n6):
    """Cells holding a head-on pair and nothing else: the candidates of the 1/3 decision."""
    return (
        (n1 & n4 & ~(n2 | n3 | n5 | n6))
        | (n2 & n5 & ~(n1 | n3 | n4 | n6))
        | (n3 & n6 & ~(n1 | n2 | n4 | n5))
    )


@njit(inline="always")
def _collide(n1, n2, n3, n4, n5, n6, hh_w, ax_w):
    """The collision rule of the kernel without dissipation (lga.engine.kernels.local_rules, COLL):
    head-on pairs and symmetric triples alone rotate; ``ax_w`` picks the first of three
    outcomes (1/3), ``hh_w`` the second of the remaining two (1/2)."""
    ho = _head_on(n1, n2, n3, n4, n5, n6)
    tr1 = n1 & n3 & n5 & ~(n2 | n4 | n6)
    tr2 = n2 & n4 & n6 & ~(n1 | n3 | n5)
    tr = tr1 | tr2
    ax1 = ax_w & ho
    rest = ho & ~ax1
    ax2 = rest & hh_w
    ax3 = rest & ~hh_w
    keep = ~(ho | tr)
    m1 = (n1 & keep) | ax1 | (tr & tr2)
    m2 = (n2 & keep) | ax2 | (tr & tr1)
    m3 = (n3 & keep) | ax3 | (tr & tr2)
    m4 = (n4 & keep) | ax1 | (tr & tr1)
    m5 = (n5 & keep) | ax2 | (tr & tr2)
    m6 = (n6 & keep) | ax3 | (tr & tr1)
    return m1, m2, m3, m4, m5, m6


@njit(inline="always")
def _collide_word(S, x, rng, hs, ha, es, ea):
    """Collisions of word ``x`` with the 1/3 and 1/2 decisions dealt from the pools
    ``(es, ea)`` and ``(hs, ha)`` (``lga.engine.bitops.take``: nothing drawn for an empty word)."""
    n1, n2, n3 = S[1, x], S[2, x], S[3, x]
    n4, n5, n6 = S[4, x], S[5, x], S[6, x]
    if (n1 | n2 | n3 | n4 | n5 | n6) == U0:  # an empty word (as the kernel skips them)
        return rng, hs, ha, es, ea
    ho = _head_on(n1, n2, n3, n4, n5, n6)
    ax, rng, es, ea = take(rng, es, ea, T3, BITS, ho)
    hh, rng, hs, ha = take(rng, hs, ha, TH, BITS, ho & ~ax)
    n1, n2, n3, n4, n5, n6 = _collide(n1, n2, n3, n4, n5, n6, hh, ax)
    S[1, x], S[2, x], S[3, x] = n1, n2, n3
    S[4, x], S[5, x], S[6, x] = n4, n5, n6
    return rng, hs, ha, es, ea


# --- layout "columns": P[ch, (c + 1) * npad + k + 1], npad = nw + 2 (today's kernel) ---------


@njit
def _ghosts_columns(P, w, nw):
    npad = nw + 2
    for ch in range(7):
        for c in range(w):  # rows wrap: the guard words above and below each column
            b = (c + 1) * npad
            P[ch, b] = P[ch, b + nw]
            P[ch, b + nw + 1] = P[ch, b + 1]
        for k in range(npad):  # columns wrap (w even: the parity pattern repeats)
            P[ch, k] = P[ch, w * npad + k]
            P[ch, (w + 1) * npad + k] = P[ch, npad + k]


@njit
def run_columns(S, N, w, nw, steps, rng, pool):
    """Collisions (pools) and streaming, column by column, ``steps`` steps; returns the state."""
    npad = nw + 2
    hs, ha, es, ea = pool[0], pool[1], pool[2], pool[3]
    for _ in range(steps):
        for c in range(w):
            for k in range(nw):
                x = (c + 1) * npad + k + 1
                rng, hs, ha, es, ea = _collide_word(S, x, rng, hs, ha, es, ea)
        _ghosts_columns(S, w, nw)
        for c in range(w):
            even = (c & 1) == 0
            for k in range(nw):
                x = (c + 1) * npad + k + 1
                xl = x - npad
                xr = x + npad
                N[0, x] = S[0, x]
                N[1, x] = up(S[1, x], S[1, x + 1])
                N[4, x] = dn(S[4, x], S[4, x - 1])
                if even:
                    N[2, x] = S[2, xl]
                    N[3, x] = dn(S[3, xl], S[3, xl - 1])
                    N[5, x] = dn(S[5, xr], S[5, xr - 1])
                    N[6, x] = S[6, xr]
                else:
                    N[2, x] = up(S[2, xl], S[2, xl + 1])
                    N[3, x] = S[3, xl]
                    N[5, x] = S[5, xr]
                    N[6, x] = up(S[6, xr], S[6, xr + 1])
        S, N = N, S
    pool[0], pool[1], pool[2], pool[3] = hs, ha, es, ea
    return S, rng


# --- layout "bands": P[ch, (k + 1) * wpad + c + 1], wpad = w + 2 -----------------------------


@njit
def _ghosts_bands(P, w, nw):
    wpad = w + 2
    for ch in range(7):
        for c in range(wpad):  # rows wrap: the guard bands above and below
            P[ch, c] = P[ch, nw * wpad + c]
            P[ch, (nw + 1) * wpad + c] = P[ch, wpad + c]
        for k in range(nw + 2):  # columns wrap
            P[ch, k * wpad] = P[ch, k * wpad + w]
            P[ch, k * wpad + w + 1] = P[ch, k * wpad + 1]


@njit
def _stream_bands(S, N, w, nw):
    """Streaming of the row-band layout: per band and plane, one loop over the columns, the
    two column parities' neighbours selected by a mask (odd columns: all ones), so each loop
    is straight-line code with unit stride that LLVM can vectorise."""
    wpad = w + 2
    s0, s1, s2, s3, s4, s5, s6 = S[0], S[1], S[2], S[3], S[4], S[5], S[6]
    q0, q1, q2, q3, q4, q5, q6 = N[0], N[1], N[2], N[3], N[4], N[5], N[6]
    for k in range(nw):
        base = (k + 1) * wpad + 1
        for c in range(w):
            x = base + c
            q0[x] = s0[x]
            q1[x] = up(s1[x], s1[x + wpad])
            q4[x] = dn(s4[x], s4[x - wpad])
        for c in range(w):
            x = base + c
            odd = U0 - np.uint64(c & 1)
            q2[x] = (s2[x - 1] & ~odd) | (up(s2[x - 1], s2[x - 1 + wpad]) & odd)
            q3[x] = (dn(s3[x - 1], s3[x - 1 - wpad]) & ~odd) | (s3[x - 1] & odd)
        for c in range(w):
            x = base + c
            odd = U0 - np.uint64(c & 1)
            q5[x] = (dn(s5[x + 1], s5[x + 1 - wpad]) & ~odd) | (s5[x + 1] & odd)
            q6[x] = (s6[x + 1] & ~odd) | (up(s6[x + 1], s6[x + 1 + wpad]) & odd)


@njit
def run_bands_pool(S, N, w, nw, steps, rng, pool):
    wpad = w + 2
    hs, ha, es, ea = pool[0], pool[1], pool[2], pool[3]
    for _ in range(steps):
        for k in range(nw):
            for c in range(w):
                x = (k + 1) * wpad + c + 1
                rng, hs, ha, es, ea = _collide_word(S, x, rng, hs, ha, es, ea)
        _ghosts_bands(S, w, nw)
        _stream_bands(S, N, w, nw)
        S, N = N, S
    pool[0], pool[1], pool[2], pool[3] = hs, ha, es, ea
    return S, rng


@njit
def _collide_bands_split(S, w, nw, rng, pool, scr):
    """Collisions of one step in three loops per band: the candidates of every word (straight
    line, vectorisable), the decisions dealt from the pools word by word (the only serial
    loop: a popcount and a bit deposit per decision, nothing for a word without candidates),
    and the rule applied with them (vectorisable). The pools' bits go to the same decisions as
    in ``run_bands_pool``, so it is the same random stream."""
    wpad = w + 2
    s1, s2, s3, s4, s5, s6 = S[1], S[2], S[3], S[4], S[5], S[6]
    cand, ax, hh = scr[0], scr[1], scr[2]
    hs, ha, es, ea = pool[0], pool[1], pool[2], pool[3]
    for k in range(nw):
        base = (k + 1) * wpad + 1
        for c in range(w):
            x = base + c
            n1, n2, n3, n4, n5, n6 = s1[x], s2[x], s3[x], s4[x], s5[x], s6[x]
            cand[c] = _head_on(n1, n2, n3, n4, n5, n6)
        for c in range(w):
            ho = cand[c]
            if ho == U0:
                ax[c] = U0
                hh[c] = U0
                continue
            a, rng, es, ea = take(rng, es, ea, T3, BITS, ho)
            b, rng, hs, ha = take(rng, hs, ha, TH, BITS, ho & ~a)
            ax[c] = a
            hh[c] = b
        for c in range(w):
            x = base + c
            n1, n2, n3, n4, n5, n6 = s1[x], s2[x], s3[x], s4[x], s5[x], s6[x]
            n1, n2, n3, n4, n5, n6 = _collide(n1, n2, n3, n4, n5, n6, hh[c], ax[c])
            s1[x], s2[x], s3[x], s4[x], s5[x], s6[x] = n1, n2, n3, n4, n5, n6
    pool[0], pool[1], pool[2], pool[3] = hs, ha, es, ea
    return rng


@njit
def run_bands_split(S, N, w, nw, steps, rng, pool):
    scr = np.zeros((3, w), np.uint64)
    for _ in range(steps):
        rng = _collide_bands_split(S, w, nw, rng, pool, scr)
        _ghosts_bands(S, w, nw)
        _stream_bands(S, N, w, nw)
        S, N = N, S
    return S, rng


@njit
def _collide_bands_counter(S, w, nw, seed, t, bits, th, t3, mode, scr):
    """Collisions of one step, decisions hashed from (seed, step, word, kind, round): no state
    is carried from word to word. Per band, each decision word is realised exactly as
    ``lga.engine.bitops.bernoulli`` does (a ``bits``-bit uniform integer per lane, most significant
    bit first, below the threshold), round by round over the band's words with a branch-free
    update and no early exit, so every loop over the columns is straight-line code.
    ``mode`` 0: random; 1: decisions fixed to 0 (the layout's cost alone). ``scr``: uint64
    (4, w) scratch; ``th``, ``t3``: the thresholds of 1/2 and 1/3 at ``bits``."""
    wpad = w + 2
    s1, s2, s3, s4, s5, s6 = S[1], S[2], S[3], S[4], S[5], S[6]
    ra, ua, rh, uh = scr[0], scr[1], scr[2], scr[3]
    step_key = (seed * _G + np.uint64(t)) << np.uint64(28)  # + 64 x + 2 round + kind
    for k in range(nw):
        base = (k + 1) * wpad + 1
        for c in range(w):
            ra[c] = U0
            ua[c] = ONES
            rh[c] = U0
            uh[c] = ONES
        if mode == 0:
            for j in range(bits - 1, -1, -1):
                ma = ONES if (t3 >> j) & 1 else U0
                mh = ONES if (th >> j) & 1 else U0
                kj = step_key + np.uint64(64 * base + 2 * j)
                for c in range(w):
                    r = _hash(kj + np.uint64(64 * c))
                    ra[c] |= ua[c] & ~r & ma
                    ua[c] &= ~(r ^ ma)
                    r = _hash(kj + np.uint64(64 * c + 1))
                    rh[c] |= uh[c] & ~r & mh
                    uh[c] &= ~(r ^ mh)
        for c in range(w):
            x = base + c
            n1, n2, n3, n4, n5, n6 = s1[x], s2[x], s3[x], s4[x], s5[x], s6[x]
            n1, n2, n3, n4, n5, n6 = _collide(n1, n2, n3, n4, n5, n6, rh[c], ra[c])
            s1[x], s2[x], s3[x], s4[x], s5[x], s6[x] = n1, n2, n3, n4, n5, n6


@njit
def run_bands_counter(S, N, w, nw, steps, seed, bits, th, t3, mode):
    scr = np.zeros((4, w), np.uint64)
    for t in range(steps):
        _collide_bands_counter(S, w, nw, seed, t, bits, th, t3, mode, scr)
        _ghosts_bands(S, w, nw)
        _stream_bands(S, N, w, nw)
        S, N = N, S
    return S


def initial(h, w, density, seed):
    """Random cells, ``density`` per moving channel (no rest particles: collisions only)."""
    rng = np.random.default_rng(seed)
    return rng.random((7, h, w)) < np.array([0.0] + [density] * 6)[:, None, None]


def pack_columns(cells, h, w):
    nw = h // 64
    npad = nw + 2
    P = np.zeros((7, (w + 2) * npad), np.uint64)
    bitw = np.uint64(1) << np.arange(64, dtype=np.uint64)
    for c in range(w):
        for k in range(nw):
            x = (c + 1) * npad + k + 1
            P[:, x] = (cells[:, 64 * k : 64 * k + 64, c].astype(np.uint64) * bitw).sum(axis=1)
    return P


def columns_to_bands(P, w, nw):
    npad, wpad = nw + 2, w + 2
    Q = np.zeros((7, (nw + 2) * wpad), np.uint64)
    for c in range(w):
        for k in range(nw):
            Q[:, (k + 1) * wpad + c + 1] = P[:, (c + 1) * npad + k + 1]
    return Q


def interior(w, nw, bands):
    """Indices of the grid's words (not the guard words) in a padded plane of either layout."""
    if bands:
        return np.array([(k + 1) * (w + 2) + c + 1 for k in range(nw) for c in range(w)])
    return np.array([(c + 1) * (nw + 2) + k + 1 for c in range(w) for k in range(nw)])


def particles(P, interior):
    """Particles in the moving channels of the grid's words (not the guard words)."""
    return int(sum(bin(int(v)).count("1") for v in P[1:, interior].ravel()))


def vectorised(fn) -> bool:
    """Whether the compiled code of ``fn`` holds packed integer logic or shifts on 256- or
    512-bit registers (ymm, zmm)."""
    asm = "\n".join(fn.inspect_asm().values())
    return re.search(r"\bvp(and|andn|or|xor|ternlog|sll|srl)\w*\s+%[yz]mm", asm) is not None


def measure(h, w, steps, trials, density=0.2):
    nw = h // 64
    cells = initial(h, w, density, 1)
    A0 = pack_columns(cells, h, w)
    B0 = columns_to_bands(A0, w, nw)
    inner_a = interior(w, nw, bands=False)
    inner_b = interior(w, nw, bands=True)
    n0 = particles(A0, inner_a)
    rows = []

    def columns():
        S, N = A0.copy(), np.zeros_like(A0)
        return run_columns(S, N, w, nw, steps, np.uint64(7), np.zeros(4, np.uint64))[0]

    def bands_pool():
        S, N = B0.copy(), np.zeros_like(B0)
        return run_bands_pool(S, N, w, nw, steps, np.uint64(7), np.zeros(4, np.uint64))[0]

    def bands_split():
        S, N = B0.copy(), np.zeros_like(B0)
        return run_bands_split(S, N, w, nw, steps, np.uint64(7), np.zeros(4, np.uint64))[0]

    def bands_counter(bits, mode):
        def f():
            S, N = B0.copy(), np.zeros_like(B0)
            th, t3 = threshold(0.5, bits), threshold(1.0 / 3.0, bits)
            return run_bands_counter(S, N, w, nw, steps, np.uint64(7), bits, th, t3, mode)

        return f

    variants = (("columns, pool (today)", columns), ("bands, pool", bands_pool),
                ("bands, pool, split loops", bands_split),
                (f"bands, counter, {BITS} bits", bands_counter(BITS, 0)),
                ("bands, counter, 8 bits", bands_counter(8, 0)),
                ("bands, no random", bands_counter(BITS, 1)))  # fmt: skip
    best = {}
    conserved = {}
    for name, fn in variants:  # compile, and check the particle count
        out = fn()
        conserved[name] = particles(out, inner_a if name.startswith("columns") else inner_b) == n0
    # round robin over the variants: this machine's speed drifts by up to 2x over minutes, so
    # the trials of one variant must not all fall in one spell
    for _ in range(trials):
        for name, fn in variants:
            t = time.thread_time()
            fn()
            dt = time.thread_time() - t
            best[name] = min(best.get(name, dt), dt)
    for name, _ in variants:
        rows.append(
            {"variant": name, "sups": h * w * steps / best[name], "conserved": conserved[name]}
        )
        print(
            f"{h}x{w} {name}: {h * w * steps / best[name] / 1e6:.0f} M SUPS, conserved "
            f"{conserved[name]}",
            flush=True,
        )
    return rows


def checks() -> dict:
    """That the variants compute the same dynamics: the two layouts move free particles alike
    (one particle per direction, no collision possible, 300 steps), and the split loops deal
    the pools' bits to the same decisions as the plain loop (same state after 50 steps)."""
    h, w = 256, 200
    nw = h // 64
    inner = interior(w, nw, bands=True)
    cells = np.zeros((7, h, w), bool)
    for d, (r, c) in enumerate([(5, 7), (100, 50), (63, 63), (64, 120), (200, 199), (0, 0)], 1):
        cells[d, r, c] = True
    A = pack_columns(cells, h, w)
    B = columns_to_bands(A, w, nw)
    pool = np.zeros(4, np.uint64)
    Sa, _ = run_columns(A.copy(), np.zeros_like(A), w, nw, 300, np.uint64(7), pool.copy())
    Sb, _ = run_bands_pool(B.copy(), np.zeros_like(B), w, nw, 300, np.uint64(7), pool.copy())
    same_streaming = bool((columns_to_bands(Sa, w, nw)[:, inner] == Sb[:, inner]).all())
    B = columns_to_bands(pack_columns(initial(h, w, 0.2, 1), h, w), w, nw)
    S1, r1 = run_bands_pool(B.copy(), np.zeros_like(B), w, nw, 50, np.uint64(7), pool.copy())
    S2, r2 = run_bands_split(B.copy(), np.zeros_like(B), w, nw, 50, np.uint64(7), pool.copy())
    same_stream = bool((S1[:, inner] == S2[:, inner]).all() and r1 == r2)
    return {"layouts stream alike": same_streaming,
            "split loops give the pools' stream": same_stream}  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default=str(ROOT / "results" / "benchmarks"))
    ap.add_argument("--trials", type=int, default=9)
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    result = {"machine": machine(), "checks": checks(), "grids": {}}
    for h, w, steps in ((256, 200, 2000), (2048, 2048, 20)):
        result["grids"][f"{h}x{w}"] = measure(h, w, steps, args.trials)
    result["vectorised"] = {
        "streaming (bands)": vectorised(_stream_bands),
        "collisions (bands, counter)": vectorised(_collide_bands_counter),
        "collisions (bands, pool, split loops)": vectorised(_collide_bands_split),
        "columns (today's layout)": vectorised(run_columns),
    }
    (out / "layout_probe.json").write_text(json.dumps(result, indent=2))
    lines = ["| grid | variant | M SUPS | ratio to today | particles conserved |",
             "|---|---|---|---|---|"]  # fmt: skip
    for grid, rows in result["grids"].items():
        base = rows[0]["sups"]
        for r in rows:
            lines.append(
                f"| {grid} | {r['variant']} | {r['sups'] / 1e6:.0f} | "
                f"{r['sups'] / base:.2f} | {r['conserved']} |"
            )
    lines.append("")
    lines.append(
        "Vector instructions in the compiled loops: "
        + ", ".join(f"{k}: {'yes' if v else 'no'}" for k, v in result["vectorised"].items())
    )
    lines.append("Checks: " + ", ".join(f"{k}: {v}" for k, v in result["checks"].items()) + ".")
    m = result["machine"]
    lines.append(
        f"\nMachine: {m['cpu']}, {m['cores']} cores, load {m['load_average']}, numba {m['numba']}."
    )
    (out / "layout_probe.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
