"""Word-level helpers of the bit-plane kernels (Numba).

Layout: a plane is a ``uint64[W, NW]`` array; bit ``b`` of word ``k`` of column ``c`` is the cell
in row ``64 * k + b`` of that column. A state is seven such planes, one per channel. The kernels
work on padded copies (a guard word above and below each column, a guard column on each side),
where the rows above and below a word are the neighbouring words of one flat vector.

Random bits come from SplitMix64, one stream per replica. A probability ``t / 2**bits`` is
realised exactly by comparing, lane by lane, a ``bits``-bit uniform integer with ``t``; the
integer's bits are drawn most significant first, one random word per bit, and the draw stops as
soon as every lane is decided (:func:`bernoulli`). Such a full word holds 64 independent
Bernoulli bits; they are kept in a *pool* per probability and dealt out to the cells that need a
decision (:func:`take`): a mask over ``n`` candidate cells uses the next ``n`` bits of the pool,
placed on the candidates by a bit deposit (BMI2 ``pdep`` where the CPU has a fast one). So a
decision costs about 0.1 random words instead of a few, whatever the number of candidates in a
word.
"""

from __future__ import annotations

import llvmlite.binding as llvm
import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

U0 = np.uint64(0)
U1 = np.uint64(1)
ONES = np.uint64(0xFFFFFFFFFFFFFFFF)
U64 = np.uint64(64)  # compare uint64 with uint64: a uint64 / int64 mix becomes float64
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S63 = np.uint64(63)

#: options of the functions here: called from compiled code only (no CPython or C wrapper),
#: and not cached on their own (a kernel's cache entry holds its callees' machine code)
_INNER = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True}


@njit(**_INNER)
def next_word(s):
    """SplitMix64: the next 64 random bits and the new state of the stream in state ``s``."""
    s = s + _GOLDEN
    z = (s ^ (s >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31), s


@njit(**_INNER)
def bernoulli(state, t, bits, cand):
    """Mask with each bit of ``cand`` set independently with probability ``t / 2**bits``.

    ``t`` is an integer in ``[0, 2**bits]``. Bits outside ``cand`` are 0. No random word is
    drawn when ``cand`` is 0 or the probability is 0 or 1. Returns (mask, new state).
    """
    if cand == U0 or t == 0:
        return U0, state
    if t >= (1 << bits):
        return cand, state
    res = U0
    und = cand
    j = bits - 1
    while j >= 0:
        r, state = next_word(state)
        if (t >> j) & 1:
            res |= und & ~r
            und &= r
        else:
            und &= ~r
        if und == U0:
            break
        # the remaining bits of t are all zero: undecided lanes equal t so far, hence >= t
        if (t & ((1 << j) - 1)) == 0:
            break
        j -= 1
    return res, state


@intrinsic
def _readcyclecounter(typingctx):
    def codegen(context, builder, signature, args):
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.IntType(64), []), "llvm.readcyclecounter"
        )
        return builder.call(fn, [])

    return types.int64(), codegen


@njit(**_INNER)
def tsc():
    """The CPU's time-stamp counter (for the phase benchmark)."""
    return _readcyclecounter()


def _fast_pdep() -> bool:
    """True when the host has BMI2 and its ``pdep`` is not microcoded (AMD before Zen 3)."""
    try:
        features = llvm.get_host_cpu_features()
        name = llvm.get_host_cpu_name()
    except RuntimeError:
        return False
    return bool(features.get("bmi2")) and name not in ("znver1", "znver2")


#: use the ``pdep`` instruction (a compile-time constant; the software path gives the same bits)
FAST_PDEP = _fast_pdep()


def _c64(v):
    return ir.Constant(ir.IntType(64), v)


def _word_op(args, emit, restype=types.uint64):
    """Typing result of a word intrinsic: ``(signature, codegen)``, where the code is
    ``emit(context, builder, *words)`` of the arguments as uint64 values (a signed index is the
    same bits); None (no match) unless every argument is an integer."""
    if not all(isinstance(t, types.Integer) for t in args):
        return None

    def codegen(context, builder, sig, values):
        words = [
            context.cast(builder, v, t, types.uint64) for v, t in zip(values, args, strict=True)
        ]
        return emit(context, builder, *words)

    return restype(*args), codegen


