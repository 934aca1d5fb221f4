"""Bit-plane kernels: one source for every rule set, compiled shared or per rule set.

The rule set is an argument of :func:`run` and of every phase. Given as :class:`Rules` (a
NamedTuple of booleans) it is an ordinary value: a rule that is off is skipped by a test of its
flag (once per word or once per step, never per cell) and draws no random bits, and one
compiled kernel serves every rule set (the tests use it: one compile for the whole suite).
Given as :class:`FixedRules` its flags are part of the argument's *type*, so Numba compiles
:func:`run` for that rule set alone, every test of a flag is a constant and folded away, and
the compiled kernel is cached as a signature of its own (the engine's default: the light
scenes run 1.2-1.6x faster than on the shared kernel, and a rule set compiles in less time
than the shared kernel; docs/performance.md). A phase whose rule is off is not even typed
there: :func:`step` and :func:`run` call friction, landing, the jam check and the inlet through
``_if_*`` overloads that resolve to nothing for such a type. The two are the same source and
give the same runs bit for bit (``tests/test_fixed_rules.py``).
Each phase of a step (:func:`local_rules`, :func:`friction`, :func:`land`, :func:`stream`) is a
function of its own, compiled once and linked into :func:`run`, the one entry point and the
one function cached on disk; :func:`step` calls them in order and
:func:`run` loops over replicas and steps. The kernel releases the GIL; the caller runs groups
of replicas on separate threads, one replica on one thread for its whole run, so a replica's
result never depends on the thread count or on which other replicas share its batch.

Arguments are a few NamedTuples: :class:`State` (planes, locks, random state), :class:`Static`
(padded geometry), :class:`Thresholds` (realised probabilities), :class:`Records` (what is
recorded and where), :class:`Counters` (per-replica bookkeeping) and :class:`Work` (scratch,
allocated by the caller: nothing in a run allocates or counts references). To add a rule: a
field of :class:`Rules`, its probability in :class:`Thresholds` (and a pool ``Q_*`` and a
decision kind ``K_*`` if it draws), and one phase function called from :func:`step` through
an ``_if_*`` overload of its own (as ``_if_land``); random
decisions go through :func:`decide` / :func:`decide6`, which also serve the tests' given
decisions.

Inside a run the planes are *padded*: a guard column on each side and a guard word above and
below each column, flattened to one vector per plane (word ``(c, k)`` at index
``(c + 1) * (NW + 2) + k + 1``). Every neighbour is then a fixed offset and a shift, with no
bounds checks; guards read as empty, or hold the wrapped rows and columns of a periodic scene
(see :func:`set_ghosts`). The engine's interface stays the unpadded ``(W, NW)`` planes.
"""

from __future__ import annotations

import fcntl
import hashlib
import inspect
import warnings
from contextlib import contextmanager, nullcontext
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numba import njit, typeof, types
from numba.core import config as numba_config
from numba.core.compiler_lock import global_compiler_lock
from numba.core.datamodel import models
from numba.core.registry import cpu_target
from numba.core.typing.templates import AttributeTemplate
from numba.extending import (
    NativeValue,
    infer_getattr,
    lower_getattr_generic,
    overload,
    register_model,
    typeof_impl,
    unbox,
)

try:  # Numba internals: checked by cache_hooks_missing, with a fallback to the plain cache
    from numba.core.caching import FunctionCache
except ImportError:  # pragma: no cover - a Numba release that moved it
    FunctionCache = object

from lga.engine.bitops import ONES, U0, U1, U64, dn, next_word, popcount, take, take6, tsc, up
from lga.model.lattice import neighbour_offset

# kinds of random decisions; in "given decisions" mode (tests) they are read from an array
K_G2, K_G6, K_G1, K_G0, K_G3, K_G5, K_SIDE, K_H4, K_T4 = range(9)  # gravity: six in a row
K_CD, K_CT, K_CH, K_MU = 9, 10, 11, 12
K_ROUGH = 13  # + (i - 1) for direction i
K_LAND = 19  # + (i - 1): the particle in channel i wants to stop on a resting grain
K_PICK = 25  # + (k - 2): the k-th wanting particle of a cell replaces the choice (k = 2..6)
K_LOAD = 30  # a compressed cell under load locks (given mode: the decision for loaded cells)
N_KINDS = 31

# Bernoulli-bit pools (one per probability), see bitops.take
Q_G, Q_P, Q_THIRD, Q_HALF, Q_MU, Q_ROUGH = range(6)
Q_LAND, Q_QUARTER, Q_FIFTH, Q_SIXTH = range(6, 10)
Q_LOAD = 10  # uniform `bits`-bit integers for the load-dependent lock (not Bernoulli bits)
#: per replica: the SplitMix64 state, then (bits, count) of each pool
RNG_WORDS = 1 + 2 * 11

#: steps between two checks for a permanent jam
JAM_CHECK_EVERY = 32

#: phases timed by :func:`step` when it is given a ``ticks`` array (benchmarks/phases.py)
PHASES = ("local rules", "friction", "landing", "streaming", "bookkeeping")

# per-word flags of the static geometry (padded uint8 plane)
F_WALL = np.uint8(1)  # some cell of the word has a wall neighbour
F_EXIT = np.uint8(2)  # some cell of the word opens off the grid


class Rules(NamedTuple):
    """Which parts of the step run. A rule that is off draws no random bits."""

    gravity: bool
    collisions: bool
    dissipation: bool
    friction: bool
    walls_random: bool  # wall roughness strictly between 0 and 1
    outlets: bool
    periodic_y: bool
    periodic_x: bool
    landing: bool = False  # rest-particle exclusion (gravity needs room; movers land)
    given: bool = False  # random decisions read from an array (tests only)
    recirculate: bool = False  # particles that leave re-enter at the inlet; clogs are broken
    load: bool = False  # the lock probability of a compressed cell grows with the load above it
    quiet: bool = False  # skip quiet words (no mover near, no grain that can fall): :func:`flags`


class FixedRules:
    """A rule set whose flags are compile-time constants of :func:`run` (see the module's
    docstring): ``rules.friction`` inside the kernel is then a constant, not a load and a test.
    Each distinct rule set is a compile of its own (and one entry of the kernel's disk cache)."""

    __slots__ = ("rules",)

    def __init__(self, rules: Rules):
        self.rules = Rules(*(bool(v) for v in rules))

    def __repr__(self) -> str:
        return f"FixedRules({self.rules})"


class FixedRulesType(types.Type):
    """Numba's type of a :class:`FixedRules`: the flags are the type (its name spells them, in
    the order of :class:`Rules`), so the compiled code holds them as constants."""

    def __init__(self, values):
        self.values = tuple(bool(v) for v in values)
        super().__init__(name="FixedRules(" + "".join("1" if v else "0" for v in self.values) + ")")


@typeof_impl.register(FixedRules)
def _typeof_fixed_rules(val, c):
    return FixedRulesType(val.rules)


# the value carries nothing: a null pointer is passed, every attribute is a constant of the type
register_model(FixedRulesType)(models.OpaqueModel)


@unbox(FixedRulesType)
def _unbox_fixed_rules(typ, obj, c):
    return NativeValue(c.context.get_constant_null(typ))


@infer_getattr
class _FixedRulesAttributes(AttributeTemplate):
    key = FixedRulesType

    def generic_resolve(self, typ, attr):
        if attr in Rules._fields:  # a literal: calls taking it compile for the value
            return types.BooleanLiteral(typ.values[Rules._fields.index(attr)])
        return None


@lower_getattr_generic(FixedRulesType)
def _fixed_rules_attribute(context, builder, typ, value, attr):
    return context.get_constant(types.boolean, typ.values[Rules._fields.index(attr)])


def _off(rules, flag: str) -> bool:
    """At typing time: whether ``rules`` is a :class:`FixedRules` type with ``flag`` off. A
    phase called through one of the ``_if_*`` functions below is then neither typed nor
    compiled (Numba types a branch on a constant flag all the same, and so compiles every
    function called in it): the light scenes' kernels compile without the code of the rules
    they do not use."""
    return isinstance(rules, FixedRulesType) and not rules.values[Rules._fields.index(flag)]


class Thresholds(NamedTuple):
    """Realised probabilities ``t / 2**bits`` of every decision (integers ``t``)."""

    bits: int
    half: int  # 1/2, a fair coin
    third: int  # 1/3
    quarter: int  # 1/4, 1/5, 1/6: the uniform choice among landing particles
    fifth: int
    sixth: int
    g: int
    p: int
    mu: int
    roughness: int
    landing: int
    #: load-dependent lock (rules.load): a compressed cell with ``W >= load_from`` particles
    #: above it in its column locks with probability ``load_t[min(W, len - 1)] / 2**bits``;
    #: below ``load_from`` with ``mu`` (docs/model.md, friction)
    load_from: int = 0
    load_t: np.ndarray = np.zeros(1, dtype=np.int64)


class Static(NamedTuple):
    """The padded static planes of a geometry (built once per geometry by the engine)."""

    h: int  # rows
    wall: np.ndarray  # uint64 (size,): wall cells
    opn: np.ndarray  # uint64 (size,): fluid cells of the grid
    region: np.ndarray  # uint64 (size,): cells that may lock by friction
    flags: np.ndarray  # uint8 (size,): F_WALL, F_EXIT per word
    nbwall: np.ndarray  # uint64 (7, size): neighbour in direction d is a wall
    exitm: np.ndarray  # uint64 (7, size): the cell opens off the grid in direction d
    valid: np.ndarray  # uint64 (W, NW), unpadded: rows < H
    wp_start: np.ndarray  # int64 (W * NW + 1,): mirror pairs of word c * NW + k ...
    wp: np.ndarray  # uint64 (n, 4): ... are wp[wp_start[j]:wp_start[j + 1]] = (i, o, opp o, cells)
    exits_r: np.ndarray  # int64: outlet cells
    exits_c: np.ndarray
    fr_k0: int  # words fr_k0 .. fr_k1 - 1 hold the friction band
    fr_k1: int
    inlet_r: np.ndarray  # int64: cells where particles re-enter (recirculation)
    inlet_c: np.ndarray


