"""MMX / SSE integer instructions on numpy lanes, exactly as Intel's SDM defines them.

Lane conventions (``shared/notes/simd-semantics.md``): a 16-bit lane holds
its two's complement reading ``s16(pattern)`` as an int64, a 32-bit lane
``s32(pattern)``, a byte lane its unsigned value 0..255 (``s8`` lanes for
PACKSSWB and PMADDUBSW's second operand hold -128..127). Unsigned
instructions read their 16-bit operands as ``pattern & 0xFFFF`` and return
``s16`` again, so every function maps lanes to lanes of the same kind.

Registers are arrays whose last axis is the lane index, lane 0 the least
significant. MMX registers are 64 bits (4 words, 2 dwords, 8 bytes); the
same functions serve SSE2's 128 bits.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "s8", "s16", "s32", "u16", "sat_s8", "sat_s16", "sat_u8",
    "paddw", "paddsw", "paddusw", "psubw", "psubsw", "paddd", "psubd",
    "pmullw", "pmulhw", "pmulhuw", "pmulhrsw", "pmaddwd", "pmaddubsw", "pmaxsw", "pavgw",
    "psraw", "psrad", "psrlw", "psllw", "packssdw", "packsswb", "packuswb", "punpcklbw", "punpckhbw",
    "words_from_bytes", "bytes_from_words", "to_register", "from_register",
]


def _i64(x) -> np.ndarray:
    return np.asarray(x, dtype=np.int64)


def s8(x):
    return ((_i64(x) + 0x80) & 0xFF) - 0x80


def s16(x):
    """Low 16 bits read as two's complement."""
    return ((_i64(x) + 0x8000) & 0xFFFF) - 0x8000


def s32(x):
    return ((_i64(x) + 0x80000000) & 0xFFFFFFFF) - 0x80000000


def u16(x):
    return _i64(x) & 0xFFFF


def sat_s8(x):
    return np.clip(_i64(x), -128, 127)


def sat_s16(x):
    return np.clip(_i64(x), -32768, 32767)


def sat_u8(x):
    return np.clip(_i64(x), 0, 255)


# -- add / subtract --------------------------------------------------------------
def paddw(a, b):
    """PADDW: wraps."""
    return s16(_i64(a) + b)


def paddsw(a, b):
    """PADDSW: signed saturation."""
    return sat_s16(_i64(a) + b)


def paddusw(a, b):
    """PADDUSW: unsigned saturation at 0xFFFF."""
    return s16(np.minimum(u16(a) + u16(b), 0xFFFF))


def psubw(a, b):
    return s16(_i64(a) - b)


def psubsw(a, b):
    """PSUBSW: signed saturation."""
    return sat_s16(_i64(a) - b)


def paddd(a, b):
    """PADDD: 32-bit lanes, wraps."""
    return s32(_i64(a) + b)


def psubd(a, b):
    return s32(_i64(a) - b)


# -- multiply ---------------------------------------------------------------------
def pmullw(a, b):
    """PMULLW: low 16 bits of the product (same bits signed or unsigned)."""
    return s16(_i64(a) * b)


def pmulhw(a, b):
    """PMULHW: bits 31:16 of the signed product, floor(a*b / 2^16)."""
    return (_i64(a) * b) >> 16


def pmulhuw(a, b):
    """PMULHUW: bits 31:16 of the unsigned product."""
    return s16((u16(a) * u16(b)) >> 16)


def pmulhrsw(a, b):
    """PMULHRSW: (a*b + 0x4000) >> 15, low 16 bits (0x8000 * 0x8000 wraps to 0x8000)."""
    return s16((_i64(a) * b + 0x4000) >> 15)


def pmaddwd(a, b):
    """PMADDWD: d[j] = a[2j]*b[2j] + a[2j+1]*b[2j+1] in 32 bits.

    Exact except when all four words are 0x8000 (2^31 wraps to -2^31).
    """
    p = _i64(a) * b
    return s32(p[..., 0::2] + p[..., 1::2])


def pmaddubsw(a_u8, b_s8):
    """PMADDUBSW: unsigned bytes of a times signed bytes of b, pairs added with s16 saturation."""
    p = _i64(a_u8) * _i64(b_s8)
    return sat_s16(p[..., 0::2] + p[..., 1::2])