# The word helpers below are intrinsics: their few LLVM instructions are emitted at each call
# site, so a cold compile neither types nor inlines a body for each of their ~50 call sites
# (as ``inline="always"`` functions it did, at a cost of about a second).


@intrinsic
def popcount(typingctx, x):
    """Number of set bits of a word, as an int64."""
    return _word_op((x,), lambda ctx, b, x: b.ctpop(x), types.int64)


@intrinsic
def _ctpop(typingctx, x):
    """Number of set bits of a word, as a uint64 (to mix with the pool counts)."""
    return _word_op((x,), lambda ctx, b, x: b.ctpop(x))


@njit(inline="always")
def deposit_soft(src, mask):
    """Software bit deposit: the same result as ``pdep`` (one step per set bit of ``mask``)."""
    res = U0
    while mask != U0:
        low = mask & (U0 - mask)
        if src & U1:
            res |= low
        src >>= U1
        mask ^= low
    return res


def _emit_deposit(context, builder, src, mask):
    if FAST_PDEP:
        i64 = ir.IntType(64)
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(i64, [i64, i64]), "llvm.x86.bmi.pdep.64"
        )
        return builder.call(fn, [src, mask])
    u64 = types.uint64
    return context.compile_internal(builder, deposit_soft.py_func, u64(u64, u64), [src, mask])


@intrinsic
def deposit(typingctx, src, mask):
    """The low bits of ``src``, in order, placed at the set bits of ``mask`` (``pdep`` where
    the host has a fast one, :func:`deposit_soft` otherwise)."""
    return _word_op((src, mask), _emit_deposit)


@intrinsic
def _shr(typingctx, x, n):
    """``x >> n`` for 0 <= n <= 64 (a shift by the full width gives 0, not ``x``)."""

    def emit(ctx, b, x, n):
        return b.select(b.icmp_unsigned("<", n, _c64(64)), b.lshr(x, n), _c64(0))

    return _word_op((x, n), emit)


@njit(**_INNER)
def take(state, src, avail, t, bits, cand):
    """Mask with each bit of ``cand`` set independently with probability ``t / 2**bits``.

    ``src`` holds ``avail`` unused Bernoulli bits of this probability (the pool, low bits
    first); when they run short the pool is refilled with a full :func:`bernoulli` word from
    the stream in ``state``. Returns (mask, state, src, avail). Scalars only: an array passed
    into an inlined helper costs reference counting on every call.
    """
    if cand == U0 or t == 0:
        return U0, state, src, avail
    if t >= (1 << bits):
        return cand, state, src, avail
    n = _ctpop(cand)
    if n <= avail:
        return deposit(src, cand), state, _shr(src, n), avail - n
    fresh, state = bernoulli(state, t, bits, ONES)
    src |= fresh << avail  # avail < n <= 64
    used = n - avail
    return deposit(src, cand), state, _shr(fresh, used), U64 - used


@intrinsic
def _shr128(typingctx, lo, hi, m):
    """(lo, hi) as one 128-bit value shifted right by ``m`` (0 <= m < 64)."""
    pair = types.UniTuple(types.uint64, 2)

    def emit(ctx, b, lo, hi, m):
        carry = b.shl(b.shl(hi, _c64(1)), b.sub(_c64(63), m))
        return ctx.make_tuple(b, pair, [b.or_(b.lshr(lo, m), carry), b.lshr(hi, m)])

    return _word_op((lo, hi, m), emit, pair)


