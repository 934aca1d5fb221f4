"""Word-level helpers of the bit-plane kernels (Numba).

Layout: a plane is a ``uint64[W, NW]`` array; bit ``b`` of word ``k`` of column ``c`` is the cell
in row ``64 * k + b`` of that column. A state is seven such planes, one per channel.

Random bits come from SplitMix64, one stream per replica. A Bernoulli mask with probability
``t / 2**bits`` is realised exactly by comparing, lane by lane, a ``bits``-bit uniform integer
with ``t``: the integer's bits are drawn most significant first, one random word per bit, and the
draw stops as soon as every lane that matters is decided, so a coin costs one word and a mask
over few candidate cells costs a handful.
"""

from __future__ import annotations

import numpy as np
from numba import njit

U0 = np.uint64(0)
U1 = np.uint64(1)
ONES = np.uint64(0xFFFFFFFFFFFFFFFF)
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S63 = np.uint64(63)


@njit(inline="always", cache=True)
def next_word(s):
    """SplitMix64: the next 64 random bits and the new state of the stream in state ``s``."""
    s = s + _GOLDEN
    z = (s ^ (s >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31), s


@njit(inline="always", cache=True)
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


@njit(inline="always", cache=True)
def popcount(x):
    """Number of set bits of a uint64."""
    x = x - ((x >> np.uint64(1)) & np.uint64(0x5555555555555555))
    x = (x & np.uint64(0x3333333333333333)) + ((x >> np.uint64(2)) & np.uint64(0x3333333333333333))
    x = (x + (x >> np.uint64(4))) & np.uint64(0x0F0F0F0F0F0F0F0F)
    return np.int64((x * np.uint64(0x0101010101010101)) >> np.uint64(56))


@njit(inline="always", cache=True)
def down_word(col, k, nw, h, per_y):
    """Word ``k`` of the column moved one row down: bit r of the result is row r - 1."""
    w = col[k] << U1
    if k > 0:
        w |= col[k - 1] >> _S63
    elif per_y:
        last = h - 1
        w |= (col[last >> 6] >> np.uint64(last & 63)) & U1
    return w


@njit(inline="always", cache=True)
def up_word(col, k, nw, h, per_y):
    """Word ``k`` of the column moved one row up: bit r of the result is row r + 1."""
    w = col[k] >> U1
    if k < nw - 1:
        w |= col[k + 1] << _S63
    if per_y and k == (h - 1) >> 6:
        w |= (col[0] & U1) << np.uint64((h - 1) & 63)
    return w


@njit(inline="always", cache=True)
def neighbour_word(plane, d, c, k, w_, nw, h, per_y, per_x):
    """Word ``k`` of column ``c`` of the plane seen through direction ``d``.

    Bit r of the result is the plane's value at the neighbour in direction ``d`` of cell
    ``(64 k + r, c)``; neighbours off the grid read as 0 (unless wrapped by periodicity).
    """
    if d == 1:
        return down_word(plane[c], k, nw, h, per_y)
    if d == 4:
        return up_word(plane[c], k, nw, h, per_y)
    even = (c & 1) == 0
    if d == 2 or d == 3:
        cc = c + 1
    else:
        cc = c - 1
    if cc < 0 or cc >= w_:
        if not per_x:
            return U0
        cc = cc % w_
    col = plane[cc]
    if d == 2 or d == 6:
        if even:
            return down_word(col, k, nw, h, per_y)
        return col[k]
    # d == 3 or d == 5
    if even:
        return col[k]
    return up_word(col, k, nw, h, per_y)


def threshold(prob: float, bits: int) -> int:
    """Integer ``t`` with ``t / 2**bits`` the realised value of probability ``prob``."""
    return int(round(float(prob) * (1 << bits)))