class State(NamedTuple):
    """Per replica: channel planes (R, 7, W, NW), locks (R, W, NW), random state (R, RNG_WORDS)."""

    planes: np.ndarray
    locks: np.ndarray
    rngs: np.ndarray


class Records(NamedTuple):
    """What is recorded (intervals, 0 = off) and where; the arrays are per replica."""

    record_every: int
    rec: np.ndarray  # int64 (R, 4, n): step, outflow, particles, moving
    snap_every: int
    snaps: np.ndarray  # uint64 (R, S, 8, W, NW): channels and locks
    occ_every: int
    occs: np.ndarray  # uint64 (R, n, W, NW)
    rows_every: int
    rows: np.ndarray  # int32 (R, n, H)
    clog_steps: int  # recirculation: no exit for this many steps is a clog, then broken
    aval: np.ndarray  # int64 (R, 4, M): size, last exit, break step, first exit after it


class Counters(NamedTuple):
    """Per-replica bookkeeping, carried over between the chunks of a long run."""

    n_rec: np.ndarray  # int64 (R,): records written
    acc: np.ndarray  # int64 (R,): outflow since the last record
    stopped: np.ndarray  # uint8 (R,)
    stop_step: np.ndarray  # int64 (R,)
    exits: np.ndarray  # int64 (R,)
    last_exit: np.ndarray  # int64 (R,)
    n_aval: np.ndarray  # int64 (R,): clogs broken (avalanches recorded)
    aval_acc: np.ndarray  # int64 (R,): exits since the last clog
    quiet_from: np.ndarray  # int64 (R,): last exit or clog break, whichever is later
    pending: np.ndarray  # int64 (R,): left particles not yet placed at a full inlet


class Work(NamedTuple):
    """Scratch of a group of replicas, reused replica by replica (:func:`new_work`; padded
    planes of size ``(W + 2) * (NW + 2)``)."""

    buf: np.ndarray  # uint64 (2, 7, size): the state before and after a step
    L: np.ndarray  # uint64 (size,): locks
    lcol: np.ndarray  # uint64 (W + 2,): union of each column's locks
    pool: np.ndarray  # uint64 (RNG_WORDS - 1,): Bernoulli-bit pools
    yl: np.ndarray  # uint64 (size,): friction sweeps
    yr: np.ndarray
    comp: np.ndarray
    lr: np.ndarray  # uint64 (size,): new rest particles of the landing pass
    scr: np.ndarray  # uint64 (4, 7): streaming scratch
    perm: np.ndarray  # uint8 (H, W), seen, stack_r, stack_c: the permanent-jam check's scratch
    seen: np.ndarray
    stack_r: np.ndarray  # int64 (H * W,)
    stack_c: np.ndarray
    act: np.ndarray  # uint8 (2, size): word flags of the state in each half of buf (:func:`flags`)
    qt: np.ndarray  # uint8 (size,): quiet words of the current step (:func:`local_rules`)


def _source_hash() -> str:
    h = hashlib.sha256()
    for name in ("kernels.py", "bitops.py"):
        h.update((Path(__file__).parent / name).read_bytes())
    return h.hexdigest()[:16]


_SOURCE_HASH = _source_hash()


#: the parts of Numba's cache that :class:`_SourceCache` overrides or calls, with the
#: parameters it relies on (Numba 0.60-0.68; tests/test_engine.py fails naming a change)
CACHE_HOOKS = {
    "_index_key": ("self", "sig", "codegen"),
    "load_overload": ("self", "sig", "target_context"),
    "save_overload": ("self", "sig", "data"),
    "flush": ("self",),
}


def cache_hooks_missing() -> str | None:
    """What of Numba's internals :class:`_SourceCache` relies on is missing or changed (None:
    everything is as expected). When something is, the kernels fall back to Numba's plain
    cache (:func:`kernel`)."""
    if FunctionCache is object:
        return "numba.core.caching.FunctionCache cannot be imported"
    for name, params in CACHE_HOOKS.items():
        fn = getattr(FunctionCache, name, None)
        if fn is None:
            return f"numba.core.caching.FunctionCache.{name} is gone"
        got = tuple(inspect.signature(fn).parameters)
        if got != params:
            return f"FunctionCache.{name} takes {got}, expected {params}"
    if not callable(getattr(cpu_target.typing_context, "refresh", None)):
        return "numba.core.registry.cpu_target.typing_context.refresh is gone"
    return None


_CACHE_HOOKS_MISSING = cache_hooks_missing()


class _SourceCache(FunctionCache):
    """Numba's on-disk cache with the hash of kernels.py and bitops.py in the key.

    Numba checks only the file of the cached function itself; a kernel compiled against an
    older bitops.py (whose helpers it has inlined) would otherwise be loaded again.
    """

    def _index_key(self, sig, codegen):
        return (*super()._index_key(sig, codegen), _SOURCE_HASH)

    def load_overload(self, sig, target_context):
        # Numba refreshes the target context here, before the typing context. When that is the
        # first refresh of a process, the typing context ends up trying seven overload templates
        # of `getitem`/`setitem` (typed dict, list, unicode, ...) before the array template at
        # every array index: 21,652 template calls instead of 2,364 in a cold compile of `run`,
        # 0.7 s. Refreshing the typing context first keeps the usual order (the same order a
        # function without a cache gets); when nothing is new the refresh costs nothing.
        cpu_target.typing_context.refresh()
        try:
            return super().load_overload(sig, target_context)
        except Exception as err:  # an empty or damaged index or data file: compile again
            self._drop(err)
            return None

    def save_overload(self, sig, data):
        try:
            super().save_overload(sig, data)
        except Exception as err:  # the index was damaged after it was read: start it anew
            self._drop(err)
            super().save_overload(sig, data)

    def _drop(self, err: Exception) -> None:
        """Replace an unreadable cache index of this function by an empty one (Numba's own
        flush), saying so: the kernel is compiled again and its new entry saved."""
        warnings.warn(
            f"lga: unreadable kernel cache in {self.cache_path} ({type(err).__name__}: {err}); "
            "compiling again",
            RuntimeWarning,
            stacklevel=2,
        )
        self.flush()


def kernel(fn=None, *, entry=False, **options):
    """``njit(**options)`` for the kernels' functions.

    Only an entry point (``entry=True``: :func:`run`) is called from Python: it has a CPython
    wrapper (no C one) and is cached on disk with :class:`_SourceCache` (or Numba's plain
    cache, with a warning, when :func:`cache_hooks_missing` finds its internals changed). The
    other functions are called from compiled code only: no wrappers (their unboxing of every
    field of the NamedTuple arguments is a large part of a cold compile) and no cache entry of
    their own (an entry point's cached machine code holds its callees, so theirs would never be
    read; writing them took about 0.6 s of a cold compile).
    """
    options = {"no_cfunc_wrapper": True, **options}
    if not entry:
        options["no_cpython_wrapper"] = True

    def wrap(f):
        d = njit(cache=entry, **options)(f)
        if entry:
            if _CACHE_HOOKS_MISSING is None and hasattr(d, "_cache"):
                d._cache = _SourceCache(f)
            else:
                warnings.warn(
                    f"lga: Numba's cache internals changed ({_CACHE_HOOKS_MISSING or '_cache'}); "
                    "using Numba's plain cache, which does not see edits of lga/bitops.py: "
                    "delete lga/__pycache__ after changing it",
                    RuntimeWarning,
                    stacklevel=2,
                )
        return d

    return wrap(fn) if fn is not None else wrap


@kernel
def _cell(plane, r, c, npad):
    """Bit of cell (r, c) of a padded plane."""
    return (plane[(c + 1) * npad + (r >> 6) + 1] >> np.uint64(r & 63)) & U1


#: (row, column) offset of the neighbour in direction d of a cell in an even (0) or odd (1)
#: column: lga.model.lattice.neighbour_offset as a table the compiled code reads
OFFSETS = np.array([[(0, 0)] + [neighbour_offset(d, parity) for d in range(1, 7)]
                    for parity in (0, 1)], dtype=np.int64)  # fmt: skip


@kernel
def _neighbour_rc(r, c, d, h, w, per_y, per_x):
    """Neighbour of (r, c) in direction d as (row, col); (-1, -1) if off the grid."""
    dr = OFFSETS[c & 1, d, 0]
    dc = OFFSETS[c & 1, d, 1]
    rr = r + dr
    cc = c + dc
    if per_y:
        rr = rr % h
    if per_x:
        cc = cc % w
    if rr < 0 or rr >= h or cc < 0 or cc >= w:
        return -1, -1
    return rr, cc


