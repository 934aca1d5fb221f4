"""Bit-plane kernels, compiled once per rule set.

:func:`make_runner` returns a Numba function specialised for the rules a scene uses: gravity,
dissipation, friction, outlets and periodic wrap are compile-time constants, so a rule that is
off costs nothing. The kernel releases the GIL; the caller runs groups of replicas on separate
threads, one replica on one thread for its whole run, so a replica's result never depends on the
thread count or on which other replicas share its batch.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numba import njit

from .bitops import ONES, U0, bernoulli, neighbour_word, next_word, popcount

# kinds of random decisions; in "given decisions" mode (tests) they are read from an array
K_G2, K_G6, K_G1, K_SIDE, K_G0, K_G3, K_G5, K_H4, K_T4 = range(9)
K_CD, K_CT, K_CH, K_MU = 9, 10, 11, 12
K_ROUGH = 13  # + (i - 1) for direction i
N_KINDS = 19

#: steps between two checks for a permanent jam
JAM_CHECK_EVERY = 32


class Rules(NamedTuple):
    """Which parts of the step are compiled in (all are compile-time constants)."""

    gravity: bool
    collisions: bool
    dissipation: bool
    friction: bool
    walls_random: bool  # wall roughness strictly between 0 and 1
    outlets: bool
    periodic_y: bool
    periodic_x: bool
    given: bool = False  # random decisions read from an array (tests only)


@njit(inline="always", cache=True)
def _opp(i):
    return (i + 2) % 6 + 1


@njit(cache=True)
def _cell(plane, r, c):
    return (plane[c, r >> 6] >> np.uint64(r & 63)) & np.uint64(1)


@njit(cache=True)
def _neighbour_rc(r, c, d, h, w, per_y, per_x):
    """Neighbour of (r, c) in direction d as (row, col); (-1, -1) if off the grid."""
    even = (c & 1) == 0
    dr = 0
    dc = 0
    if d == 1:
        dr = -1
    elif d == 4:
        dr = 1
    elif d == 2:
        dc = 1
        dr = -1 if even else 0
    elif d == 3:
        dc = 1
        dr = 0 if even else 1
    elif d == 5:
        dc = -1
        dr = 0 if even else 1
    else:
        dc = -1
        dr = -1 if even else 0
    rr = r + dr
    cc = c + dc
    if per_y:
        rr = rr % h
    if per_x:
        cc = cc % w
    if rr < 0 or rr >= h or cc < 0 or cc >= w:
        return -1, -1
    return rr, cc


@njit(cache=True)
def jam_is_permanent(st, lk, wall, exits_r, exits_c, h, w):
    """True when no particle can ever leave again.

    A locked cell whose side neighbours on the left (5 or 6) and on the right (2 or 3) are walls
    or themselves permanently locked stays compressed for ever, so it never unlocks. The largest
    such set is found by peeling. If no particle lies in the region connected to the outlet
    without crossing walls or permanently locked cells, the outflow is zero for ever.
    """
    perm = np.zeros((h, w), dtype=np.uint8)
    for c in range(w):
        for r in range(h):
            if _cell(lk, r, c):
                perm[r, c] = 1
    changed = True
    while changed:
        changed = False
        for c in range(w):
            for r in range(h):
                if perm[r, c] == 0:
                    continue
                left = False
                right = False
                for d in (5, 6):
                    rr, cc = _neighbour_rc(r, c, d, h, w, False, False)
                    if rr >= 0 and (perm[rr, cc] or _cell(wall, rr, cc)):
                        left = True
                for d in (2, 3):
                    rr, cc = _neighbour_rc(r, c, d, h, w, False, False)
                    if rr >= 0 and (perm[rr, cc] or _cell(wall, rr, cc)):
                        right = True
                if not (left and right):
                    perm[r, c] = 0
                    changed = True
    seen = np.zeros((h, w), dtype=np.uint8)
    stack_r = np.empty(h * w, dtype=np.int64)
    stack_c = np.empty(h * w, dtype=np.int64)
    top = 0
    for j in range(exits_r.shape[0]):
        r = exits_r[j]
        c = exits_c[j]
        if perm[r, c] == 0 and seen[r, c] == 0:
            seen[r, c] = 1
            stack_r[top] = r
            stack_c[top] = c
            top += 1
    while top > 0:
        top -= 1
        r = stack_r[top]
        c = stack_c[top]
        for ch in range(7):
            if _cell(st[ch], r, c):
                return False
        for d in range(1, 7):
            rr, cc = _neighbour_rc(r, c, d, h, w, False, False)
            if rr < 0 or seen[rr, cc] or perm[rr, cc] or _cell(wall, rr, cc):
                continue
            seen[rr, cc] = 1
            stack_r[top] = rr
            stack_c[top] = cc
            top += 1
    return True


@njit(inline="always", cache=True)
def occupied(st, c, k):
    """Word of cells holding at least one particle."""
    return (
        st[0, c, k]
        | st[1, c, k]
        | st[2, c, k]
        | st[3, c, k]
        | st[4, c, k]
        | st[5, c, k]
        | st[6, c, k]
    )


@njit(inline="always", cache=True)
def draw(given, rng, dec, step, kind, c, k, t, bits, cand):
    """Bernoulli mask over ``cand``: from the generator, or read from ``dec`` in tests."""
    if given:
        return dec[step, kind, c, k] & cand, rng
    return bernoulli(rng, t, bits, cand)


@njit(inline="always", cache=True)
def coin(given, rng, dec, step, kind, c, k, cand):
    """Fair coin over ``cand`` (one random word)."""
    if given:
        return dec[step, kind, c, k] & cand, rng
    if cand == U0:
        return U0, rng
    r, rng = next_word(rng)
    return r & cand, rng


def _source_hash() -> int:
    h = hashlib.sha256()
    for name in ("kernels.py", "bitops.py"):
        h.update((Path(__file__).parent / name).read_bytes())
    return int.from_bytes(h.digest()[:7], "little")


_SOURCE_HASH = _source_hash()


@njit(inline="always", cache=True)
def local_rules(GRAV, COLL, DISS, FRIC, GIVEN, st, lk, rng, dec, step, h, w, nw, bits, tg, tp,
                t3):  # fmt: skip
    """Gravity then collisions, cell by cell (64 cells per word); skips empty words."""
    for c in range(w):
        for k in range(nw):
            n0 = st[0, c, k]
            n1 = st[1, c, k]
            n2 = st[2, c, k]
            n3 = st[3, c, k]
            n4 = st[4, c, k]
            n5 = st[5, c, k]
            n6 = st[6, c, k]
            if (n0 | n1 | n2 | n3 | n4 | n5 | n6) == U0:
                continue
            mob = ONES
            if FRIC:
                mob = ~lk[c, k]
            if GRAV:
                w2, rng = draw(GIVEN, rng, dec, step, K_G2, c, k, tg, bits, n2 & ~n3 & mob)
                w6, rng = draw(GIVEN, rng, dec, step, K_G6, c, k, tg, bits, n6 & ~n5 & mob)
                w1, rng = draw(GIVEN, rng, dec, step, K_G1, c, k, tg, bits, n1 & mob)
                side, rng = coin(GIVEN, rng, dec, step, K_SIDE, c, k, w1)
                m12 = side & ~n2
                m16 = w1 & ~side & ~n6
                free4 = ~n4 & mob
                w0, rng = draw(GIVEN, rng, dec, step, K_G0, c, k, tg, bits, n0 & free4)
                w3, rng = draw(GIVEN, rng, dec, step, K_G3, c, k, tg, bits, n3 & free4)
                w5, rng = draw(GIVEN, rng, dec, step, K_G5, c, k, tg, bits, n5 & free4)
                multi = (w0 & w3) | (w0 & w5) | (w3 & w5)
                if multi != U0:
                    hh, rng = coin(GIVEN, rng, dec, step, K_H4, c, k, multi)
                    all3 = w0 & w3 & w5
                    tt, rng = draw(GIVEN, rng, dec, step, K_T4, c, k, t3, bits, all3)
                    s0 = (
                        (w0 & ~w3 & ~w5) | (w0 & w3 & ~w5 & hh) | (w0 & w5 & ~w3 & hh) | (all3 & tt)
                    )
                    s3 = (
                        (w3 & ~w0 & ~w5)
                        | (w0 & w3 & ~w5 & ~hh)
                        | (w3 & w5 & ~w0 & hh)
                        | (all3 & ~tt & hh)
                    )
                    s5 = (w0 | w3 | w5) & ~s0 & ~s3
                else:
                    s0 = w0
                    s3 = w3
                    s5 = w5
                n0 = n0 & ~s0
                n1 = n1 & ~(m12 | m16)
                n2 = (n2 & ~w2) | m12
                n3 = (n3 & ~s3) | w2
                n4 = n4 | s0 | s3 | s5
                n5 = (n5 & ~s5) | w6
                n6 = (n6 & ~w6) | m16
            if COLL:
                # head-on pairs alone (rest channel either way)
                ho1 = n1 & n4 & ~(n2 | n3 | n5 | n6)
                ho2 = n2 & n5 & ~(n1 | n3 | n4 | n6)
                ho3 = n3 & n6 & ~(n1 | n2 | n4 | n5)
                # symmetric triples alone
                tr1 = n1 & n3 & n5 & ~(n2 | n4 | n6)
                tr2 = n2 & n4 & n6 & ~(n1 | n3 | n5)
                ho = (ho1 | ho2 | ho3) & mob
                tr = (tr1 | tr2) & mob
                pairs = U0
                p1 = p2 = p3 = p4 = p5 = p6 = U0
                if DISS:
                    # pairs {i, i+2} alone with the rest channel free -> {i+1, rest}
                    free = ~n0 & mob
                    p1 = n1 & n3 & ~(n2 | n4 | n5 | n6) & free
                    p2 = n2 & n4 & ~(n1 | n3 | n5 | n6) & free
                    p3 = n3 & n5 & ~(n1 | n2 | n4 | n6) & free
                    p4 = n4 & n6 & ~(n1 | n2 | n3 | n5) & free
                    p5 = n5 & n1 & ~(n2 | n3 | n4 | n6) & free
                    p6 = n6 & n2 & ~(n1 | n3 | n4 | n5) & free
                    pairs = p1 | p2 | p3 | p4 | p5 | p6
                e1 = ho | tr | pairs
                if e1 != U0:
                    if DISS:
                        dd, rng = draw(GIVEN, rng, dec, step, K_CD, c, k, tp, bits, pairs | tr)
                    else:
                        dd = U0
                    tdis = tr & dd & ~n0
                    three = ho | tdis
                    ax1, rng = draw(GIVEN, rng, dec, step, K_CT, c, k, t3, bits, three)
                    hh, rng = coin(GIVEN, rng, dec, step, K_CH, c, k, three & ~ax1)
                    ax2 = three & ~ax1 & hh
                    ax3 = three & ~ax1 & ~hh
                    trot = tr & ~dd
                    pd = pairs & dd
                    changed = ho | trot | tdis | pd
                    keep = ~changed
                    a1 = ax1
                    a2 = ax2
                    a3 = ax3
                    n1 = (n1 & keep) | a1 | (trot & tr2) | (p6 & dd)
                    n2 = (n2 & keep) | a2 | (trot & tr1) | (p1 & dd)
                    n3 = (n3 & keep) | a3 | (trot & tr2) | (p2 & dd)
                    n4 = (n4 & keep) | a1 | (trot & tr1) | (p3 & dd)
                    n5 = (n5 & keep) | a2 | (trot & tr2) | (p4 & dd)
                    n6 = (n6 & keep) | a3 | (trot & tr1) | (p5 & dd)
                    n0 = n0 | tdis | pd
            st[0, c, k] = n0
            st[1, c, k] = n1
            st[2, c, k] = n2
            st[3, c, k] = n3
            st[4, c, k] = n4
            st[5, c, k] = n5
            st[6, c, k] = n6
    return rng


@njit(inline="always", cache=True)
def friction(PER_Y, GIVEN, st, lk, wall, region, rng, dec, step, h, w, nw, bits, tmu, k0, k1,
             yl, yr, comp):  # fmt: skip
    """Lock compressed cells of the friction region (prob. mu); unlock uncompressed ones.

    Only words ``k0 .. k1 - 1`` are swept: the band of rows that holds the friction region and
    every chain that can reach it (a chain across W columns moves at most W / 2 rows), so the
    result is exact. Returns the new random state.
    """
    # L sweep, left to right: yl[c] = solid-or-L of column c
    for c in range(w):
        for k in range(k0, k1):
            occ = occupied(st, c, k)
            left = neighbour_word(yl, 5, c, k, w, nw, h, PER_Y, False) | neighbour_word(
                yl, 6, c, k, w, nw, h, PER_Y, False
            )
            comp[c, k] = occ & left
        for k in range(k0, k1):
            yl[c, k] = wall[c, k] | lk[c, k] | comp[c, k]
    # R sweep, right to left; compressed = L and R
    for c in range(w - 1, -1, -1):
        for k in range(k0, k1):
            occ = occupied(st, c, k)
            right = neighbour_word(yr, 2, c, k, w, nw, h, PER_Y, False) | neighbour_word(
                yr, 3, c, k, w, nw, h, PER_Y, False
            )
            rr = occ & right
            yr[c, k] = wall[c, k] | lk[c, k] | rr
            comp[c, k] &= rr
    for c in range(w):
        for k in range(k0, k1):
            cp = comp[c, k]
            old = lk[c, k]
            new, rng = draw(GIVEN, rng, dec, step, K_MU, c, k, tmu, bits, cp & ~old & region[c, k])
            lk[c, k] = (old & cp) | new
    return rng


@njit(inline="always", cache=True)
def stream(FRIC, WRAND, OUT, PER_Y, PER_X, GIVEN, st, nxt, lk, nbwall, exitm, wp_start, wp_i,
           wp_o, wp_mask, rng, dec, step, h, w, nw, valid, bits, trough, mov, blocked, mc,
           mirrored, nbl):  # fmt: skip
    """Move every free particle; reflect those blocked by walls or locked cells.

    ``wp_*`` list, for each word (``c * nw + k``), the mirror pairs (i -> o, cells) present in it.
    Returns (particles that left the grid, new random state).
    """
    out = 0
    for c in range(w):
        for k in range(nw):
            if occupied(st, c, k) == U0:
                for i in range(7):
                    nxt[i, c, k] = U0
                    mov[i, c, k] = U0
                continue
            frozen = U0
            if FRIC:
                frozen = lk[c, k]
                nbl[1] = neighbour_word(lk, 1, c, k, w, nw, h, PER_Y, PER_X)
                nbl[2] = neighbour_word(lk, 2, c, k, w, nw, h, PER_Y, PER_X)
                nbl[3] = neighbour_word(lk, 3, c, k, w, nw, h, PER_Y, PER_X)
                nbl[4] = neighbour_word(lk, 4, c, k, w, nw, h, PER_Y, PER_X)
                nbl[5] = neighbour_word(lk, 5, c, k, w, nw, h, PER_Y, PER_X)
                nbl[6] = neighbour_word(lk, 6, c, k, w, nw, h, PER_Y, PER_X)
            nxt[0, c, k] = st[0, c, k]
            anyblk = U0
            for i in range(1, 7):
                a = st[i, c, k]
                src = a & ~frozen
                hard = nbwall[i, c, k]
                if FRIC:
                    hard |= nbl[i]
                blk = src & hard
                mv = src & ~hard
                mov[i, c, k] = mv
                if OUT:
                    out += popcount(mv & exitm[i, c, k])
                nxt[i, c, k] = a & frozen
                blocked[i] = blk
                anyblk |= blk
            if anyblk == U0:
                continue
            # mirror candidates: blocked by a wall (not a lock) and not chosen to bounce
            for i in range(1, 7):
                bwall = blocked[i] & nbwall[i, c, k]
                if WRAND:
                    bounce, rng = draw(GIVEN, rng, dec, step, K_ROUGH + i - 1, c, k, trough, bits,
                                       bwall)  # fmt: skip
                elif trough > 0:
                    bounce = bwall
                else:
                    bounce = U0
                mc[i] = bwall & ~bounce
                mirrored[i] = U0
            word = c * nw + k
            for j in range(wp_start[word], wp_start[word + 1]):
                i = wp_i[j]
                o = wp_o[j]
                cand = mc[i] & wp_mask[j]
                if cand == U0:
                    continue
                q = _opp(o)
                ok = cand & ~(blocked[q] & ~mc[q])  # not where the partner bounces into o
                nxt[o, c, k] |= ok
                mirrored[i] |= ok
            for i in range(1, 7):
                nxt[_opp(i), c, k] |= blocked[i] & ~mirrored[i]
    for c in range(w):
        for k in range(nw):
            vk = valid[c, k]
            nxt[1, c, k] |= neighbour_word(mov[1], 4, c, k, w, nw, h, PER_Y, PER_X) & vk
            nxt[2, c, k] |= neighbour_word(mov[2], 5, c, k, w, nw, h, PER_Y, PER_X) & vk
            nxt[3, c, k] |= neighbour_word(mov[3], 6, c, k, w, nw, h, PER_Y, PER_X) & vk
            nxt[4, c, k] |= neighbour_word(mov[4], 1, c, k, w, nw, h, PER_Y, PER_X) & vk
            nxt[5, c, k] |= neighbour_word(mov[5], 2, c, k, w, nw, h, PER_Y, PER_X) & vk
            nxt[6, c, k] |= neighbour_word(mov[6], 3, c, k, w, nw, h, PER_Y, PER_X) & vk
    return out, rng


@njit(cache=True)
def count(st, ch0, ch1):
    """Particles in channels ``ch0`` .. ``ch1 - 1`` of a state."""
    n = 0
    for ch in range(ch0, ch1):
        for c in range(st.shape[1]):
            for k in range(st.shape[2]):
                n += popcount(st[ch, c, k])
    return n


@njit(cache=True)
def _store_occ(st, dest):
    """Occupied-cell plane of a state."""
    for c in range(st.shape[1]):
        for k in range(st.shape[2]):
            dest[c, k] = occupied(st, c, k)


@njit(cache=True)
def _store_rows(st, dest, h):
    """Number of particles in each row of a state."""
    for r in range(h):
        dest[r] = 0
    for ch in range(7):
        for c in range(st.shape[1]):
            for k in range(st.shape[2]):
                x = st[ch, c, k]
                b = 0
                while x != U0:
                    if x & np.uint64(1):
                        dest[64 * k + b] += 1
                    x >>= np.uint64(1)
                    b += 1


@functools.cache
def make_runner(rules: Rules):
    """Compile (or load from Numba's cache) the run function for one rule set.

    The flags are captured as constants, so Numba folds every disabled branch away; the
    source hash is captured too so that a cached kernel is never reused after an edit of the
    kernel sources (Numba only watches the file of the cached function itself).
    """
    GRAV = rules.gravity
    COLL = rules.collisions
    DISS = rules.dissipation
    FRIC = rules.friction
    WRAND = rules.walls_random
    OUT = rules.outlets
    PER_Y = rules.periodic_y
    PER_X = rules.periodic_x
    GIVEN = rules.given
    SOURCE = _SOURCE_HASH

    @njit(nogil=True, cache=True)
    def run(states, locks, rngs, dec, wall, valid, region, nbwall, exitm, wp_start, wp_i, wp_o,
            wp_mask, exits_r, exits_c, fr_k0, fr_k1, h, step0, nsteps, total_steps, bits, tg, tp, t3, tmu,
            trough, record_every, rec_step, rec_out, rec_part, rec_mov, n_rec, acc,
            snap_every, snaps, occ_every, occs, rows_every, rows,
            stopped, stop_step, exits, last_exit):  # fmt: skip
        """Advance every replica from step ``step0`` by ``nsteps`` steps (or until it stops).

        Per-replica counters (``n_rec``, ``acc``, ``stopped``, ``stop_step``, ``exits``,
        ``last_exit``) carry over between calls, so a long run can be done in chunks.
        """
        if SOURCE < 0:  # never true: ties the compiled kernel to the source version
            return
        n_rep = states.shape[0]
        w = states.shape[2]
        nw = states.shape[3]
        for rep in range(n_rep):
            if stopped[rep]:
                continue
            st = states[rep]
            lk = locks[rep]
            rng = rngs[rep]
            nbl = np.zeros(7, dtype=np.uint64)
            nxt = np.zeros_like(st)
            mov = np.zeros_like(st)
            yl = np.zeros((w, nw), dtype=np.uint64)
            yr = np.zeros((w, nw), dtype=np.uint64)
            comp = np.zeros((w, nw), dtype=np.uint64)
            blocked = np.zeros(7, dtype=np.uint64)
            mc = np.zeros(7, dtype=np.uint64)
            mirrored = np.zeros(7, dtype=np.uint64)
            particles = count(st, 0, 7)
            acc_out = acc[rep]
            total_out = exits[rep]
            last = last_exit[rep]
            nr = n_rec[rep]
            if step0 == 0:
                if snap_every > 0:
                    snaps[rep, 0, :7] = st
                    snaps[rep, 0, 7] = lk
                if occ_every > 0:
                    _store_occ(st, occs[rep, 0])
                if rows_every > 0:
                    _store_rows(st, rows[rep, 0], h)
            done = step0 + nsteps
            for step in range(step0 + 1, step0 + nsteps + 1):
                if GRAV or COLL:
                    rng = local_rules(GRAV, COLL, DISS, FRIC, GIVEN, st, lk, rng, dec, step - 1, h, w,
                                nw, bits, tg, tp, t3)  # fmt: skip
                if FRIC:
                    rng = friction(PER_Y, GIVEN, st, lk, wall, region, rng, dec, step - 1, h, w, nw,
                             bits, tmu, fr_k0, fr_k1, yl, yr, comp)  # fmt: skip
                o, rng = stream(FRIC, WRAND, OUT, PER_Y, PER_X, GIVEN, st, nxt, lk, nbwall, exitm,
                                wp_start, wp_i, wp_o, wp_mask, rng, dec, step - 1, h, w, nw,
                                valid, bits, trough, mov, blocked, mc, mirrored, nbl)  # fmt: skip
                for ch in range(7):
                    for c in range(w):
                        for k in range(nw):
                            st[ch, c, k] = nxt[ch, c, k]
                if OUT and o > 0:
                    particles -= o
                    total_out += o
                    acc_out += o
                    last = step
                stop = False
                if OUT:
                    if particles == 0:
                        stop = True
                    elif FRIC and step % JAM_CHECK_EVERY == 0 and step - last >= JAM_CHECK_EVERY:
                        stop = jam_is_permanent(st, lk, wall, exits_r, exits_c, h, w)
                if record_every > 0 and (step % record_every == 0 or (stop and step < total_steps)):
                    rec_step[rep, nr] = step
                    rec_out[rep, nr] = acc_out
                    moving = count(st, 1, 7)
                    rec_part[rep, nr] = moving + count(st, 0, 1)
                    rec_mov[rep, nr] = moving
                    acc_out = 0
                    nr += 1
                if snap_every > 0 and step % snap_every == 0:
                    j = step // snap_every
                    snaps[rep, j, :7] = st
                    snaps[rep, j, 7] = lk
                if occ_every > 0 and step % occ_every == 0:
                    _store_occ(st, occs[rep, step // occ_every])
                if rows_every > 0 and step % rows_every == 0:
                    _store_rows(st, rows[rep, step // rows_every], h)
                if stop:
                    done = step
                    stopped[rep] = 1
                    break
            if stopped[rep] and snap_every > 0:
                for j in range(done // snap_every + 1, snaps.shape[1]):
                    snaps[rep, j, :7] = st
                    snaps[rep, j, 7] = lk
            rngs[rep] = rng
            n_rec[rep] = nr
            acc[rep] = acc_out
            stop_step[rep] = done
            exits[rep] = total_out
            last_exit[rep] = last

    return run

    return run
