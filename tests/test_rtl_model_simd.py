"""rtl_model's SIMD semantics against the real MMX/SSE/SSSE3 instructions."""

from __future__ import annotations

import numpy as np
import pytest

from rtl_model import _simd as simd
from tests.oracle.build import require_x86_compiler, run_pairs

RNG = np.random.default_rng(2001)
EDGES16 = np.array([0, 1, -1, 2, -2, 127, 128, 255, 256, 0x3FFF, 0x4000, -0x4000, -0x4001,
                    0x7FFE, 0x7FFF, -0x8000, -0x7FFF, 0x00FF, -0x0100, 0x1234, -0x1235])
EDGES32 = np.array([0, 1, -1, 0x7FFF, 0x8000, -0x8000, -0x8001, 0xFFFF, 0x10000, 0x7FFFFFFF, -0x80000000,
                    0x7FFFFFFE, -0x7FFFFFFF, 0x3FFFFFFF, 0x40000000])


@pytest.fixture(scope="module")
def oracle(tmp_path_factory):
    return require_x86_compiler(tmp_path_factory.mktemp("oracle"), "simd_oracle.c")


def _regs(lanes, bits):
    return simd.to_register(np.asarray(lanes).reshape(-1, 64 // bits), bits)


def _exhaustive_16(sweep_size=40):
    """All 2^16 values of one operand against a sweep of the other (edges plus random), then
    all edge pairs, then 10^6 random pairs; as 16-bit lane arrays (a, b)."""
    every = np.arange(-0x8000, 0x8000)
    sweep = np.concatenate([EDGES16, RNG.integers(-0x8000, 0x8000, sweep_size - EDGES16.size)])
    a1 = np.tile(every, sweep.size)
    b1 = np.repeat(sweep, every.size)
    ea, eb = np.meshgrid(EDGES16, EDGES16)
    ra, rb = RNG.integers(-0x8000, 0x8000, (2, 10**6))
    a = np.concatenate([a1, b1, ea.ravel(), ra])  # each operand gets its turn at being exhaustive
    b = np.concatenate([b1, a1, eb.ravel(), rb])
    pad = (-a.size) % 4
    return np.pad(a, (0, pad)), np.pad(b, (0, pad))


WORD_OPS = ["paddw", "paddsw", "paddusw", "psubw", "psubsw", "pmullw", "pmulhw", "pmulhuw", "pmulhrsw", "pmaxsw",
            "pavgw"]


@pytest.fixture(scope="module")
def words():
    return _exhaustive_16()


@pytest.mark.parametrize("op", WORD_OPS)
def test_word_ops_exhaustive(oracle, words, op):
    a, b = words
    want = run_pairs(oracle, op, _regs(a, 16), _regs(b, 16))
    got = _regs(getattr(simd, op)(a, b), 16)
    assert np.array_equal(got, want)


def test_pmaddwd_exhaustive_and_the_0x8000_corner(oracle, words):
    a, b = words
    a = np.concatenate([a, np.full(4, -0x8000)])
    b = np.concatenate([b, np.full(4, -0x8000)])  # all four words 0x8000: wraps to 0x80000000
    got = simd.to_register(simd.pmaddwd(a.reshape(-1, 4), b.reshape(-1, 4)), 32)
    want = run_pairs(oracle, "pmaddwd", _regs(a, 16), _regs(b, 16))
    assert np.array_equal(got, want)
    assert simd.pmaddwd(np.full(4, -0x8000), np.full(4, -0x8000)).tolist() == [-2**31, -2**31]


@pytest.mark.parametrize("op", ["paddd", "psubd"])
def test_dword_ops(oracle, op):
    ea, eb = np.meshgrid(EDGES32, EDGES32)
    a = np.concatenate([ea.ravel(), RNG.integers(-2**31, 2**31, 10**6)])
    b = np.concatenate([eb.ravel(), RNG.integers(-2**31, 2**31, 10**6)])
    a, b = np.pad(a, (0, a.size % 2)), np.pad(b, (0, b.size % 2))
    got = _regs(getattr(simd, op)(a, b), 32)
    assert np.array_equal(got, run_pairs(oracle, op, _regs(a, 32), _regs(b, 32)))


def test_pmaddubsw(oracle):
    ub = np.arange(256)
    sb = np.arange(-128, 128)
    a_pairs, b_pairs = np.meshgrid(ub, sb)  # every u8 x s8 product in lane 0, saturating partner in lane 1
    n = a_pairs.size
    a = np.stack([a_pairs.ravel(), np.full(n, 255)], -1)
    b = np.stack([b_pairs.ravel(), np.where(b_pairs.ravel() >= 0, 127, -128)], -1)
    ra = RNG.integers(0, 256, (10**6, 2))
    rb = RNG.integers(-128, 128, (10**6, 2))
    a = np.concatenate([a, ra]).reshape(-1, 8)
    b = np.concatenate([b, rb]).reshape(-1, 8)
    got = simd.to_register(simd.pmaddubsw(a, b), 16)
    want = run_pairs(oracle, "pmaddubsw", simd.to_register(a, 8), simd.to_register(b, 8))
    assert np.array_equal(got, want)


@pytest.mark.parametrize("op, bits", [("psraw", 16), ("psrad", 32), ("psrlw", 16), ("psllw", 16)])
def test_shifts_every_count_including_beyond_the_lane(oracle, words, op, bits):
    a = words[0][: 4 * 40000] if bits == 16 else RNG.integers(-2**31, 2**31, 80000)
    regs = _regs(a, bits)
    lanes = simd.from_register(regs, bits, True)
    for count in list(range(0, 70)) + [2**32, 2**63]:
        got = simd.to_register(getattr(simd, op)(lanes, count), bits)
        want = run_pairs(oracle, op, regs, np.full(regs.size, count, dtype=np.uint64))
        assert np.array_equal(got, want), count


@pytest.mark.parametrize("op, src_bits, dst_bits", [("packssdw", 32, 16), ("packsswb", 16, 8), ("packuswb", 16, 8)])
def test_packs(oracle, op, src_bits, dst_bits):
    edges = EDGES32 if src_bits == 32 else EDGES16
    lo, hi = -(2 ** (src_bits - 1)), 2 ** (src_bits - 1)
    per = 64 // src_bits
    a = np.concatenate([np.resize(edges, per * 64), RNG.integers(lo, hi, per * 250000)]).reshape(-1, per)
    b = np.concatenate([np.resize(edges[::-1], per * 64), RNG.integers(lo, hi, per * 250000)]).reshape(-1, per)
    out = getattr(simd, op)(a, b)
    got = simd.to_register(out, dst_bits)
    want = run_pairs(oracle, op, simd.to_register(a, src_bits), simd.to_register(b, src_bits))
    assert np.array_equal(got, want)


def test_punpckhbw(oracle):
    a = RNG.integers(0, 256, (100000, 8))
    b = RNG.integers(0, 256, (100000, 8))
    got = simd.to_register(simd.punpckhbw(a, b), 8)
    assert np.array_equal(got, run_pairs(oracle, "punpckhbw", simd.to_register(a, 8), simd.to_register(b, 8)))


def test_punpcklbw_zero_extends_bytes(oracle):
    a = RNG.integers(0, 256, (100000, 8))
    b = RNG.integers(0, 256, (100000, 8))
    b[:50000] = 0
    got = simd.to_register(simd.punpcklbw(a, b), 8)
    assert np.array_equal(got, run_pairs(oracle, "punpcklbw", simd.to_register(a, 8), simd.to_register(b, 8)))
    words = simd.words_from_bytes(simd.punpcklbw(a[:5], np.zeros((5, 8), int)))
    assert np.array_equal(words, a[:5, :4])  # with a zero source: u8 -> u16