@kernel
def jam_is_permanent(S, L, geo, work, h, w, nw):
    """True when no particle can ever leave again.

    A locked cell whose side neighbours on the left (5 or 6) and on the right (2 or 3) are walls
    or themselves permanently locked stays compressed for ever, so it never unlocks. The largest
    such set is found by peeling. If no particle lies in the region connected to the outlet
    without crossing walls or permanently locked cells, the outflow is zero for ever.
    ``geo``: :class:`Static` (walls, outlet cells); ``work``: :class:`Work` (its ``perm``,
    ``seen``, ``stack_r``, ``stack_c`` are the scratch).
    """
    npad = nw + 2
    wall = geo.wall
    exits_r = geo.exits_r
    exits_c = geo.exits_c
    perm = work.perm
    seen = work.seen
    stack_r = work.stack_r
    stack_c = work.stack_c
    perm[:] = 0
    seen[:] = 0
    for c in range(w):
        for r in range(h):
            if _cell(L, r, c, npad):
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
                    if rr >= 0 and (perm[rr, cc] or _cell(wall, rr, cc, npad)):
                        left = True
                for d in (2, 3):
                    rr, cc = _neighbour_rc(r, c, d, h, w, False, False)
                    if rr >= 0 and (perm[rr, cc] or _cell(wall, rr, cc, npad)):
                        right = True
                if not (left and right):
                    perm[r, c] = 0
                    changed = True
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
            if _cell(S[ch], r, c, npad):
                return False
        for d in range(1, 7):
            rr, cc = _neighbour_rc(r, c, d, h, w, False, False)
            if rr < 0 or seen[rr, cc] or perm[rr, cc] or _cell(wall, rr, cc, npad):
                continue
            seen[rr, cc] = 1
            stack_r[top] = rr
            stack_c[top] = cc
            top += 1
    return True


@kernel(_nrt=False)
def decide(given, dec, step, kind, c, k, cand, rng, src, avail, t, bits):
    """Decisions for the cells of ``cand``: each with probability ``t / 2**bits`` from the pool
    ``(src, avail)`` (:func:`take`), or, in the tests' given mode, the decision word of kind
    ``kind`` read from ``dec[step, kind, c, k]``. Returns (mask, rng, src, avail)."""
    if given:
        return dec[step, kind, c, k] & cand, rng, src, avail
    return take(rng, src, avail, t, bits, cand)


@kernel(inline="always")
def decide6(given, dec, step, kind, c, k, c1, c2, c3, c4, c5, c6, rng, src, avail, t, bits):
    """Six masks of one probability (kinds ``kind .. kind + 5`` in given mode), see
    :func:`bitops.take6`. Returns (m1, ..., m6, rng, src, avail)."""
    if given:
        return (
            dec[step, kind, c, k] & c1,
            dec[step, kind + 1, c, k] & c2,
            dec[step, kind + 2, c, k] & c3,
            dec[step, kind + 3, c, k] & c4,
            dec[step, kind + 4, c, k] & c5,
            dec[step, kind + 5, c, k] & c6,
            rng,
            src,
            avail,
        )
    return take6(rng, src, avail, t, bits, c1, c2, c3, c4, c5, c6)


@kernel(_nrt=False)
def local_rules(rules, thr, S, L, F, Q, rng, pool, dec, step, h, w, nw):
    """Gravity then collisions, cell by cell (64 cells per word); skips empty words.

    With ``rules.quiet`` (and no periodic wrap) it also marks the quiet words of the step in
    ``Q`` from the flags ``F`` of ``S`` (:func:`_quiet`) and skips them; streaming copies them.

    With ``landing`` a rest particle turns down (0 -> 4) only if the cell below held no rest
    particle and is not locked before this step: the words of a column are done top to bottom,
    so the word below is still unchanged when it is read, and the wrapped row 0 of a periodic
    column is kept from before the column was touched.
    """
    GRAV = rules.gravity
    COLL = rules.collisions
    DISS = rules.dissipation
    FRIC = rules.friction
    LAND = rules.landing
    PER_Y = rules.periodic_y
    GIVEN = rules.given
    QUIET = _skips_quiet(rules)
    bits = thr.bits
    th = thr.half
    t3 = thr.third
    tg = thr.g
    tp = thr.p
    npad = nw + 2
    gs, ga = pool[2 * Q_G], pool[2 * Q_G + 1]
    hs, ha = pool[2 * Q_HALF], pool[2 * Q_HALF + 1]
    es, ea = pool[2 * Q_THIRD], pool[2 * Q_THIRD + 1]
    ps, pa = pool[2 * Q_P], pool[2 * Q_P + 1]
    last = h - 1
    top_shift = np.uint64(last & 63)  # bit of row h - 1 in the last word
    tail = ONES if (h & 63) == 0 else (U1 << np.uint64(h & 63)) - U1  # rows of the last word
    for c in range(w):
        b = (c + 1) * npad + 1
        wrap0 = U0  # row 0 (rest or lock) of this column before the step: below row h - 1
        if LAND and PER_Y:
            wrap0 = S[0, b] & U1
            if FRIC:
                wrap0 |= L[b] & U1
        for k in range(nw):
            x = b + k
            if QUIET:
                q = _quiet(F, x, npad)
                Q[x] = q
                if q:
                    continue
            n0 = S[0, x]
            n1 = S[1, x]
            n2 = S[2, x]
            n3 = S[3, x]
            n4 = S[4, x]
            n5 = S[5, x]
            n6 = S[6, x]
            if (n0 | n1 | n2 | n3 | n4 | n5 | n6) == U0:
                continue
            mob = ONES
            if FRIC:
                mob = ~L[x]
            if GRAV:
                c2 = n2 & ~n3 & mob
                c6 = n6 & ~n5 & mob
                c1 = n1 & mob
                free4 = ~n4 & mob
                c0 = n0 & free4
                if LAND and c0 != U0:
                    # room below: no rest particle and no lock in neighbour 4 (row r + 1)
                    if k < nw - 1:
                        full = up(n0, S[0, x + 1])
                        if FRIC:
                            full |= up(L[x], L[x + 1])
                    else:
                        full = up(n0, U0)
                        if FRIC:
                            full |= up(L[x] & tail, U0)
                        full |= wrap0 << top_shift
                    c0 &= ~full
                c3 = n3 & free4
                c5 = n5 & free4
                w2, w6, w1, w0, w3, w5, rng, gs, ga = decide6(
                    GIVEN,
                    dec,
                    step,
                    np.int64(K_G2),
                    c,
                    k,
                    c2,
                    c6,
                    c1,
                    c0,
                    c3,
                    c5,
                    rng,
                    gs,
                    ga,
                    tg,
                    bits,
                )
                side, rng, hs, ha = decide(
                    GIVEN, dec, step, np.int64(K_SIDE), c, k, w1, rng, hs, ha, th, bits
                )
                m12 = side & ~n2
                m16 = w1 & ~side & ~n6
                multi = (w0 & w3) | (w0 & w5) | (w3 & w5)
                if multi != U0:
                    hh, rng, hs, ha = decide(
                        GIVEN, dec, step, np.int64(K_H4), c, k, multi, rng, hs, ha, th, bits
                    )
                    all3 = w0 & w3 & w5
                    tt, rng, es, ea = decide(
                        GIVEN, dec, step, np.int64(K_T4), c, k, all3, rng, es, ea, t3, bits
                    )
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
                    dd = U0
                    if DISS:
                        dd, rng, ps, pa = decide(
                            GIVEN,
                            dec,
                            step,
                            np.int64(K_CD),
                            c,
                            k,
                            pairs | tr,
                            rng,
                            ps,
                            pa,
                            tp,
                            bits,
                        )
                    tdis = tr & dd & ~n0
                    three = ho | tdis
                    ax1, rng, es, ea = decide(
                        GIVEN, dec, step, np.int64(K_CT), c, k, three, rng, es, ea, t3, bits
                    )
                    hh, rng, hs, ha = decide(
                        GIVEN, dec, step, np.int64(K_CH), c, k, three & ~ax1, rng, hs, ha, th, bits
                    )
                    ax2 = three & ~ax1 & hh
                    ax3 = three & ~ax1 & ~hh
                    trot = tr & ~dd
                    pd = pairs & dd
                    keep = ~(ho | trot | tdis | pd)
                    n1 = (n1 & keep) | ax1 | (trot & tr2) | (p6 & dd)
                    n2 = (n2 & keep) | ax2 | (trot & tr1) | (p1 & dd)
                    n3 = (n3 & keep) | ax3 | (trot & tr2) | (p2 & dd)
                    n4 = (n4 & keep) | ax1 | (trot & tr1) | (p3 & dd)
                    n5 = (n5 & keep) | ax2 | (trot & tr2) | (p4 & dd)
                    n6 = (n6 & keep) | ax3 | (trot & tr1) | (p5 & dd)
                    n0 = n0 | tdis | pd
            S[0, x] = n0
            S[1, x] = n1
            S[2, x] = n2
            S[3, x] = n3
            S[4, x] = n4
            S[5, x] = n5
            S[6, x] = n6
    pool[2 * Q_G], pool[2 * Q_G + 1] = gs, ga
    pool[2 * Q_HALF], pool[2 * Q_HALF + 1] = hs, ha
    pool[2 * Q_THIRD], pool[2 * Q_THIRD + 1] = es, ea
    pool[2 * Q_P], pool[2 * Q_P + 1] = ps, pa
    return rng


@kernel(_nrt=False)
def _ghost_column(P, b, h, nw):
    """Periodic rows for one column (base index ``b`` of its word 0) of a single plane.

    The guard word above the column gets row ``h - 1`` in its top bit, and the position just
    below row ``h - 1`` (a padding bit of the last word, or the guard word below) gets row 0. The
    padding bit is cleared again by whoever next writes the word in full.
    """
    last = h - 1
    kl = last >> 6
    P[b - 1] = ((P[b + kl] >> np.uint64(last & 63)) & U1) << np.uint64(63)
    if (h & 63) != 0:
        P[b + kl] |= (P[b] & U1) << np.uint64(h & 63)
    else:
        P[b + nw] = P[b] & U1


@kernel(_nrt=False)
def set_ghosts(per_y, per_x, P, h, w, nw):
    """Fill the guards of a padded plane with the wrapped rows and columns.

    Rows first (:func:`_ghost_column` for every column), then the guard columns become copies of
    the opposite edge columns, so the corners are right too.
    """
    npad = nw + 2
    if per_y:
        for c in range(w):
            _ghost_column(P, (c + 1) * npad + 1, h, nw)
    if per_x:
        for j in range(npad):
            P[j] = P[w * npad + j]
            P[(w + 1) * npad + j] = P[npad + j]