@njit(inline="always")
def take6(state, src, avail, t, bits, c1, c2, c3, c4, c5, c6):
    """Six masks of one probability at once, as six successive calls of :func:`take` would.

    The pool is checked once. The common case is small enough for LLVM to inline into every
    caller: the pool holds the (fewer than 64) bits the six masks need. Otherwise
    :func:`_take6_refill` tops it up. Returns (m1, ..., m6, state, src, avail).
    """
    n1 = _ctpop(c1)
    n2 = _ctpop(c2)
    n3 = _ctpop(c3)
    n4 = _ctpop(c4)
    n5 = _ctpop(c5)
    n6 = _ctpop(c6)
    n = n1 + n2 + n3 + n4 + n5 + n6
    if n < U64 and n <= avail and 0 < t < (1 << bits):  # enough bits in the pool
        m1 = deposit(src, c1)
        src >>= n1
        m2 = deposit(src, c2)
        src >>= n2
        m3 = deposit(src, c3)
        src >>= n3
        m4 = deposit(src, c4)
        src >>= n4
        m5 = deposit(src, c5)
        src >>= n5
        m6 = deposit(src, c6)
        return m1, m2, m3, m4, m5, m6, state, src >> n6, avail - n
    return _take6_refill(state, src, avail, t, bits, c1, c2, c3, c4, c5, c6, n)


@njit(**_INNER)
def _take6_refill(state, src, avail, t, bits, c1, c2, c3, c4, c5, c6, n):
    """:func:`take6` when the pool runs short (or the probability is 0 or 1).

    When the six masks need fewer than 64 bits the pool is topped up with one fresh word and
    the masks are dealt from the 128-bit concatenation, which draws the same word at the same
    point of the stream as six calls of :func:`take` would. Only very dense words fall back to
    six separate calls.
    """
    if n < U64 and 0 < t < (1 << bits):
        # avail < n < 64: one fresh word after the avail old bits
        fresh, state = bernoulli(state, t, bits, ONES)
        lo = src | (fresh << avail)
        hi = (fresh >> U1) >> (_S63 - avail)
        m1 = deposit(lo, c1)
        lo, hi = _shr128(lo, hi, _ctpop(c1))
        m2 = deposit(lo, c2)
        lo, hi = _shr128(lo, hi, _ctpop(c2))
        m3 = deposit(lo, c3)
        lo, hi = _shr128(lo, hi, _ctpop(c3))
        m4 = deposit(lo, c4)
        lo, hi = _shr128(lo, hi, _ctpop(c4))
        m5 = deposit(lo, c5)
        lo, hi = _shr128(lo, hi, _ctpop(c5))
        m6 = deposit(lo, c6)
        lo, hi = _shr128(lo, hi, _ctpop(c6))
        return m1, m2, m3, m4, m5, m6, state, lo, avail + U64 - n
    m1, state, src, avail = take(state, src, avail, t, bits, c1)
    m2, state, src, avail = take(state, src, avail, t, bits, c2)
    m3, state, src, avail = take(state, src, avail, t, bits, c3)
    m4, state, src, avail = take(state, src, avail, t, bits, c4)
    m5, state, src, avail = take(state, src, avail, t, bits, c5)
    m6, state, src, avail = take(state, src, avail, t, bits, c6)
    return m1, m2, m3, m4, m5, m6, state, src, avail


@intrinsic
def dn(typingctx, word, above):
    """A word moved one row down (bit r = row r - 1), given the word above it."""
    return _word_op(
        (word, above), lambda ctx, b, w, a: b.or_(b.shl(w, _c64(1)), b.lshr(a, _c64(63)))
    )


@intrinsic
def up(typingctx, word, below):
    """A word moved one row up (bit r = row r + 1), given the word below it."""
    return _word_op(
        (word, below), lambda ctx, b, w, d: b.or_(b.lshr(w, _c64(1)), b.shl(d, _c64(63)))
    )


def threshold(prob: float, bits: int) -> int:
    """Integer ``t`` with ``t / 2**bits`` the realised value of probability ``prob``."""
    return int(round(float(prob) * (1 << bits)))


def thresholds(probs, bits: int) -> np.ndarray:
    """:func:`threshold` of every probability of an array at once (int64): the same product
    and the same rounding (half to even, as Python's ``round``), without a Python call each."""
    return np.round(np.asarray(probs, dtype=float) * float(1 << bits)).astype(np.int64)