# -- SSE's integer additions to MMX (Pentium III) -----------------------------------
def pmaxsw(a, b):
    """PMAXSW: signed 16-bit maximum."""
    return np.maximum(s16(a), s16(b))


def pavgw(a, b):
    """PAVGW: unsigned 16-bit average rounded up, (a + b + 1) >> 1 on the u16 patterns."""
    return s16((u16(a) + u16(b) + 1) >> 1)


# -- shifts (count saturates at the lane width, as MMX does) -------------------------
def psraw(a, count: int):
    """PSRAW: arithmetic right shift; a count above 15 fills with the sign bit."""
    return _i64(a) >> min(int(count), 15)


def psrad(a, count: int):
    return _i64(a) >> min(int(count), 31)


def psrlw(a, count: int):
    """PSRLW: logical right shift of the 16-bit pattern; a count above 15 gives 0."""
    if int(count) > 15:
        return np.zeros_like(_i64(a))
    return s16(u16(a) >> int(count))


def psllw(a, count: int):
    """PSLLW: left shift of the 16-bit pattern; a count above 15 gives 0."""
    if int(count) > 15:
        return np.zeros_like(_i64(a))
    return s16(u16(a) << int(count))


# -- pack / unpack ---------------------------------------------------------------------
def packssdw(a, b):
    """PACKSSDW: s32 lanes of a then b to s16 with signed saturation."""
    return np.concatenate([sat_s16(a), sat_s16(b)], axis=-1)


def packsswb(a, b):
    """PACKSSWB: s16 lanes of a then b to s8 with signed saturation."""
    return np.concatenate([sat_s8(a), sat_s8(b)], axis=-1)


def packuswb(a, b):
    """PACKUSWB: s16 lanes of a then b to u8, clamped to 0..255."""
    return np.concatenate([sat_u8(a), sat_u8(b)], axis=-1)


def punpcklbw(a, b):
    """PUNPCKLBW: interleave the low half of the bytes: a0, b0, a1, b1, ..."""
    a, b = _i64(a), _i64(b)
    half = a.shape[-1] // 2
    out = np.empty(a.shape[:-1] + (2 * half,), dtype=np.int64)
    out[..., 0::2] = a[..., :half]
    out[..., 1::2] = b[..., :half]
    return out


def punpckhbw(a, b):
    """PUNPCKHBW: interleave the high half of the bytes: a4, b4, a5, b5, ... (for 8-byte registers)."""
    a, b = _i64(a), _i64(b)
    half = a.shape[-1] // 2
    out = np.empty(a.shape[:-1] + (2 * half,), dtype=np.int64)
    out[..., 0::2] = a[..., half:]
    out[..., 1::2] = b[..., half:]
    return out


def words_from_bytes(b):
    """Little-endian byte lanes to s16 word lanes (a register reinterpreted)."""
    b = _i64(b)
    return s16(b[..., 0::2] | (b[..., 1::2] << 8))


def bytes_from_words(w):
    w = u16(w)
    out = np.empty(w.shape[:-1] + (2 * w.shape[-1],), dtype=np.int64)
    out[..., 0::2] = w & 0xFF
    out[..., 1::2] = w >> 8
    return out


# -- registers as 64-bit patterns (for the C oracle and golden files) --------------------
def to_register(lanes, lane_bits: int) -> np.ndarray:
    """Lanes (last axis, lane 0 lowest) to uint64 patterns of one 64-bit register."""
    lanes = _i64(lanes)
    mask = (1 << lane_bits) - 1
    reg = np.zeros(lanes.shape[:-1], dtype=np.uint64)
    for i in range(lanes.shape[-1]):
        reg |= (lanes[..., i] & mask).astype(np.uint64) << np.uint64(i * lane_bits)
    return reg


def from_register(reg, lane_bits: int, signed: bool) -> np.ndarray:
    reg = np.asarray(reg, dtype=np.uint64)
    n = 64 // lane_bits
    mask = np.uint64((1 << lane_bits) - 1)
    lanes = np.stack([((reg >> np.uint64(i * lane_bits)) & mask).astype(np.int64) for i in range(n)], axis=-1)
    if signed:
        lanes = np.where(lanes >= (1 << (lane_bits - 1)), lanes - (1 << lane_bits), lanes)
    return lanes