#: word flags (Work.act): the word holds a moving particle / a resting grain gravity may turn down
A_MOVE = 1
A_FALL = 2
A_KEPT = 4  # the word was quiet in the step that made this state (it equals the state before)


@kernel(inline="always", _nrt=False)
def _flag(grav, land, fric, S, L, x, mv):
    """Flags of word ``x`` of a state ``S`` after a step (locks ``L``): ``A_MOVE`` if its
    movers ``mv`` are not empty; ``A_FALL`` if gravity may turn one of its resting grains down.
    ``A_FALL`` is a superset: every unlocked grain, or with landing those with no grain and no
    lock below (the word below is ``x + 1``; a guard word below the column reads empty)."""
    f = A_MOVE if mv != U0 else 0
    if grav:
        g = S[0, x]
        if fric:
            g &= ~L[x]
        if land:
            full = up(S[0, x], S[0, x + 1])
            if fric:
                full |= up(L[x], L[x + 1])
            g &= ~full
        if g != U0:
            f |= A_FALL
    return f


@kernel(_nrt=False)
def flags(rules, S, L, F, w, nw):
    """The flags (:func:`_flag`) of every word of state ``S`` into ``F`` (guards stay 0).

    A word is *quiet* in a step (:func:`_quiet`) when no word around it holds a mover and
    neither it nor the word above holds a grain that can fall: then no rule changes it, no
    particle arrives, and no rule draws a random bit for it (every decision has no
    candidate), so skipping it gives the same run bit for bit. Not used with periodic wrap.
    """
    FRIC = rules.friction
    npad = nw + 2
    for c in range(w):
        b = (c + 1) * npad + 1
        for k in range(nw):
            x = b + k
            mv = S[1, x] | S[2, x] | S[3, x] | S[4, x] | S[5, x] | S[6, x]
            F[x] = _flag(rules.gravity, rules.landing, FRIC, S, L, x, mv)


@kernel(inline="always", _nrt=False)
def _skips_quiet(rules):
    """Quiet words are skipped: asked for, no periodic wrap (the ghosts would need flags of
    their own), and local rules run (they mark the quiet words of the step)."""
    return (
        rules.quiet
        and not (rules.periodic_y or rules.periodic_x)
        and (rules.gravity or rules.collisions)
    )


@kernel(inline="always", _nrt=False)
def _quiet(F, x, npad):
    """Word ``x`` is quiet in this step (see :func:`flags`): no mover in it or in the eight
    words around it (rows reach one word up or down, in its column and the two next to it),
    and no grain that can fall in it or in the word above (a falling grain moves straight
    down)."""
    xl = x - npad
    xr = x + npad
    m = F[x - 1] | F[x] | F[x + 1] | F[xl - 1] | F[xl] | F[xl + 1] | F[xr - 1] | F[xr] | F[xr + 1]
    return (m & A_MOVE) == 0 and ((F[x] | F[x - 1]) & A_FALL) == 0


@kernel(_nrt=False)
def friction(rules, thr, geo, S, L, lcol, rng, pool, dec, step, w, nw, yl, yr, comp):
    """Lock compressed cells of the friction region (prob. mu); unlock uncompressed ones.

    A cell is compressed when it holds a particle and has, on the left (neighbours 5 or 6) and
    on the right (2 or 3), a wall, a locked cell or a cell compressed on that side: two sweeps,
    left to right and right to left, the second one also updating the locks. Only words
    ``fr_k0 .. fr_k1 - 1`` are swept: the band of rows that holds the friction region and every
    chain that can reach it (a chain across W columns moves at most W / 2 rows), so the result
    is exact. ``lcol[c + 1]`` is set to the union of column c's locks (0 = no lock in the
    column). With ``rules.load`` the candidates with at least ``thr.load_from`` particles above
    them in their column lock with their own probability (:func:`_load_locks`). Returns the
    new random state.
    """
    PER_Y = rules.periodic_y
    GIVEN = rules.given
    LOAD = rules.load
    opn = geo.opn
    h = geo.h
    k0 = geo.fr_k0
    k1 = geo.fr_k1
    wall = geo.wall
    region = geo.region
    bits = thr.bits
    tmu = thr.mu
    npad = nw + 2
    ms, ma = pool[2 * Q_MU], pool[2 * Q_MU + 1]
    us, ua = pool[2 * Q_LOAD], pool[2 * Q_LOAD + 1]
    # L sweep, left to right: yl = wall, lock or compressed from the left
    for c in range(w):
        b = (c + 1) * npad + 1
        if PER_Y and c > 0:
            _ghost_column(yl, b - npad, h, nw)
        even = (c & 1) == 0
        for k in range(k0, k1):
            x = b + k
            y = x - npad
            if even:
                left = dn(yl[y], yl[y - 1]) | yl[y]  # 6: row r - 1, 5: row r
            else:
                left = yl[y] | up(yl[y], yl[y + 1])  # 6: row r, 5: row r + 1
            cl = (S[0, x] | S[1, x] | S[2, x] | S[3, x] | S[4, x] | S[5, x] | S[6, x]) & left
            comp[x] = cl
            yl[x] = wall[x] | L[x] | cl
    # R sweep, right to left; compressed = L and R; then lock (prob. mu) or unlock
    for c in range(w - 1, -1, -1):
        b = (c + 1) * npad + 1
        if PER_Y and c < w - 1:
            _ghost_column(yr, b + npad, h, nw)
        even = (c & 1) == 0
        above = np.int64(-1)  # load: particles in the column's words above word k (once needed)
        for k in range(k0, k1):
            x = b + k
            y = x + npad
            if even:
                right = dn(yr[y], yr[y - 1]) | yr[y]  # 2: row r - 1, 3: row r
            else:
                right = yr[y] | up(yr[y], yr[y + 1])  # 2: row r, 3: row r + 1
            rr = (S[0, x] | S[1, x] | S[2, x] | S[3, x] | S[4, x] | S[5, x] | S[6, x]) & right
            old = L[x]
            yr[x] = wall[x] | old | rr
            cp = comp[x] & rr
            cand = cp & ~old & region[x]
            heavy = U0
            if LOAD and (cand != U0 or above >= 0):
                if above < 0:
                    above = np.int64(0)
                    for j in range(k):
                        above += _particles(S, b + j, opn[b + j])
                here = _particles(S, x, opn[x])
                if cand != U0 and above + here >= thr.load_from:
                    loaded, heavy, rng, us, ua = _load_locks(
                        GIVEN, dec, step, c, k, S, x, opn[x], cand, above, thr, rng, us, ua
                    )
                    cand &= ~loaded
                above += here
            new, rng, ms, ma = decide(
                GIVEN, dec, step, np.int64(K_MU), c, k, cand, rng, ms, ma, tmu, bits
            )
            L[x] = (old & cp) | new | heavy
        col = U0
        for k in range(nw):
            col |= L[b + k]
        lcol[c + 1] = col
    if rules.periodic_x:
        lcol[0] = lcol[w]
        lcol[w + 1] = lcol[1]
    pool[2 * Q_MU], pool[2 * Q_MU + 1] = ms, ma
    pool[2 * Q_LOAD], pool[2 * Q_LOAD + 1] = us, ua
    return rng


@kernel(inline="always", _nrt=False)
def _particles(S, x, m):
    """Particles in the cells ``m`` of word ``x`` of the state ``S`` (all seven channels)."""
    return (
        popcount(S[0, x] & m)
        + popcount(S[1, x] & m)
        + popcount(S[2, x] & m)
        + popcount(S[3, x] & m)
        + popcount(S[4, x] & m)
        + popcount(S[5, x] & m)
        + popcount(S[6, x] & m)
    )


@kernel(_nrt=False)
def _load_locks(given, dec, step, c, k, S, x, m, cand, above, thr, rng, us, ua):
    """The load-dependent lock in word ``x`` (column ``c``, word ``k``).

    The load of a candidate cell is ``W = above`` (particles in the column's words above this
    one) plus the particles of the rows above it in this word (``m``: the word's fluid cells).
    Candidates with ``W >= thr.load_from`` are *loaded*; each locks with probability
    ``thr.load_t[W] / 2**bits``, decided by a ``bits``-bit uniform integer (the low bits of
    the pool word ``us``, which has ``ua`` unused bits; refilled from the stream), cells in
    increasing row order; in the tests' given mode the lock is ``dec[step, K_LOAD, c, k]``.
    Returns (loaded cells, locked cells, rng, us, ua).
    """
    bits = np.uint64(thr.bits)
    umask = (U1 << bits) - U1
    lt = thr.load_t
    top = lt.shape[0] - 1
    loaded = U0
    locks = U0
    rest = cand
    while rest != U0:
        low = rest & (U0 - rest)
        rest ^= low
        wl = above + _particles(S, x, m & (low - U1))
        if wl < thr.load_from:
            continue
        loaded |= low
        if given:
            continue
        if ua < bits:
            us, rng = next_word(rng)
            ua = U64
        u = us & umask
        us >>= bits  # bits <= 32
        ua -= bits
        if np.int64(u) < lt[min(wl, top)]:
            locks |= low
    if given:
        locks = dec[step, K_LOAD, c, k] & loaded
    return loaded, locks, rng, us, ua


@kernel(_nrt=False)
def _nbr6(P, x, xl, xr, even):
    """Words of plane ``P`` at the six neighbours of word ``x`` (bit r = neighbour of row r)."""
    l1 = dn(P[x], P[x - 1])
    l4 = up(P[x], P[x + 1])
    if even:
        l2 = dn(P[xr], P[xr - 1])
        l3 = P[xr]
        l5 = P[xl]
        l6 = dn(P[xl], P[xl - 1])
    else:
        l2 = P[xr]
        l3 = up(P[xr], P[xr + 1])
        l5 = up(P[xl], P[xl + 1])
        l6 = P[xl]
    return l1, l2, l3, l4, l5, l6


