"""The random-bit machinery of the kernels: bit deposit, Bernoulli pools, six masks at once.

Rates are checked against their binomial standard error with fixed seeds (|z| < 4, a false
alarm probability of 6e-5 per check); everything else is exact.
"""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from lga.engine import bitops
from lga.engine.bitops import U0, bernoulli, deposit, deposit_soft, next_word, popcount, take, take6


def pdep_reference(src: int, mask: int) -> int:
    out, j = 0, 0
    for b in range(64):
        if mask >> b & 1:
            out |= (src >> j & 1) << b
            j += 1
    return out


@njit
def _deposit_both(src, mask):
    return deposit(src, mask), deposit_soft(src, mask)


def test_deposit_hardware_and_software_agree_with_the_definition():
    rng = np.random.default_rng(1)
    words = rng.integers(0, 2**63, size=(400, 2), dtype=np.int64).astype(np.uint64)
    words[:100, 1] &= words[100:200, 0]  # sparse masks too
    words[0, 1] = np.uint64(2**64 - 1)
    words[1, 1] = 0
    for src, mask in words:
        fast, soft = _deposit_both(src, mask)
        assert int(fast) == int(soft) == pdep_reference(int(src), int(mask))
    assert isinstance(bitops.FAST_PDEP, bool)


def test_word_intrinsics_against_python_integers(monkeypatch):
    """The word helpers emit their own instructions (intrinsics); checked on random words and
    the edge shifts, with ``deposit`` compiled both ways (the flag is read when a caller is
    compiled, so a function compiled under the patched flag takes the software path)."""
    rng = np.random.default_rng(3)
    words = rng.integers(0, 2**63, size=(200, 2), dtype=np.int64).astype(np.uint64) * 2 + 1
    full = 2**64 - 1
    for fast in sorted({bitops.FAST_PDEP, False}):  # pdep only where the host has it
        monkeypatch.setattr(bitops, "FAST_PDEP", fast)

        @njit
        def ops(a, b, n):
            lo, hi = bitops._shr128(a, b, n)
            shifts = bitops._shr(a, n), bitops._shr(a, np.uint64(64))
            return deposit(a, b), popcount(b), bitops.dn(a, b), bitops.up(a, b), *shifts, lo, hi

        for i, (a, b) in enumerate(words):
            n = i % 64
            ai, bi = int(a), int(b)
            got = [int(v) for v in ops(a, b, np.uint64(n))]
            dn = ((ai << 1) | (bi >> 63)) & full
            up = (ai >> 1) | ((bi << 63) & full)
            lo128 = (((bi << 64) | ai) >> n) & full
            want = [pdep_reference(ai, bi), bin(bi).count("1"), dn, up, ai >> n, 0, lo128, bi >> n]
            assert got == want, (fast, ai, bi, n)


@njit
def _take_run(n, seed, t, bits, density_shift):
    """Deal masks over pseudo-random candidate words; return hits, candidates, violations."""
    s = np.uint64(seed)
    src = U0
    avail = U0
    hits = 0
    cands = 0
    bad = 0
    for i in range(n):
        a, s = next_word(s)
        b, s = next_word(s)
        cand = a & b & (a >> np.uint64(density_shift)) if i % 4 else a | b
        m, s, src, avail = take(s, src, avail, t, bits, cand)
        if m & ~cand:
            bad += 1
        if avail > 64 or (avail < 64 and (src >> avail) != 0):
            bad += 1
        hits += popcount(m)
        cands += popcount(cand)
    return hits, cands, bad


@pytest.mark.parametrize("t", [1, 1311, 13107, 32768, 65535])
def test_take_realises_its_probability_and_stays_inside_the_candidates(t):
    hits, cands, bad = _take_run(40_000, 12345 + t, t, 16, 3)
    assert bad == 0
    p = t / 2**16
    z = (hits / cands - p) / np.sqrt(p * (1 - p) / cands)
    assert abs(z) < 4, z


@njit
def _take6_vs_take(n, seed, t, bits, dense_every):
    """take6 against six calls of take from the same state; return mismatches."""
    s = np.uint64(seed)
    src = U0
    avail = U0
    bad = 0
    c = np.zeros(6, np.uint64)
    for i in range(n):
        for j in range(6):
            a, s = next_word(s)
            b, s = next_word(s)
            c[j] = a | b if i % dense_every == 0 else a & b & (a >> np.uint64(2 + j))
        r6 = take6(s, src, avail, t, bits, c[0], c[1], c[2], c[3], c[4], c[5])
        s1 = s
        src1 = src
        av1 = avail
        for j in range(6):
            m, s1, src1, av1 = take(s1, src1, av1, t, bits, c[j])
            if m != r6[j]:
                bad += 1
        if s1 != r6[6] or src1 != r6[7] or av1 != r6[8]:
            bad += 1
        s, src, avail = r6[6], r6[7], r6[8]
    return bad


@pytest.mark.parametrize("t", [0, 1311, 13107, 32768, 65536])
def test_take6_deals_exactly_what_six_takes_would(t):
    # sparse words exercise the fast path and the one-refill path, every 5th word is dense
    # (more than 64 candidates) and takes the fallback
    assert _take6_vs_take(20_000, 99 + t, t, 16, 5) == 0


@njit
def _full_words(n, seed, t, bits):
    s = np.uint64(seed)
    hits = 0
    for _ in range(n):
        m, s = bernoulli(s, t, bits, np.uint64(0xFFFFFFFFFFFFFFFF))
        hits += popcount(m)
    return hits


@pytest.mark.parametrize("t,bits", [(13107, 16), (6554, 16), (77, 8), (3, 4)])
def test_full_bernoulli_words_realise_t_over_two_to_the_bits(t, bits):
    n = 20_000
    hits = _full_words(n, 7, t, bits)
    p = t / 2**bits
    z = (hits / (64 * n) - p) / np.sqrt(p * (1 - p) / (64 * n))
    assert abs(z) < 4, z
