"""Accelerating grains: a standalone prototype for issue 38 (step 1).

A small per-cell Numba implementation of the essentials of the lga model (hexagonal lattice with
offset columns, 7 channels with exclusion, gravity g, dissipative collisions p, landing on resting
grains with rest-particle room for gravity, wall reflection with roughness and mirror deflection,
an outlet in a flat floor, grains that leave re-enter at the top) with five streaming rules:

  baseline  every mover hops one cell per step (today's model);
  ladder    each mover carries a level s in 1..4 and hops with probability s/4; a down-pointing
            mover (channels 3, 4, 5) whose hop lands in a cell that was empty raises s by one with
            probability p_a; a collision, a landing, a wall reflection or a blocked hop resets s = 1;
  ladder_flow  the same ladder, but every successful down hop may raise s (the target channel
            is free; the target cell need not be empty): acceleration inside a dense flow;
  ladder_sync  the ladder with a deterministic clock: a grain of level s hops in the steps where
            floor((t + 1) s / 4) > floor(t s / 4) (so grains of one level move in lockstep and a
            dense column of them is not blocked by its own members), and a down-mover gains one
            level per 1/p_a steps of unobstructed motion (an accumulator, reset like s):
            constant acceleration a = p_a / 4 in time, v(h) = sqrt(2 a h);
  speed2    the down channel (4) has a speed-2 state: a slow down-mover alone in its cell that
            falls into an empty cell enters it with probability p_f; a fast grain moves two rows
            per step while its cell, the cell below and the one below that hold nothing else
            (through an outlet it leaves), and drops back to speed 1 at any contact.

It does not import lga; it is written for clarity, not speed. Usage:

  python probes/accelerating_grains.py sweep --out results/benchmarks/accel_sweep.csv
  python probes/accelerating_grains.py fit results/benchmarks/accel_sweep.csv
  python probes/accelerating_grains.py cost --out results/benchmarks/accel_cost.csv
  python probes/accelerating_grains.py table        # the summary of all of the above
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np
from numba import njit

BASELINE, LADDER, SPEED2, LADDER_FLOW, LADDER_SYNC = 0, 1, 2, 3, 4
VARIANTS = {
    "baseline": BASELINE,
    "ladder": LADDER,
    "speed2": SPEED2,
    "ladder_flow": LADDER_FLOW,
    "ladder_sync": LADDER_SYNC,
    "sync_follow": 5,
}

# downward component of the unit vector of each channel (0 = rest, 1 = up, ..., 6 = up-left)
VY = np.array([0.0, -1.0, -0.5, 0.5, 1.0, 0.5, -0.5])
ANGLES = [None, 90.0, 30.0, -30.0, -90.0, -150.0, 150.0]


def opp(d: int) -> int:
    return (d + 2) % 6 + 1


# ----------------------------------------------------------------------------- geometry


def neighbour(r: int, c: int, d: int) -> tuple[int, int]:
    if d == 1:
        return r - 1, c
    if d == 4:
        return r + 1, c
    even = c % 2 == 0
    if d == 2:
        return (r - 1, c + 1) if even else (r, c + 1)
    if d == 3:
        return (r, c + 1) if even else (r + 1, c + 1)
    if d == 5:
        return (r, c - 1) if even else (r + 1, c - 1)
    return (r - 1, c - 1) if even else (r, c - 1)  # d == 6


def silo(H: int, W: int, D: int):
    """Flat-bottomed silo: ceiling row 0, walls in columns 0 and W-1, floor row H-1 one row thick
    with an outlet of D central columns (cells of that row that are fluid; streaming off the grid
    from them is leaving)."""
    if D > W - 2:
        raise ValueError("outlet wider than the container")
    solid = np.zeros((H, W), dtype=np.bool_)
    solid[0, :] = True
    solid[:, 0] = True
    solid[:, W - 1] = True
    solid[H - 1, :] = True
    c0 = (W - D) // 2
    solid[H - 1, c0 : c0 + D] = False
    N = H * W
    nb = np.full((N, 7), -1, dtype=np.int64)
    for r in range(H):
        for c in range(W):
            for d in range(1, 7):
                rr, cc = neighbour(r, c, d)
                if 0 <= rr < H and 0 <= cc < W:
                    nb[r * W + c, d] = rr * W + cc
    flat_solid = solid.ravel()
    e = {
        d: np.array([math.cos(math.radians(a)), math.sin(math.radians(a))])
        for d, a in enumerate(ANGLES)
        if a is not None
    }
    mirror = np.zeros((N, 7), dtype=np.int64)  # 0 = bounce back
    for i in range(N):
        if flat_solid[i]:
            continue
        n = np.zeros(2)
        for d in range(1, 7):
            j = nb[i, d]
            if j < 0 or not flat_solid[j]:
                n += e[d]
        if np.hypot(*n) < 1e-9:
            continue
        ang = math.degrees(math.atan2(n[1], n[0]))
        ang = round(ang / 30.0) * 30.0
        nh = np.array([math.cos(math.radians(ang)), math.sin(math.radians(ang))])
        for d in range(1, 7):
            j = nb[i, d]
            if j < 0 or not flat_solid[j]:
                continue
            v = e[d] - 2.0 * np.dot(e[d], nh) * nh
            o = 0
            for dd in range(1, 7):
                if np.dot(v, e[dd]) > 0.999:
                    o = dd
            if o == 0 or o == d:
                continue
            back = nb[i, opp(o)]
            if back >= 0 and flat_solid[back]:
                mirror[i, d] = o
    outlet = np.array([(H - 1) * W + c for c in range(c0, c0 + D)], dtype=np.int64)
    inlet = np.array([1 * W + c for c in range(1, W - 1)], dtype=np.int64)
    centre = np.array([r * W + W // 2 for r in range(1, H)], dtype=np.int64)
    return solid, nb, mirror, outlet, inlet, centre


# ----------------------------------------------------------------------------- kernel

OPP = np.array([0, 4, 5, 6, 1, 2, 3], dtype=np.int64)
INLET_ORDER = np.array([4, 3, 5, 2, 6, 1, 0], dtype=np.int64)


@njit(cache=True)
def _popc(b):
    n = 0
    while b:
        n += b & 1
        b >>= 1
    return n


@njit(cache=True)
def _tick(L, inc):
    """ladder_sync: one step of unobstructed fall; the level (bits 0-2) rises by one each time
    the accumulator (bits 4-9, units of 1/64) passes 64."""
    s = L & 7
    c = (L >> 4) + inc
    while c >= 64:
        c -= 64
        if s < 4:
            s += 1
    if s == 4:
        c = 0
    return s | (c << 4)


@njit(cache=True)
def seed_rng(seed):
    np.random.seed(seed)


@njit(cache=True)
def run_steps(
    occ,
    lev,
    solid,
    nb,
    mirror,
    outlet,
    inlet,
    centre,
    variant,
    g,
    p,
    landing,
    roughness,
    pa,
    inject,
    slide,
    steps,
    measure,
    stats,
    centre_vy,
    centre_n,
    pend,
):
    """Advance `steps` steps in place. occ: uint8 channel bits per cell; lev: uint8 level per
    (cell, channel) (ladder: s in 1..4; speed2: 2 = fast in channel 4, else 1). If `measure`,
    accumulate into stats: [0] exits, [1] outlet particles, [2] outlet occupied cells,
    [3] sum of outlet downward velocity, [4] sum of exit speeds, [5] fast or top-level exits,
    [6] steps measured, [7] exclusion violations (must stay 0), [8] sum of outlet movers'
    speed magnitude, [9] outlet movers; always: [10] grains injected, [11] grains that left."""
    N = occ.shape[0]
    nslot = N * 7
    tgt = np.empty(nslot, dtype=np.int64)
    kind = np.zeros(nslot, dtype=np.int8)
    status = np.zeros(nslot, dtype=np.int8)
    path = np.empty(nslot, dtype=np.int64)
    vy = np.array([0.0, -1.0, -0.5, 0.5, 1.0, 0.5, -0.5])
    ladder = variant == 1 or variant == 3 or variant == 4 or variant == 5
    inc = int(round(64.0 * pa))
    t = pend[1]
    nin = inlet.shape[0]
    for _ in range(steps):
        # ---------------- 1. gravity (targets must be free before the step; 4 is shared)
        old = occ.copy()
        for i in range(N):
            b = old[i]
            if solid[i] or b == 0:
                continue
            nb_ = b
            # 1 -> 2 or 6
            if b & 2 and np.random.random() < g:
                t = 2 if np.random.random() < 0.5 else 6
                if not (b >> t) & 1:
                    nb_ = (nb_ & ~2) | (1 << t)
                    lev[i, t] = lev[i, 1]
            if b & 4 and np.random.random() < g and not b & 8:
                nb_ = (nb_ & ~4) | 8
                lev[i, 3] = lev[i, 2]
            if b & 64 and np.random.random() < g and not b & 32:
                nb_ = (nb_ & ~64) | 32
                lev[i, 5] = lev[i, 6]
            if not b & 16:
                # candidates for channel 4: 0 (needs room), 3, 5; uniform choice among wanters
                k = 0
                pick = -1
                follow = 0
                if variant == 5 and b & 1:
                    # a resting grain on a falling one goes with it (same level, same clock)
                    below = nb[i, 4]
                    if (
                        below >= 0
                        and not solid[below]
                        and not old[below] & 1
                        and old[below] & 16
                        and (lev[below, 4] & 7) >= 2
                    ):
                        follow = lev[below, 4] & 7
                if b & 1 and (follow > 0 or np.random.random() < g):
                    below = nb[i, 4]
                    room = True
                    if landing > 0.0 and below >= 0 and not solid[below] and old[below] & 1:
                        room = False
                    if room:
                        k += 1
                        pick = 0
                if b & 8 and np.random.random() < g:
                    k += 1
                    if np.random.random() < 1.0 / k:
                        pick = 3
                if b & 32 and np.random.random() < g:
                    k += 1
                    if np.random.random() < 1.0 / k:
                        pick = 5
                if pick >= 0:
                    # a source channel may have been refilled this step only from 2 or 6,
                    # which target 3 / 5 only if those were free before: no clash with pick
                    nb_ = (nb_ & ~(1 << pick)) | 16
                    lev[i, 4] = 1 if pick == 0 else lev[i, pick]
                    if pick == 0 and follow > 0:
                        lev[i, 4] = follow
                    if variant == 2:
                        lev[i, 4] = 1
            if slide > 0.0 and b & 1 and nb_ & 1:
                # slope rule: a resting grain that cannot fall (a resting grain or the floor
                # below) slides into a lower diagonal neighbour that holds no resting grain
                below = nb[i, 4]
                if below >= 0 and (solid[below] or old[below] & 1) and np.random.random() < slide:
                    first = 3 if np.random.random() < 0.5 else 5
                    for q in range(2):
                        dd = first if q == 0 else 8 - first
                        j = nb[i, dd]
                        if (
                            j >= 0
                            and not solid[j]
                            and not old[j] & 1
                            and not (b >> dd) & 1
                            and not (nb_ >> dd) & 1
                        ):
                            nb_ = (nb_ & ~1) | (1 << dd)
                            lev[i, dd] = 1
                            break
            occ[i] = nb_
        # ---------------- 2. collisions
        for i in range(N):
            b = occ[i]
            if solid[i] or b == 0:
                continue
            m = b & 126
            cnt = _popc(m)
            nb_ = b
            if cnt == 2:
                headon = 0
                for a in range(1, 4):
                    if m == (1 << a) | (1 << (a + 3)):
                        headon = a
                if headon > 0:
                    j = 1 + int(np.random.random() * 3.0)
                    if j > 3:
                        j = 3
                    nb_ = (b & 1) | (1 << j) | (1 << (j + 3))
                    lev[i, j] = 1  # a head-on pair collided, whatever its outcome
                    lev[i, j + 3] = 1
                elif not b & 1:
                    for a in range(1, 7):
                        a2 = (a + 1) % 6 + 1  # a + 2
                        if m == (1 << a) | (1 << a2):
                            if np.random.random() < p:
                                mid = a % 6 + 1  # a + 1
                                nb_ = 1 | (1 << mid)
                                lev[i, 0] = 1
                                lev[i, mid] = 1
                            break
            elif cnt == 3 and (m == 42 or m == 84):
                if np.random.random() < 1.0 - p:
                    nb_ = (b & 1) | (84 if m == 42 else 42)
                elif not b & 1:
                    j = 1 + int(np.random.random() * 3.0)
                    if j > 3:
                        j = 3
                    nb_ = 1 | (1 << j) | (1 << (j + 3))
                if nb_ != b:
                    for d in range(7):
                        lev[i, d] = 1
            if variant == 2 and _popc(nb_) >= 2:
                lev[i, 4] = 1  # contact: a fast grain drops to speed 1
            occ[i] = nb_
        # ---------------- 3. landing (reads the state after collisions)
        if landing > 0.0:
            old = occ.copy()
            for i in range(N):
                b = old[i]
                if solid[i] or b == 0 or b & 1:
                    continue
                k = 0
                pick = 0
                for d in range(1, 7):
                    if (b >> d) & 1:
                        j = nb[i, d]
                        if j >= 0 and not solid[j] and old[j] & 1:
                            if np.random.random() < landing:
                                k += 1
                                if np.random.random() < 1.0 / k:
                                    pick = d
                if k > 0:
                    occ[i] = (b & ~(1 << pick)) | 1
                    lev[i, 0] = 1
        # ---------------- measurement at the outlet (state entering streaming)
        if measure:
            for q in range(outlet.shape[0]):
                i = outlet[q]
                b = occ[i]
                if b:
                    stats[2] += 1
                for d in range(7):
                    if (b >> d) & 1:
                        stats[1] += 1
                        if d > 0:
                            if ladder:
                                sp = (lev[i, d] & 7) / 4.0
                            elif variant == 2:
                                sp = 2.0 if (d == 4 and lev[i, 4] == 2) else 1.0
                            else:
                                sp = 1.0
                            stats[3] += sp * vy[d]
                            stats[8] += sp
                            stats[9] += 1
            for q in range(centre.shape[0]):
                i = centre[q]
                b = occ[i]
                for d in range(1, 7):
                    if (b >> d) & 1:
                        if ladder:
                            sp = (lev[i, d] & 7) / 4.0
                        elif variant == 2:
                            sp = 2.0 if (d == 4 and lev[i, 4] == 2) else 1.0
                        else:
                            sp = 1.0
                        centre_vy[q] += sp * vy[d]
                centre_n[q] += _popc(b)
        # ---------------- 4. streaming: targets, then resolution of blocked chains
        # kind: 0 stay (no attempt), 1 hop, 2 fast hop, 3 reflect, 4 exit, 5 fast exit
        for i in range(N):
            b = occ[i]
            base = i * 7
            for d in range(7):
                tgt[base + d] = -1
                kind[base + d] = 0
                status[base + d] = 0
            if solid[i] or b == 0:
                continue
            for d in range(1, 7):
                if not (b >> d) & 1:
                    continue
                s = base + d
                if variant == 4 or variant == 5:
                    sl = lev[i, d] & 7
                    if ((t + 1) * sl) // 4 - (t * sl) // 4 == 0:
                        continue  # not this step: grains of one level hop in lockstep
                elif ladder:
                    if lev[i, d] < 4 and np.random.random() * 4.0 >= lev[i, d]:
                        continue  # no hop attempt this step
                if variant == 2 and d == 4 and lev[i, 4] == 2:
                    y1 = nb[i, 4]
                    ok = False
                    if y1 >= 0 and not solid[y1] and occ[y1] == 0:
                        y2 = nb[y1, 4]
                        if y2 < 0:
                            tgt[s] = -2
                            kind[s] = 5
                            ok = True
                        elif not solid[y2] and occ[y2] == 0:
                            tgt[s] = y2 * 7 + 4
                            kind[s] = 2
                            ok = True
                    if ok:
                        continue
                    lev[i, 4] = 1  # contact ahead: speed 1 this step
                j = nb[i, d]
                if j < 0:
                    tgt[s] = -2
                    kind[s] = 4
                elif not solid[j]:
                    tgt[s] = j * 7 + d
                    kind[s] = 1
                else:
                    kind[s] = 3
                    o = mirror[i, d]
                    if o == 0 or np.random.random() < roughness:
                        tgt[s] = base + OPP[d]
                    else:
                        tgt[s] = base + o
            # a mirrored particle whose channel is another's bounce-back channel bounces back
            for d in range(1, 7):
                s = base + d
                if kind[s] == 3 and tgt[s] != base + OPP[d]:
                    for d2 in range(1, 7):
                        s2 = base + d2
                        if (
                            d2 != d
                            and kind[s2] == 3
                            and tgt[s2] == base + OPP[d2]
                            and tgt[s2] == tgt[s]
                        ):
                            tgt[s] = base + OPP[d]
        # resolve: a move succeeds iff its target slot ends empty (chains; cycles all move)
        for i in range(N):
            b = occ[i]
            if b == 0:
                continue
            for d in range(1, 7):
                s = i * 7 + d
                if tgt[s] == -1 or status[s] != 0:
                    continue
                n = 0
                cur = s
                res = 0
                while True:
                    status[cur] = 3
                    path[n] = cur
                    n += 1
                    t = tgt[cur]
                    if t == -2:
                        res = 1
                        break
                    ti = t // 7
                    td = t - ti * 7
                    if not (occ[ti] >> td) & 1:
                        res = 1
                        break
                    if tgt[t] == -1:
                        res = 2
                        break
                    st = status[t]
                    if st == 1 or st == 3:
                        res = 1
                        break
                    if st == 2:
                        res = 2
                        break
                    cur = t
                for q in range(n):
                    status[path[q]] = res
        # apply
        new = np.zeros(N, dtype=np.uint8)
        newlev = np.ones_like(lev)
        exits = 0
        for i in range(N):
            b = occ[i]
            if b == 0:
                continue
            alone = _popc(b) == 1
            for d in range(7):
                if not (b >> d) & 1:
                    continue
                s = i * 7 + d
                L = lev[i, d]
                if tgt[s] == -1 or status[s] == 2:
                    if (new[i] >> d) & 1:
                        stats[7] += 1
                    new[i] |= 1 << d
                    if tgt[s] != -1:
                        newlev[i, d] = 1
                    elif (variant == 4 or variant == 5) and (d == 3 or d == 4 or d == 5):
                        newlev[i, d] = _tick(L, inc)
                    else:
                        newlev[i, d] = L
                    continue
                k = kind[s]
                if k == 4 or k == 5:
                    exits += 1
                    if measure:
                        stats[0] += 1
                        if ladder:
                            stats[4] += (L & 7) / 4.0
                            if (L & 7) == 4:
                                stats[5] += 1
                        elif variant == 2:
                            stats[4] += 2.0 if k == 5 else 1.0
                            if k == 5:
                                stats[5] += 1
                        else:
                            stats[4] += 1.0
                    continue
                t = tgt[s]
                ti = t // 7
                td = t - ti * 7
                if (new[ti] >> td) & 1:
                    stats[7] += 1
                new[ti] |= 1 << td
                if k == 3:
                    newlev[ti, td] = 1
                elif k == 2:
                    newlev[ti, td] = 2
                else:
                    Ln = L
                    if variant == 4 or variant == 5:
                        if d == 3 or d == 4 or d == 5:
                            Ln = _tick(L, inc)
                        else:
                            Ln = L & 7
                    elif (
                        ladder
                        and (d == 3 or d == 4 or d == 5)
                        and (occ[ti] == 0 or variant == 3)
                        and L < 4
                        and np.random.random() < pa
                    ):
                        Ln = L + 1
                    elif (
                        variant == 2
                        and d == 4
                        and occ[ti] == 0
                        and alone
                        and np.random.random() < pa
                    ):
                        Ln = 2
                    elif variant == 2:
                        Ln = 1
                    newlev[ti, td] = Ln
        occ[:] = new
        lev[:, :] = newlev
        stats[11] += exits
        if inject == 1:
            # constant head: the top fluid row is kept full of resting grains
            for q in range(nin):
                i = inlet[q]
                if not occ[i] & 1:
                    occ[i] |= 1
                    lev[i, 0] = 1
                    stats[10] += 1
        else:
            # closed loop (lga's recirculation): every grain that left re-enters in a random
            # cell of the top fluid row, first free channel of 4, 3, 5, 2, 6, 1, 0; a full cell
            # passes it on; if the whole row is full it waits for the next step
            pend[0] += exits
            while pend[0] > 0:
                start = int(np.random.random() * nin)
                if start >= nin:
                    start = nin - 1
                placed = False
                for q in range(nin):
                    i = inlet[(start + q) % nin]
                    for k in range(7):
                        d = INLET_ORDER[k]
                        if not (occ[i] >> d) & 1:
                            occ[i] |= 1 << d
                            lev[i, d] = 1
                            placed = True
                            break
                    if placed:
                        break
                if not placed:
                    break
                pend[0] -= 1
                stats[10] += 1
        if measure:
            stats[6] += 1
        t += 1
    pend[1] = t
    return 0


def settled_fill(solid: np.ndarray, density: float, rng: np.random.Generator) -> np.ndarray:
    """One grain per cell in its rest channel, rows filled from the bottom up (the outlet row
    included, as in lga's settled fill of the neck), the top row partly at random."""
    H, W = solid.shape
    fluid = ~solid
    n = int(round(density * fluid.sum()))
    occ = np.zeros(H * W, dtype=np.uint8)
    extra = max(0, n - int(fluid.sum()))
    n -= extra
    for r in range(H - 1, -1, -1):
        cells = np.flatnonzero(fluid[r]) + r * W
        if n >= len(cells):
            occ[cells] = 1
            n -= len(cells)
        else:
            occ[rng.choice(cells, size=n, replace=False)] = 1
            n = 0
        if n == 0:
            break
    # beyond one per cell: random free moving channels of random cells
    cells = np.flatnonzero(fluid.ravel())
    while extra > 0:
        i = rng.choice(cells)
        d = int(rng.integers(1, 7))
        if not (occ[i] >> d) & 1:
            occ[i] |= np.uint8(1 << d)
            extra -= 1
    return occ


# ----------------------------------------------------------------------------- one run

DEFAULTS = dict(
    g=0.2, p=0.1, landing=0.3, roughness=0.5, pa=0.2, density=1.0, H=160, inject=0, slide=False
)


def width_for(D: int) -> int:
    return int(max(math.ceil(2.5 * D), D + 30)) + 2


def one_run(
    variant: str, D: int, seed: int, warm: int, steps: int, W: int | None = None, **kw
) -> dict:
    par = dict(DEFAULTS)
    par.update(kw)
    W = W if W is not None else width_for(20)
    H = int(par["H"])
    solid, nb, mirror, outlet, inlet, centre = silo(H, W, D)
    rng = np.random.default_rng([seed, D, VARIANTS[variant], 38])
    occ = settled_fill(solid, par["density"], rng)
    lev = np.ones((H * W, 7), dtype=np.uint16)
    seed_rng(int(rng.integers(2**31 - 1)))
    stats = np.zeros(12)
    cvy = np.zeros(len(centre))
    cn = np.zeros(len(centre))
    args = (
        solid.ravel(),
        nb,
        mirror,
        outlet,
        inlet,
        centre,
        VARIANTS[variant],
        par["g"],
        par["p"],
        par["landing"],
        par["roughness"],
        par["pa"],
        int(par["inject"]),
        par["g"] if par["slide"] else 0.0,
    )
    n0 = int(np.unpackbits(occ).sum())
    pend_arr = np.zeros(2, dtype=np.int64)
    run_steps(occ, lev, *args, warm, False, stats, cvy, cn, pend_arr)
    t1 = time.perf_counter()
    c1 = time.process_time()
    halves = []
    half = steps // 2
    for _ in range(2):
        st = np.zeros(12)
        run_steps(occ, lev, *args, half, True, st, cvy, cn, pend_arr)
        halves.append(st)
        stats += st
    t2 = time.perf_counter()
    c2 = time.process_time()
    n1 = int(np.unpackbits(occ).sum()) + int(pend_arr[0])
    if n1 != n0 + stats[10] - stats[11] or stats[7] != 0:
        raise RuntimeError(f"conservation/exclusion broken: {n0} -> {n1}, {stats[7]}")
    m = stats[6]
    out = dict(
        variant=variant,
        D=D,
        seed=seed,
        W=W,
        H=H,
        warm=warm,
        steps=int(m),
        g=par["g"],
        p=par["p"],
        landing=par["landing"],
        roughness=par["roughness"],
        pa=par["pa"],
        density=par["density"],
        slide=bool(par["slide"]),
        Q=stats[0] / m,
        Q_first=halves[0][0] / halves[0][6],
        Q_second=halves[1][0] / halves[1][6],
        phi=stats[1] / (m * D),
        occ_frac=stats[2] / (m * D),
        v=stats[3] / stats[1] if stats[1] else 0.0,
        v_movers=stats[3] / stats[9] if stats[9] else 0.0,
        speed_movers=stats[8] / stats[9] if stats[9] else 0.0,
        exit_speed=stats[4] / stats[0] if stats[0] else 0.0,
        top_exit_frac=stats[5] / stats[0] if stats[0] else 0.0,
        sec_per_step=(t2 - t1) / m,
        cpu_per_step=(c2 - c1) / m,
        cells=H * W,
        inflow=stats[10] / (warm + m),
        particles_end=n1,
    )
    out["vphiD"] = out["v"] * out["phi"] * D
    # centreline profile of downward velocity (per particle) over the 30 rows above the outlet
    prof_v = np.where(cn > 0, cvy / np.maximum(cn, 1), 0.0)[-31:]
    out["centre_v"] = json.dumps([round(float(x), 4) for x in prof_v])
    out["centre_rho"] = json.dumps([round(float(x), 3) for x in (cn / m)[-31:]])
    return out


# ----------------------------------------------------------------------------- commands


def cmd_sweep(a):
    import pandas as pd

    rows = []
    Ds = [int(x) for x in a.D.split(",")]
    variants = a.variants.split(",")
    t0 = time.time()
    for v in variants:
        for D in Ds:
            for s in range(a.seed0, a.seed0 + a.seeds):
                kw = dict(H=a.H, g=a.g, pa=a.pa, density=a.density, inject=a.inject, slide=a.slide)
                r = one_run(v, D, s, a.warm, a.steps, W=a.W, **kw)
                r["tag"] = a.tag
                rows.append(r)
                print(
                    f"{v:8s} D={D:2d} seed={s} Q={r['Q']:.3f} v={r['v']:.3f} "
                    f"phi={r['phi']:.3f} vphiD={r['vphiD']:.3f} exit={r['exit_speed']:.3f} "
                    f"[{time.time() - t0:.0f}s]",
                    flush=True,
                )
            pd.DataFrame(rows).to_csv(a.out, index=False)
    pd.DataFrame(rows).to_csv(a.out, index=False)


def cmd_cost(a):
    """Cost per step of each variant relative to the baseline, same process, interleaved."""
    import pandas as pd

    rows = []
    for rep in range(a.reps):
        for v in a.variants.split(","):
            r = one_run(v, a.D, 100 + rep, a.warm, a.steps, H=a.H)
            rows.append(
                dict(
                    variant=v,
                    rep=rep,
                    D=a.D,
                    sec_per_step=r["sec_per_step"],
                    cpu_per_step=r["cpu_per_step"],
                    cells=r["cells"],
                    ns_per_cell=1e9 * r["cpu_per_step"] / r["cells"],
                )
            )
            print(rows[-1], flush=True)
    df = pd.DataFrame(rows)
    df.to_csv(a.out, index=False)
    # the load of the shared machine changes between rounds: ratios within a round, then median
    piv = df.pivot_table(index="rep", columns="variant", values="cpu_per_step")
    ratio = piv.div(piv["baseline"], axis=0)
    print(ratio.round(3).to_string())
    print("median within-round ratio:")
    print(ratio.median().round(3).to_string())


def profile_ci(D, Q, se, popt, level=3.841):
    """Profile-likelihood interval for beta: chi2(beta) minimised over C, k."""
    from scipy.optimize import curve_fit

    def chi2_at(beta, p0):
        f = lambda x, C, k: C * np.clip(x - k, 1e-9, None) ** beta  # noqa: E731
        try:
            pp, _ = curve_fit(
                f,
                D,
                Q,
                p0=p0,
                sigma=se,
                absolute_sigma=True,
                maxfev=20000,
                bounds=([0, -50], [np.inf, D.min() - 1e-6]),
            )
        except RuntimeError:
            return np.inf, p0
        return float(np.sum(((f(D, *pp) - Q) / se) ** 2)), pp

    b0 = popt[2]
    c0, _ = chi2_at(b0, popt[:2])
    out = []
    for sign in (-1, 1):
        step = 0.002
        b, p0, prev = b0, popt[:2], b0
        while abs(b - b0) < 3.0:
            b = b + sign * step
            c, p0 = chi2_at(b, p0)
            if c - c0 > level:
                break
            prev = b
            step *= 1.15
        out.append((prev + b) / 2)
    return out[0], out[1]


def fit_variant(df):
    from scipy.optimize import curve_fit

    g = df.groupby("D")
    D = np.array(sorted(df.D.unique()), dtype=float)
    Q = g.Q.mean().reindex(D).to_numpy()
    se = (g.Q.std(ddof=1) / np.sqrt(g.Q.count())).reindex(D).to_numpy()
    se = np.maximum(se, 1e-6)
    f = lambda x, C, k, b: C * np.clip(x - k, 1e-9, None) ** b  # noqa: E731
    best = None
    for k0 in (-2.0, 0.0, 1.0, 2.0):
        for b0 in (1.0, 1.5):
            try:
                popt, pcov = curve_fit(
                    f,
                    D,
                    Q,
                    p0=[Q[-1] / (D[-1] - k0) ** b0, k0, b0],
                    sigma=se,
                    absolute_sigma=True,
                    maxfev=20000,
                    bounds=([0, -50, 0.2], [np.inf, D.min() - 1e-6, 4]),
                )
            except RuntimeError:
                continue
            chi2 = float(np.sum(((f(D, *popt) - Q) / se) ** 2))
            if best is None or chi2 < best[0]:
                best = (chi2, popt, pcov)
    chi2, popt, pcov = best
    lo, hi = profile_ci(D, Q, se, popt)
    res = dict(
        C=popt[0],
        k=popt[1],
        beta=popt[2],
        beta_se=float(np.sqrt(pcov[2, 2])),
        beta_lo=lo,
        beta_hi=hi,
        chi2=chi2,
        dof=len(D) - 3,
        chi2_dof=chi2 / (len(D) - 3),
    )
    # exit speed exponent: weighted log-log slope of <v> (downward velocity per outlet particle)
    for name in ("v", "exit_speed", "phi", "v_movers"):
        m = g[name].mean().reindex(D).to_numpy()
        s = (g[name].std(ddof=1) / np.sqrt(g[name].count())).reindex(D).to_numpy()
        y = np.log(m)
        sy = np.maximum(s / m, 1e-6)
        A = np.vstack([np.ones_like(D), np.log(D)]).T
        Wt = 1 / sy**2
        cov = np.linalg.inv(A.T @ (A * Wt[:, None]))
        coef = cov @ (A.T @ (Wt * y))
        chi = float(np.sum(Wt * (A @ coef - y) ** 2))
        res[f"slope_{name}"] = coef[1]
        res[f"slope_{name}_ci"] = 1.96 * np.sqrt(cov[1, 1]) * max(1.0, np.sqrt(chi / (len(D) - 2)))
        res[f"{name}_by_D"] = dict(
            zip(D.astype(int).tolist(), np.round(m, 4).tolist(), strict=True)
        )
    res["Q_by_D"] = dict(zip(D.astype(int).tolist(), np.round(Q, 4).tolist(), strict=True))
    res["seQ_by_D"] = dict(zip(D.astype(int).tolist(), np.round(se, 4).tolist(), strict=True))
    ratio = (g.Q.mean() / g.vphiD.mean()).reindex(D).to_numpy()
    res["Q_over_vphiD"] = dict(
        zip(D.astype(int).tolist(), np.round(ratio, 3).tolist(), strict=True)
    )
    res["Q_over_vphiD_range"] = (float(ratio.min()), float(ratio.max()))
    half = (g.Q_first.mean() / g.Q_second.mean()).reindex(D).to_numpy()
    res["Q_first_over_second"] = (float(half.min()), float(half.max()))
    return res


def cmd_fit(a):
    import pandas as pd

    df = pd.concat([pd.read_csv(f) for f in a.files])
    out = {}
    for v, sub in df.groupby("variant"):
        for tag, s2 in sub.groupby("tag"):
            if s2.D.nunique() < 5:
                continue
            r = fit_variant(s2)
            out[f"{v}/{tag}"] = r
            print(
                f"== {v} [{tag}]  beta = {r['beta']:.3f} [{r['beta_lo']:.3f}, "
                f"{r['beta_hi']:.3f}]  C = {r['C']:.3f}  k = {r['k']:.2f}  "
                f"chi2/dof = {r['chi2']:.2f}/{r['dof']} = {r['chi2_dof']:.2f}"
            )
            print(
                f"   slope <v> {r['slope_v']:.3f} +- {r['slope_v_ci']:.3f}; "
                f"exit speed {r['slope_exit_speed']:.3f} +- {r['slope_exit_speed_ci']:.3f}; "
                f"phi {r['slope_phi']:.3f} +- {r['slope_phi_ci']:.3f}"
            )
            print(f"   Q        {r['Q_by_D']}")
            print(f"   <v>      {r['v_by_D']}")
            print(f"   phi      {r['phi_by_D']}")
            print(f"   exit spd {r['exit_speed_by_D']}")
            print(f"   Q/<v><phi>D {r['Q_over_vphiD']}")
            print(f"   Q first/second half {r['Q_first_over_second']}")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(out, fh, indent=1, default=float)


def cmd_snapshot(a):
    """Text map of one run's state after `steps` steps: '#' solid, '.' empty, 'o' a resting
    grain alone, a digit n a cell with a resting grain and n particles in all, a letter a cell
    of movers only ('a' one, 'b' two, ...). Every `every`-th row."""
    par = dict(DEFAULTS)
    par.update(dict(pa=a.pa, slide=a.slide, H=a.H))
    W = width_for(20)
    H = a.H
    solid, nb, mirror, outlet, inlet, centre = silo(H, W, a.D)
    rng = np.random.default_rng([a.seed, a.D, VARIANTS[a.variant], 38])
    occ = settled_fill(solid, par["density"], rng)
    lev = np.ones((H * W, 7), dtype=np.uint16)
    seed_rng(int(rng.integers(2**31 - 1)))
    st = np.zeros(12)
    pe = np.zeros(2, dtype=np.int64)
    run_steps(
        occ,
        lev,
        solid.ravel(),
        nb,
        mirror,
        outlet,
        inlet,
        centre,
        VARIANTS[a.variant],
        par["g"],
        par["p"],
        par["landing"],
        par["roughness"],
        par["pa"],
        0,
        par["g"] if par["slide"] else 0.0,
        a.steps,
        True,
        st,
        np.zeros(len(centre)),
        np.zeros(len(centre)),
        pe,
    )
    o = occ.reshape(H, W)
    print(
        f"{a.variant} D={a.D} seed={a.seed} pa={a.pa} slide={a.slide} after {a.steps} steps: "
        f"Q = {st[0] / a.steps:.3f} per step"
    )
    for r in range(0, H, a.every):
        line = ""
        for c in range(W):
            b = int(o[r, c])
            n = bin(b).count("1")
            if solid[r, c]:
                line += "#"
            elif b == 0:
                line += "."
            elif b == 1:
                line += "o"
            elif b & 1:
                line += str(min(n, 9))
            else:
                line += chr(ord("a") + min(n, 7) - 1)
        print(f"{r:4d} {line}")


def cmd_table(a):
    """The summary table: fits of the main sweep, sqrt(g) ratios against the 4x runs, the
    width and fill-height checks, and the cost ratios."""
    import pandas as pd

    B = a.dir
    main_ = pd.read_csv(f"{B}/accel_sweep_main.csv")
    for f in a.replace:
        # runs with a longer warm-up replace the (variant, D) cells of the main sweep they cover
        r = pd.read_csv(f)
        keys = set(zip(r.variant, r.D, strict=True))
        main_ = pd.concat(
            [main_[[k not in keys for k in zip(main_.variant, main_.D, strict=True)]], r]
        )
    main_.to_csv(f"{B}/accel_sweep_main_{a.name}.csv", index=False)
    four = pd.concat(
        [pd.read_csv(f"{B}/accel_sweep_g4_baseline.csv"), pd.read_csv(f"{B}/accel_sweep_pa4.csv")]
    )
    for f in a.four:
        r = pd.read_csv(f)
        keys = set(zip(r.variant, r.D, strict=True))
        four = pd.concat([four[[k not in keys for k in zip(four.variant, four.D, strict=True)]], r])
    cost = pd.read_csv(f"{B}/accel_cost.csv")
    piv = cost.pivot_table(index="rep", columns="variant", values="ns_per_cell")
    med = piv.div(piv["baseline"], axis=0).median()
    med = med / med["baseline"]
    extra = {}
    for tag in ("w102", "h240", "long", "slide", "sync"):
        try:
            extra[tag] = pd.read_csv(f"{B}/accel_sweep_{tag}.csv")
        except FileNotFoundError:
            pass
    rows = []
    fits = {}
    for v in ["baseline", "ladder", "ladder_flow", "speed2"]:
        r = fit_variant(main_[main_.variant == v])
        fits[v] = r
        m = main_[main_.variant == v].groupby("D").Q.mean()
        f4 = four[four.variant == v].groupby("D").Q.mean()
        ratio = (f4 / m.reindex(f4.index)).round(2).to_dict()
        v4 = four[four.variant == v].groupby("D").v.mean()
        vr = (v4 / main_[main_.variant == v].groupby("D").v.mean().reindex(v4.index)).round(2)
        row = dict(
            variant=v,
            beta=round(r["beta"], 3),
            beta_ci=f"[{r['beta_lo']:.3f}, {r['beta_hi']:.3f}]",
            C=round(r["C"], 3),
            k=round(r["k"], 2),
            chi2_dof=round(r["chi2_dof"], 2),
            slope_v=f"{r['slope_v']:.2f} +- {r['slope_v_ci']:.2f}",
            slope_exit=f"{r['slope_exit_speed']:.2f} +- {r['slope_exit_speed_ci']:.2f}",
            slope_phi=f"{r['slope_phi']:.2f} +- {r['slope_phi_ci']:.2f}",
            phi_3_20=f"{r['phi_by_D'][3]:.2f} -> {r['phi_by_D'][20]:.2f}",
            Q_over_vphiD=f"{r['Q_over_vphiD_range'][0]:.3f}-{r['Q_over_vphiD_range'][1]:.3f}",
            sqrtg_Q_ratio=ratio,
            sqrtg_v_ratio=vr.to_dict(),
            cost=round(med[v] / med["baseline"], 2) if v in med else None,
        )
        for tag, d in extra.items():
            s = d[d.variant == v]
            if len(s) and tag in ("w102", "h240"):
                D0 = int(s.D.iloc[0])
                row[f"{tag}_vs_main"] = round(s.Q.mean() / m[D0], 3)
        rows.append(row)
    df = pd.DataFrame(rows)
    pd.set_option("display.width", 250)
    pd.set_option("display.max_columns", 30)
    print(df.to_string(index=False))
    for v in ("ladder_sync", "sync_follow"):
        if v in med:
            print(f"cost {v}: {med[v] / med['baseline']:.2f}")
    for tag, d in extra.items():
        print(f"--- {tag}")
        cols = ["Q", "Q_first", "Q_second", "phi", "v", "exit_speed"]
        print(d.groupby(["variant", "D"])[cols].mean().round(3).to_string())
    half = main_.assign(r=main_.Q_first / main_.Q_second).pivot_table(
        index="D", columns="variant", values="r"
    )
    print("--- Q first half / second half of the window, main sweep as used")
    print(half.round(3).to_string())
    with open(f"{B}/accel_table_{a.name}.json", "w") as fh:
        json.dump(dict(rows=rows, fits=fits), fh, indent=1, default=str)
    df.to_csv(f"{B}/accel_table_{a.name}.csv", index=False)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("sweep")
    s.add_argument("--variants", default="baseline,ladder,ladder_flow,ladder_sync,speed2")
    s.add_argument("--D", default="3,4,5,6,8,10,12,14,17,20")
    s.add_argument("--seeds", type=int, default=5)
    s.add_argument("--warm", type=int, default=1000)
    s.add_argument("--steps", type=int, default=3000)
    s.add_argument("--H", type=int, default=160)
    s.add_argument("--W", type=int, default=None, help="default: 2.5 * 20 + 2 walls = 52")
    s.add_argument("--g", type=float, default=0.2)
    s.add_argument("--pa", type=float, default=0.2, help="p_a (ladder) or p_f (speed2)")
    s.add_argument("--density", type=float, default=1.0, help="grains per fluid cell")
    s.add_argument(
        "--inject",
        type=int,
        default=0,
        help="0: closed loop (leavers re-enter at the top); 1: constant head",
    )
    s.add_argument("--seed0", type=int, default=0)
    s.add_argument(
        "--slide",
        action="store_true",
        help="slope rule: resting grains that cannot fall slide into a free lower "
        "diagonal with probability g",
    )
    s.add_argument("--tag", default="main")
    s.add_argument("--out", required=True)
    s.set_defaults(fn=cmd_sweep)
    c = sub.add_parser("cost")
    c.add_argument("--variants", default="baseline,ladder,ladder_flow,ladder_sync,speed2")
    c.add_argument("--D", type=int, default=10)
    c.add_argument("--H", type=int, default=160)
    c.add_argument("--warm", type=int, default=200)
    c.add_argument("--steps", type=int, default=1000)
    c.add_argument("--reps", type=int, default=3)
    c.add_argument("--out", required=True)
    c.set_defaults(fn=cmd_cost)
    f = sub.add_parser("fit")
    f.add_argument("files", nargs="+")
    f.add_argument("--json", default=None)
    f.set_defaults(fn=cmd_fit)
    n = sub.add_parser("snapshot")
    n.add_argument("variant")
    n.add_argument("--D", type=int, default=10)
    n.add_argument("--steps", type=int, default=2000)
    n.add_argument("--seed", type=int, default=0)
    n.add_argument("--pa", type=float, default=0.2)
    n.add_argument("--H", type=int, default=160)
    n.add_argument("--slide", action="store_true")
    n.add_argument("--every", type=int, default=6)
    n.set_defaults(fn=cmd_snapshot)
    t = sub.add_parser("table")
    t.add_argument("--dir", default="results/benchmarks")
    t.add_argument(
        "--replace",
        nargs="*",
        default=[],
        help="sweeps with a longer warm-up that replace cells of the main sweep",
    )
    t.add_argument("--name", default="used", help="suffix of the merged table and outputs")
    t.add_argument(
        "--four",
        nargs="*",
        default=[],
        help="4x-acceleration sweeps that replace cells of the default ones",
    )
    t.set_defaults(fn=cmd_table)
    a = ap.parse_args(argv)
    a.fn(a)


if __name__ == "__main__":
    sys.exit(main())