@kernel(inline="always", _nrt=False)
def _pick(given, thr, a, b0, b1, b2, rng, pool, dec, step, c, k):
    """One step of a uniform choice among a cell's wanting particles (reservoir sampling).

    ``a``: cells where the particle of the current direction wants to stop; ``b0..b2``: a
    bit-sliced count of the wanting particles met so far in each cell. The k-th wanting
    particle replaces the choice with probability 1 / k, so each of m wanting particles ends
    up chosen with probability 1 / m. Returns (replace mask, new count bits, random state).
    """
    e1 = a & ~(b0 | b1 | b2)
    rep = e1
    rest = a & ~e1
    if rest != U0:
        for j in range(2, 7):
            m = j - 1  # particles met before this one
            sel = rest
            sel &= b0 if (m & 1) else ~b0
            sel &= b1 if (m & 2) else ~b1
            sel &= b2 if (m & 4) else ~b2
            if sel == U0:
                continue
            if j == 2:
                q, t = Q_HALF, thr.half
            elif j == 3:
                q, t = Q_THIRD, thr.third
            elif j == 4:
                q, t = Q_QUARTER, thr.quarter
            elif j == 5:
                q, t = Q_FIFTH, thr.fifth
            else:
                q, t = Q_SIXTH, thr.sixth
            r, rng, pool[2 * q], pool[2 * q + 1] = decide(
                given,
                dec,
                step,
                K_PICK + j - 2,
                c,
                k,
                sel,
                rng,
                pool[2 * q],
                pool[2 * q + 1],
                t,
                thr.bits,
            )
            rep |= r
    carry0 = b0 & a
    b0 ^= a
    carry1 = b1 & carry0
    b1 ^= carry0
    b2 ^= carry1
    return rep, b0, b1, b2, rng


@kernel(_nrt=False)
def land(rules, thr, geo, S, L, Q, rng, pool, dec, step, w, nw, lr):
    """Landing (rest-particle exclusion), between friction and streaming.

    In an unlocked fluid cell with an empty rest channel, each moving particle whose neighbour
    in its direction is an unlocked fluid cell holding a rest particle wants to stop (prob.
    ``thr.landing``); one of the wanting particles, chosen uniformly, goes into the cell's rest
    channel instead of streaming. Decisions read the state after friction only: the new rest
    particles are collected in ``lr`` and merged after the sweep (which also clears the
    wrapped rows that :func:`set_ghosts` left in plane 0). Returns the new random state.
    """
    FRIC = rules.friction
    PER_Y = rules.periodic_y
    PER_X = rules.periodic_x
    GIVEN = rules.given
    QUIET = _skips_quiet(rules)
    h = geo.h
    opn = geo.opn
    npad = nw + 2
    if PER_Y or PER_X:
        set_ghosts(PER_Y, PER_X, S[0], h, w, nw)
        if FRIC:
            set_ghosts(PER_Y, PER_X, L, h, w, nw)
    ls, la = pool[2 * Q_LAND], pool[2 * Q_LAND + 1]
    for c in range(w):
        b = (c + 1) * npad + 1
        even = (c & 1) == 0
        for k in range(nw):
            x = b + k
            if QUIET and Q[x] != 0:  # no mover
                continue
            m1 = S[1, x]
            m2 = S[2, x]
            m3 = S[3, x]
            m4 = S[4, x]
            m5 = S[5, x]
            m6 = S[6, x]
            own = opn[x] & ~S[0, x]
            if FRIC:
                own &= ~L[x]
            if ((m1 | m2 | m3 | m4 | m5 | m6) & own) == U0:
                continue
            xl = x - npad
            xr = x + npad
            r1, r2, r3, r4, r5, r6 = _nbr6(S[0], x, xl, xr, even)
            if FRIC:
                f1, f2, f3, f4, f5, f6 = _nbr6(L, x, xl, xr, even)
                r1 &= ~f1
                r2 &= ~f2
                r3 &= ~f3
                r4 &= ~f4
                r5 &= ~f5
                r6 &= ~f6
            c1 = m1 & own & r1
            c2 = m2 & own & r2
            c3 = m3 & own & r3
            c4 = m4 & own & r4
            c5 = m5 & own & r5
            c6 = m6 & own & r6
            if (c1 | c2 | c3 | c4 | c5 | c6) == U0:
                continue
            a1, a2, a3, a4, a5, a6, rng, ls, la = decide6(
                GIVEN,
                dec,
                step,
                np.int64(K_LAND),
                c,
                k,
                c1,
                c2,
                c3,
                c4,
                c5,
                c6,
                rng,
                ls,
                la,
                thr.landing,
                thr.bits,
            )
            anyw = a1 | a2 | a3 | a4 | a5 | a6
            if anyw == U0:
                continue
            # uniform choice among the wanting particles: directions 1..6 in turn; a choice
            # clears the earlier ones in its cells (the later ones are still empty)
            b0 = b1 = b2 = U0
            s1 = s2 = s3 = s4 = s5 = s6 = U0
            wanting = (a1, a2, a3, a4, a5, a6)
            for i in range(6):
                s, b0, b1, b2, rng = _pick(
                    GIVEN, thr, wanting[i], b0, b1, b2, rng, pool, dec, step, c, k
                )
                keep = ~s
                s1 &= keep
                s2 &= keep
                s3 &= keep
                s4 &= keep
                s5 &= keep
                s6 &= keep
                if i == 0:
                    s1 = s
                elif i == 1:
                    s2 = s
                elif i == 2:
                    s3 = s
                elif i == 3:
                    s4 = s
                elif i == 4:
                    s5 = s
                else:
                    s6 = s
            S[1, x] = m1 & ~s1
            S[2, x] = m2 & ~s2
            S[3, x] = m3 & ~s3
            S[4, x] = m4 & ~s4
            S[5, x] = m5 & ~s5
            S[6, x] = m6 & ~s6
            lr[x] = anyw
    pool[2 * Q_LAND], pool[2 * Q_LAND + 1] = ls, la
    for c in range(w):
        b = (c + 1) * npad + 1
        for k in range(nw):
            x = b + k
            if PER_Y or PER_X:
                S[0, x] = (S[0, x] | lr[x]) & opn[x]
                lr[x] = U0
            elif lr[x] != U0:  # else S[0, x] is unchanged (no grain lies outside the fluid)
                S[0, x] |= lr[x]
                lr[x] = U0
    return rng


@kernel(_nrt=False)
def stream(rules, thr, geo, S, N, L, F, FN, Q, lcol, rng, pool, dec, step, w, nw, scr, lb0, lb1):
    """Move every free particle into ``N``; reflect those blocked by walls or locked cells.

    A particle in channel i arrives at cell x from x's neighbour in direction opp(i), unless that
    neighbour is locked (its particles are frozen) or x is a wall or locked (then it is blocked
    where it is and reflected). ``geo.wp_start`` / ``geo.wp`` list, per word (``c * nw + k``), the mirror
    pairs (i, o, opposite of o, cells) present in it. Lock neighbours are computed only in words
    ``lb0 .. lb1 - 1`` (the rows locks can reach) of columns next to a column with a lock
    (``lcol``, see :func:`friction`). With ``rules.quiet`` the quiet words ``Q`` of the step are
    copied (or left, when ``F`` says they were quiet in the step before, so ``N`` holds them),
    and the flags of the new state are written to ``FN`` (:func:`flags`). Returns
    (particles that left, random state).
    """
    FRIC = rules.friction
    WRAND = rules.walls_random
    OUT = rules.outlets
    PER_Y = rules.periodic_y
    PER_X = rules.periodic_x
    GIVEN = rules.given
    QUIET = _skips_quiet(rules)
    GRAV = rules.gravity
    LAND = rules.landing
    h = geo.h
    nbwall = geo.nbwall
    exitm = geo.exitm
    flags = geo.flags
    opn = geo.opn
    wp_start = geo.wp_start
    wp = geo.wp
    bits = thr.bits
    trough = thr.roughness
    npad = nw + 2
    if PER_Y or PER_X:
        for ch in range(1, 7):
            set_ghosts(PER_Y, PER_X, S[ch], h, w, nw)
        if FRIC:
            set_ghosts(PER_Y, PER_X, L, h, w, nw)
    rs, ra = pool[2 * Q_ROUGH], pool[2 * Q_ROUGH + 1]
    blocked = scr[0]
    mc = scr[1]
    mirrored = scr[2]
    nx = scr[3]
    out = 0
    for c in range(w):
        b = (c + 1) * npad + 1
        even = (c & 1) == 0
        near = False
        if FRIC:
            near = (lcol[c] | lcol[c + 1] | lcol[c + 2]) != U0
        for k in range(nw):
            x = b + k
            if QUIET and Q[x] != 0:
                # no particle moves in, out or within the word (its movers are all 0). If it
                # was quiet in the step before too, N (the state before S) holds it already:
                # nothing changed it since (quiet words are not touched in place)
                if (F[x] & A_KEPT) == 0:
                    N[0, x] = S[0, x]
                    for ch in range(1, 7):
                        N[ch, x] = U0
                FN[x] = _flag(GRAV, LAND, FRIC, S, L, x, U0) | A_KEPT
                continue
            xl = x - npad
            xr = x + npad
            fz = U0
            l1 = l2 = l3 = l4 = l5 = l6 = U0
            if FRIC:
                fz = L[x]
                if near and k >= lb0 and k < lb1:
                    l1 = dn(L[x], L[x - 1])
                    l4 = up(L[x], L[x + 1])
                    if even:
                        l2 = dn(L[xr], L[xr - 1])
                        l3 = L[xr]
                        l5 = L[xl]
                        l6 = dn(L[xl], L[xl - 1])
                    else:
                        l2 = L[xr]
                        l3 = up(L[xr], L[xr + 1])
                        l5 = up(L[xl], L[xl + 1])
                        l6 = L[xl]
            # arrivals, from the neighbour opposite to the direction of motion
            a1 = up(S[1, x], S[1, x + 1])
            a4 = dn(S[4, x], S[4, x - 1])
            if even:
                a2 = S[2, xl]
                a3 = dn(S[3, xl], S[3, xl - 1])
                a5 = dn(S[5, xr], S[5, xr - 1])
                a6 = S[6, xr]
            else:
                a2 = up(S[2, xl], S[2, xl + 1])
                a3 = S[3, xl]
                a5 = S[5, xr]
                a6 = up(S[6, xr], S[6, xr + 1])
            ox = opn[x] & ~fz
            n1 = a1 & ox & ~l4
            n2 = a2 & ox & ~l5
            n3 = a3 & ox & ~l6
            n4 = a4 & ox & ~l1
            n5 = a5 & ox & ~l2
            n6 = a6 & ox & ~l3
            s1 = S[1, x]
            s2 = S[2, x]
            s3 = S[3, x]
            s4 = S[4, x]
            s5 = S[5, x]
            s6 = S[6, x]
            if FRIC:
                n1 |= s1 & fz
                n2 |= s2 & fz
                n3 |= s3 & fz
                n4 |= s4 & fz
                n5 |= s5 & fz
                n6 |= s6 & fz
            fl = flags[x]
            mob = ~fz
            if OUT and (fl & F_EXIT) != 0:
                for i in range(1, 7):
                    out += popcount(S[i, x] & mob & exitm[i, x])
            w1 = w2 = w3 = w4 = w5 = w6 = U0
            if (fl & F_WALL) != 0:
                w1 = nbwall[1, x]
                w2 = nbwall[2, x]
                w3 = nbwall[3, x]
                w4 = nbwall[4, x]
                w5 = nbwall[5, x]
                w6 = nbwall[6, x]
            k1_ = s1 & mob & (w1 | l1)
            k2_ = s2 & mob & (w2 | l2)
            k3_ = s3 & mob & (w3 | l3)
            k4_ = s4 & mob & (w4 | l4)
            k5_ = s5 & mob & (w5 | l5)
            k6_ = s6 & mob & (w6 | l6)
            if (k1_ | k2_ | k3_ | k4_ | k5_ | k6_) != U0:
                # mirror candidates: blocked by a wall (not a lock) and not chosen to bounce
                m1 = k1_ & w1
                m2 = k2_ & w2
                m3 = k3_ & w3
                m4 = k4_ & w4
                m5 = k5_ & w5
                m6 = k6_ & w6
                if WRAND:
                    r1, r2, r3, r4, r5, r6, rng, rs, ra = decide6(
                        GIVEN,
                        dec,
                        step,
                        np.int64(K_ROUGH),
                        c,
                        k,
                        m1,
                        m2,
                        m3,
                        m4,
                        m5,
                        m6,
                        rng,
                        rs,
                        ra,
                        trough,
                        bits,
                    )
                    m1 &= ~r1
                    m2 &= ~r2
                    m3 &= ~r3
                    m4 &= ~r4
                    m5 &= ~r5
                    m6 &= ~r6
                elif trough > 0:  # always bounce back
                    m1 = m2 = m3 = m4 = m5 = m6 = U0
                # bounce back: whatever is blocked and not mirrored goes to the opposite channel
                b1 = k1_
                b2 = k2_
                b3 = k3_
                b4 = k4_
                b5 = k5_
                b6 = k6_
                if (m1 | m2 | m3 | m4 | m5 | m6) != U0:
                    mc[1] = m1
                    mc[2] = m2
                    mc[3] = m3
                    mc[4] = m4
                    mc[5] = m5
                    mc[6] = m6
                    blocked[1] = k1_
                    blocked[2] = k2_
                    blocked[3] = k3_
                    blocked[4] = k4_
                    blocked[5] = k5_
                    blocked[6] = k6_
                    for i in range(1, 7):
                        mirrored[i] = U0
                        nx[i] = U0
                    word = c * nw + k
                    for j in range(wp_start[word], wp_start[word + 1]):
                        i = wp[j, 0]
                        cand = mc[i] & wp[j, 3]
                        if cand == U0:
                            continue
                        o = wp[j, 1]
                        q = wp[j, 2]  # opposite of o
                        ok = cand & ~(blocked[q] & ~mc[q])  # not where the partner bounces into o
                        nx[o] |= ok
                        mirrored[i] |= ok
                    n1 |= nx[1]
                    n2 |= nx[2]
                    n3 |= nx[3]
                    n4 |= nx[4]
                    n5 |= nx[5]
                    n6 |= nx[6]
                    b1 &= ~mirrored[1]
                    b2 &= ~mirrored[2]
                    b3 &= ~mirrored[3]
                    b4 &= ~mirrored[4]
                    b5 &= ~mirrored[5]
                    b6 &= ~mirrored[6]
                n4 |= b1
                n5 |= b2
                n6 |= b3
                n1 |= b4
                n2 |= b5
                n3 |= b6
            N[0, x] = S[0, x]
            N[1, x] = n1
            N[2, x] = n2
            N[3, x] = n3
            N[4, x] = n4
            N[5, x] = n5
            N[6, x] = n6
            if QUIET:
                FN[x] = _flag(GRAV, LAND, FRIC, S, L, x, n1 | n2 | n3 | n4 | n5 | n6)
    pool[2 * Q_ROUGH], pool[2 * Q_ROUGH + 1] = rs, ra
    return out, rng


@kernel
def count(S, ch0, ch1, w, nw):
    """Particles in channels ``ch0`` .. ``ch1 - 1`` of a padded state."""
    npad = nw + 2
    n = 0
    for ch in range(ch0, ch1):
        for c in range(w):
            b = (c + 1) * npad + 1
            for k in range(nw):
                n += popcount(S[ch, b + k])
    return n


@kernel
def _unpad(P, dest, w, nw, valid):
    """Copy a padded plane to an unpadded ``(W, NW)`` one, rows < h only."""
    npad = nw + 2
    for c in range(w):
        b = (c + 1) * npad + 1
        for k in range(nw):
            dest[c, k] = P[b + k] & valid[c, k]


@kernel
def _snapshot(S, L, dest, w, nw, valid):
    """A padded state and its locks as an unpadded ``(8, W, NW)`` snapshot (plane 7 = locks)."""
    for ch in range(7):
        _unpad(S[ch], dest[ch], w, nw, valid)
    _unpad(L, dest[7], w, nw, valid)


#: the ``_if_*`` overloads compile as the phases do: without reference counting (as :func:`run`)
_PHASE_OPTIONS = {"_nrt": False}


def _if_friction(rules, thr, geo, S, L, lcol, rng, pool, dec, t, w, nw, yl, yr, comp):
    """:func:`friction` where the rule set has it, else nothing (compiled code only)."""


@overload(_if_friction, jit_options=_PHASE_OPTIONS)
def _if_friction_impl(rules, thr, geo, S, L, lcol, rng, pool, dec, t, w, nw, yl, yr, comp):
    if _off(rules, "friction"):
        return lambda rules, thr, geo, S, L, lcol, rng, pool, dec, t, w, nw, yl, yr, comp: rng

    def call(rules, thr, geo, S, L, lcol, rng, pool, dec, t, w, nw, yl, yr, comp):
        if rules.friction:
            return friction(rules, thr, geo, S, L, lcol, rng, pool, dec, t, w, nw, yl, yr, comp)
        return rng

    return call


def _if_land(rules, thr, geo, S, L, Q, rng, pool, dec, t, w, nw, lr):
    """:func:`land` where the rule set has landing, else nothing (compiled code only)."""


@overload(_if_land, jit_options=_PHASE_OPTIONS)
def _if_land_impl(rules, thr, geo, S, L, Q, rng, pool, dec, t, w, nw, lr):
    if _off(rules, "landing"):
        return lambda rules, thr, geo, S, L, Q, rng, pool, dec, t, w, nw, lr: rng

    def call(rules, thr, geo, S, L, Q, rng, pool, dec, t, w, nw, lr):
        if rules.landing:
            return land(rules, thr, geo, S, L, Q, rng, pool, dec, t, w, nw, lr)
        return rng

    return call


def _if_jam_check(rules, S, L, geo, work, h, w, nw):
    """:func:`jam_is_permanent` where the rule set has friction (no lock, no permanent jam),
    else False (compiled code only)."""


@overload(_if_jam_check, jit_options=_PHASE_OPTIONS)
def _if_jam_check_impl(rules, S, L, geo, work, h, w, nw):
    if _off(rules, "friction"):
        return lambda rules, S, L, geo, work, h, w, nw: False

    def call(rules, S, L, geo, work, h, w, nw):
        return jam_is_permanent(S, L, geo, work, h, w, nw)

    return call


def _if_inject(rules, S, L, geo, n, rng, w, nw):
    """:func:`inject` where the rule set recirculates, else nothing placed (compiled code
    only)."""


@overload(_if_inject, jit_options=_PHASE_OPTIONS)
def _if_inject_impl(rules, S, L, geo, n, rng, w, nw):
    if _off(rules, "recirculate"):
        return lambda rules, S, L, geo, n, rng, w, nw: (np.int64(0), rng)

    def call(rules, S, L, geo, n, rng, w, nw):
        return inject(S, L, geo, n, rng, w, nw)

    return call


def ensure_compiled(*args) -> None:
    """Load or compile :func:`run` for these arguments (those of a call), holding a file lock
    named after the signature in the kernel cache's folder: jobs started together
    (``snakemake -j2``, jobs of a cluster sharing the cache) compile a rule set's kernel once,
    and the others wait and load it from the cache instead of compiling it too. Without a
    cache folder it can create, it just compiles (or loads). A compile runs inside
    :func:`kernel_pipeline` (LLVM's vectorisers as each kernel runs fastest)."""
    sig = tuple(typeof(a) for a in args)
    if sig in getattr(_RUN, "overloads", {sig: None}):  # loaded, or not a Numba dispatcher
        return
    folder = getattr(getattr(_RUN, "_cache", None), "cache_path", None)
    try:
        if folder is None:
            raise OSError("no cache folder")
        Path(folder).mkdir(parents=True, exist_ok=True)
        name = hashlib.sha256(f"{_SOURCE_HASH} {sig}".encode()).hexdigest()[:16]
        fh = open(Path(folder) / f"run-{name}.lock", "a")  # noqa: SIM115 - held while compiling
    except OSError:
        fh = None  # no lock file: compile (or load) unlocked
    with fh if fh is not None else nullcontext():
        if fh is not None:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX)
            except OSError:  # a file system without locks: compile (or load) unlocked
                pass
        with kernel_pipeline(isinstance(sig[0], FixedRulesType)):
            _RUN.compile(sig)


@contextmanager
def kernel_pipeline(specialised: bool):
    """Compile inside with LLVM's SLP vectoriser on and, for a specialised kernel, its loop
    vectoriser off (Numba's ``NUMBA_SLP_VECTORIZE`` and ``NUMBA_LOOP_VECTORIZE``, whose
    defaults are off and on), holding Numba's compiler lock so that no other thread compiles
    meanwhile; the settings are restored after.

    Measured on every case of ``benchmarks/speed.py`` (docs/performance.md, "Speed, part 3,
    seventh round"): the specialised kernels' loops run over the 1-13 words of a column, too few
    for vectors, and the vectorised copies LLVM adds (with their run-time checks) made the
    200 x 10-20 scenes 1.1-1.35x slower and left the large grids as they were; the shared
    kernel is 0.91-0.98x without them. The SLP vectoriser (which packs straight-line code)
    gives both 1.0-1.07x. The machine code differs, the runs do not (the same
    operations on integers). Numba reads both settings each time it builds an optimisation
    pipeline (``numba.core.codegen``); ``tests/test_engine.py`` checks that it still does.
    """
    with global_compiler_lock:
        old = numba_config.LOOP_VECTORIZE, numba_config.SLP_VECTORIZE
        numba_config.SLP_VECTORIZE = 1
        if specialised:
            numba_config.LOOP_VECTORIZE = 0
        try:
            yield
        finally:
            numba_config.LOOP_VECTORIZE, numba_config.SLP_VECTORIZE = old


def new_work(h, w, nw, rules):
    """Scratch for one group of replicas (:class:`Work`), allocated by the caller so that
    nothing in :func:`run` allocates or counts references; :func:`run` zeroes it per replica.
    Arrays of a rule that is off (landing; the permanent-jam check, which needs friction and
    outlets) have one element."""
    size = (w + 2) * (nw + 2)
    cells = h * w if rules.friction and rules.outlets else 1
    jam = (h, w) if cells > 1 else (1, 1)
    return Work(
        np.zeros((2, 7, size), dtype=np.uint64),
        np.zeros(size, dtype=np.uint64),
        np.zeros(w + 2, dtype=np.uint64),
        np.zeros(RNG_WORDS - 1, dtype=np.uint64),
        np.zeros(size, dtype=np.uint64),
        np.zeros(size, dtype=np.uint64),
        np.zeros(size, dtype=np.uint64),
        np.zeros(size if rules.landing else 1, dtype=np.uint64),
        np.zeros((4, 7), dtype=np.uint64),
        np.zeros(jam, dtype=np.uint8),
        np.zeros(jam, dtype=np.uint8),
        np.zeros(cells, dtype=np.int64),
        np.zeros(cells, dtype=np.int64),
        np.zeros((2, size if rules.quiet else 1), dtype=np.uint8),
        np.zeros(size if rules.quiet else 1, dtype=np.uint8),
    )


@kernel(inline="always")
def step(rules, thr, geo, S, N, F, FN, work, rng, dec, t, lb0, lb1, ticks):
    """One step of one replica, from ``S`` into ``N`` (the two halves of ``work.buf``); ``F``
    and ``FN`` are their word flags (the two halves of ``work.act``, with ``rules.quiet``).

    The phases in order; a rule that is off is skipped. ``t`` is the number of the step
    (0-based, the row of given decisions). ``lb0 .. lb1 - 1``: the words whose lock
    neighbours can be non-empty. With a non-empty ``ticks`` the time-stamp counter is read
    around each phase and the differences added to ``ticks[0..3]`` (local rules, friction,
    landing, streaming). Returns (particles that left, random state). Inlined into
    :func:`run`: one level of compiled calls less (see docs/performance.md).
    """
    L = work.L
    lcol = work.lcol
    pool = work.pool
    w = lcol.shape[0] - 2
    nw = S.shape[1] // (w + 2) - 2
    timed = ticks.shape[0] > 0
    c0 = tsc() if timed else 0
    if rules.gravity or rules.collisions:
        rng = local_rules(rules, thr, S, L, F, work.qt, rng, pool, dec, t, geo.h, w, nw)
    c1 = tsc() if timed else 0
    rng = _if_friction(
        rules, thr, geo, S, L, lcol, rng, pool, dec, t, w, nw, work.yl, work.yr, work.comp
    )
    c2 = tsc() if timed else 0
    rng = _if_land(rules, thr, geo, S, L, work.qt, rng, pool, dec, t, w, nw, work.lr)
    c3 = tsc() if timed else 0
    o, rng = stream(
        rules, thr, geo, S, N, L, F, FN, work.qt, lcol, rng, pool, dec, t, w, nw, work.scr, lb0, lb1
    )
    if timed:
        ticks[0] += c1 - c0
        ticks[1] += c2 - c1
        ticks[2] += c3 - c2
        ticks[3] += tsc() - c3
    return o, rng


@kernel
def inject(S, L, geo, n, rng, w, nw):
    """Place ``n`` particles at the inlet (recirculation); returns (placed, random state).

    Each particle goes to a uniformly drawn inlet cell, into the first free channel of
    4, 3, 5, 2, 6, 1, 0 (falling first); a full or locked cell passes it to the next inlet cell.
    Particles that find every inlet cell full are left for the next step.
    """
    npad = nw + 2
    m = geo.inlet_r.shape[0]
    placed = 0
    for _ in range(n):
        word, rng = next_word(rng)
        j0 = np.int64((word >> np.uint64(33)) % np.uint64(m))
        done = False
        for jj in range(m):
            j = (j0 + jj) % m
            r = geo.inlet_r[j]
            x = (geo.inlet_c[j] + 1) * npad + (r >> 6) + 1
            bit = U1 << np.uint64(r & 63)
            if L[x] & bit:
                continue
            for ch in (4, 3, 5, 2, 6, 1, 0):
                if (S[ch, x] & bit) == U0:
                    S[ch, x] |= bit
                    done = True
                    break
            if done:
                break
        if not done:
            break
        placed += 1
    return placed, rng


@kernel(entry=True, nogil=True, _nrt=False)
def run(rules, state, geo, thr, rec, cnt, work, dec, step0, nsteps, total_steps, ticks):
    """Advance every replica from step ``step0`` by ``nsteps`` steps (or until it stops).

    ``state``, ``rec`` and ``cnt`` hold per-replica arrays (a group of replicas is a slice of
    each); ``cnt`` carries over between calls, so a long run can be done in chunks. ``work``:
    scratch from :func:`new_work` (zeroed here for each replica). ``dec``: given decisions
    (``rules.given``), else unused. ``ticks``: see :func:`step`; ``ticks[4]`` gets the
    bookkeeping after each step (counts, records, the jam check).

    Compiled without reference counting (``_nrt=False``) and with :func:`step` inlined: the
    phases are linked into one caller only, which makes a cold compile about a third shorter
    than with ``step`` as a function of its own, at the same speed (docs/performance.md).
    """
    n_rep = state.planes.shape[0]
    w = state.planes.shape[2]
    nw = state.planes.shape[3]
    h = geo.h
    npad = nw + 2
    OUT = rules.outlets
    timed = ticks.shape[0] > 0
    for rep in range(n_rep):
        if cnt.stopped[rep]:
            continue
        work.buf[:] = U0
        work.L[:] = U0
        work.lcol[:] = U0
        work.yl[:] = U0
        work.yr[:] = U0
        work.comp[:] = U0
        work.lr[:] = U0
        work.act[:] = 0
        work.qt[:] = 0
        L = work.L
        # rows whose lock neighbours can be non-empty: the friction band and any lock
        lb0 = geo.fr_k0
        lb1 = geo.fr_k1
        for c in range(w):
            b = (c + 1) * npad + 1
            for k in range(nw):
                for ch in range(7):
                    work.buf[0, ch, b + k] = state.planes[rep, ch, c, k]
                lk = state.locks[rep, c, k]
                L[b + k] = lk
                work.lcol[c + 1] |= lk
                if lk != U0:
                    lb0 = min(lb0, k)
                    lb1 = max(lb1, k + 1)
        if rules.periodic_x:
            work.lcol[0] = work.lcol[w]
            work.lcol[w + 1] = work.lcol[1]
        lb0 = max(lb0 - 1, 0)
        lb1 = min(lb1 + 1, nw)
        rng = state.rngs[rep, 0]
        for j in range(RNG_WORDS - 1):  # a contiguous copy: a strided view is much slower
            work.pool[j] = state.rngs[rep, 1 + j]
        cur = np.int64(0)  # the half of work.buf the next step starts from
        S = work.buf[0]
        QUIET = _skips_quiet(rules)
        if QUIET:
            flags(rules, S, L, work.act[0], w, nw)
        particles = count(S, np.int64(0), np.int64(7), w, nw)
        acc_out = cnt.acc[rep]
        total_out = cnt.exits[rep]
        last = cnt.last_exit[rep]
        nr = cnt.n_rec[rep]
        n_aval = cnt.n_aval[rep]
        aval_acc = cnt.aval_acc[rep]
        quiet_from = cnt.quiet_from[rep]
        pending = cnt.pending[rep]
        if step0 == 0:
            _record(rec, rep, step0, S, L, h, w, nw, geo.valid)
        done = step0 + nsteps
        for t in range(step0 + 1, step0 + nsteps + 1):
            S = work.buf[1 - cur]  # a view: no reference counting in run
            o, rng = step(rules, thr, geo, work.buf[cur], S, work.act[cur], work.act[1 - cur],
                          work, rng, dec, t - 1, lb0, lb1, ticks)  # fmt: skip
            c4 = tsc() if timed else 0
            cur = 1 - cur
            if OUT and o > 0:
                particles -= o
                total_out += o
                acc_out += o
                last = t
            stop = False
            if rules.recirculate:
                if o > 0:
                    aval_acc += o
                    quiet_from = t
                    if n_aval > 0 and n_aval <= rec.aval.shape[2]:
                        if rec.aval[rep, 3, n_aval - 1] < 0:
                            rec.aval[rep, 3, n_aval - 1] = t  # the flow restarted
                pending += o
                if pending > 0:
                    placed, rng = _if_inject(rules, S, L, geo, pending, rng, w, nw)
                    pending -= placed
                    particles += placed
                    if QUIET and placed > 0:  # the inlet's words hold new particles
                        for j in range(geo.inlet_r.shape[0]):
                            x = (geo.inlet_c[j] + 1) * npad + (geo.inlet_r[j] >> 6) + 1
                            work.act[cur, x] = A_MOVE | A_FALL
                if t - quiet_from >= rec.clog_steps:
                    # a clog: record the avalanche before it, then break it (the air pulse:
                    # every lock released)
                    if n_aval < rec.aval.shape[2]:
                        rec.aval[rep, 0, n_aval] = aval_acc
                        rec.aval[rep, 1, n_aval] = last
                        rec.aval[rep, 2, n_aval] = t
                        rec.aval[rep, 3, n_aval] = -1
                    n_aval += 1
                    aval_acc = 0
                    quiet_from = t
                    L[:] = U0
                    work.lcol[:] = U0
                    if QUIET:  # grains of released cells may fall
                        flags(rules, S, L, work.act[cur], w, nw)
            elif OUT:
                if particles == 0:
                    stop = True
                elif rules.friction and t % JAM_CHECK_EVERY == 0 and t - last >= JAM_CHECK_EVERY:
                    stop = _if_jam_check(rules, S, L, geo, work, h, w, nw)
            if rec.record_every > 0 and (t % rec.record_every == 0 or (stop and t < total_steps)):
                rec.rec[rep, 0, nr] = t
                rec.rec[rep, 1, nr] = acc_out
                rec.rec[rep, 2, nr] = particles
                rec.rec[rep, 3, nr] = particles - count(S, np.int64(0), np.int64(1), w, nw)
                acc_out = 0
                nr += 1
            _record(rec, rep, t, S, L, h, w, nw, geo.valid)
            if timed:
                ticks[4] += tsc() - c4
            if stop:
                done = t
                cnt.stopped[rep] = 1
                break
        if cnt.stopped[rep] and rec.snap_every > 0:
            for j in range(done // rec.snap_every + 1, rec.snaps.shape[1]):
                _snapshot(S, L, rec.snaps[rep, j], w, nw, geo.valid)
        for ch in range(7):
            _unpad(S[ch], state.planes[rep, ch], w, nw, geo.valid)
        _unpad(L, state.locks[rep], w, nw, geo.valid)
        state.rngs[rep, 0] = rng
        for j in range(RNG_WORDS - 1):
            state.rngs[rep, 1 + j] = work.pool[j]
        cnt.n_rec[rep] = nr
        cnt.acc[rep] = acc_out
        cnt.stop_step[rep] = done
        cnt.exits[rep] = total_out
        cnt.last_exit[rep] = last
        cnt.n_aval[rep] = n_aval
        cnt.aval_acc[rep] = aval_acc
        cnt.quiet_from[rep] = quiet_from
        cnt.pending[rep] = pending


#: the compiled entry point itself (tests replace ``kernels.run`` by wrappers that call it)
_RUN = run


@kernel
def _record(rec, rep, t, S, L, h, w, nw, valid):
    """Snapshot, occupancy and row counts of step ``t`` where their interval says so."""
    npad = nw + 2
    if rec.snap_every > 0 and t % rec.snap_every == 0:
        _snapshot(S, L, rec.snaps[rep, t // rec.snap_every], w, nw, valid)
    if rec.occ_every > 0 and t % rec.occ_every == 0:
        occ = rec.occs[rep, t // rec.occ_every]  # occupied cells
        for c in range(w):
            b = (c + 1) * npad + 1
            for k in range(nw):
                x = b + k
                occ[c, k] = S[0, x] | S[1, x] | S[2, x] | S[3, x] | S[4, x] | S[5, x] | S[6, x]
    if rec.rows_every > 0 and t % rec.rows_every == 0:
        row_counts(S, rec.rows[rep, t // rec.rows_every], h, w, nw)


#: ``_SPREAD[b]`` has bit i of the byte ``b`` in the lowest bit of its byte i (0 or 1 per byte)
_SPREAD = np.array(
    [sum(((b >> i) & 1) << (8 * i) for i in range(8)) for b in range(256)], dtype=np.uint64
)
#: byte counters of :func:`row_counts` are emptied before they can pass 255 (each column adds
#: at most 7 particles to a byte)
_ROW_FLUSH = 255 // 7


@kernel(_nrt=False)
def _spread3(s0, s1, s2, j):
    """Byte ``j`` of the three bit planes of 3-bit counts: its eight counts, one a byte."""
    sh = np.uint64(8 * j)
    m = np.uint64(255)
    return (
        _SPREAD[(s0 >> sh) & m]
        | (_SPREAD[(s1 >> sh) & m] << U1)
        | (_SPREAD[(s2 >> sh) & m] << np.uint64(2))
    )


@kernel(_nrt=False)
def _flush_rows(rows, a, r0, h):
    """Add the byte counters of ``a`` (byte i: row ``r0 + i``) to ``rows``."""
    if a == U0:
        return
    for i in range(min(8, h - r0)):
        rows[r0 + i] += np.int32((a >> np.uint64(8 * i)) & np.uint64(255))


@kernel(_nrt=False)
def _flush_word(rows, a0, a1, a2, a3, a4, a5, a6, a7, r0, h):
    """Add the eight byte counters of a word's 64 rows (``aj``: rows ``r0 + 8 j ..``)."""
    _flush_rows(rows, a0, r0, h)
    _flush_rows(rows, a1, r0 + 8, h)
    _flush_rows(rows, a2, r0 + 16, h)
    _flush_rows(rows, a3, r0 + 24, h)
    _flush_rows(rows, a4, r0 + 32, h)
    _flush_rows(rows, a5, r0 + 40, h)
    _flush_rows(rows, a6, r0 + 48, h)
    _flush_rows(rows, a7, r0 + 56, h)


@kernel(_nrt=False)
def row_counts(S, rows, h, w, nw):
    """Particles of every row of state ``S`` (all seven channels, every column) into ``rows``.

    Word by word of a column: the seven channels are summed per cell into three bit planes
    (full adders), and each byte of the planes adds its eight cells' counts to eight byte
    counters at once (``_SPREAD``); the counters go into ``rows`` every :data:`_ROW_FLUSH`
    columns. The same counts as one per set bit, with no loop over the particles
    (``tests/test_engine.py``)."""
    npad = nw + 2
    for r in range(h):
        rows[r] = 0
    for k in range(nw):
        a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = U0  # byte i of aj: row 64 k + 8 j + i
        n = 0
        for c in range(w):
            x = (c + 1) * npad + 1 + k
            p, q, u = S[0, x], S[1, x], S[2, x]
            sa = p ^ q ^ u
            ca = (p & q) | (u & (p ^ q))
            p, q, u = S[3, x], S[4, x], S[5, x]
            sb = p ^ q ^ u
            cb = (p & q) | (u & (p ^ q))
            e = S[6, x]
            s0 = sa ^ sb ^ e  # ones of the count
            cc = (sa & sb) | (e & (sa ^ sb))
            s1 = ca ^ cb ^ cc  # twos
            s2 = (ca & cb) | (cc & (ca ^ cb))  # fours
            if (s0 | s1 | s2) == U0:
                continue
            a0 += _spread3(s0, s1, s2, 0)
            a1 += _spread3(s0, s1, s2, 1)
            a2 += _spread3(s0, s1, s2, 2)
            a3 += _spread3(s0, s1, s2, 3)
            a4 += _spread3(s0, s1, s2, 4)
            a5 += _spread3(s0, s1, s2, 5)
            a6 += _spread3(s0, s1, s2, 6)
            a7 += _spread3(s0, s1, s2, 7)
            n += 1
            if n == _ROW_FLUSH:
                _flush_word(rows, a0, a1, a2, a3, a4, a5, a6, a7, 64 * k, h)
                a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = U0
                n = 0
        if n > 0:
            _flush_word(rows, a0, a1, a2, a3, a4, a5, a6, a7, 64 * k, h)
