"""Exact float-to-fixed conversion: every frame constant, register and edge
quantisation of docs/datapath.md ("Float to fixed, exactly") is computed from
the exact value of its float64 inputs and rounded once.

A finite float64 is a dyadic rational ``n * 2^e`` (n, e integers), and so is a
product of them: ``scale_i * lu * lu * 2^F`` is an exact ``(n, e)`` pair, and
rounding it to an integer is integer arithmetic. No float operation touches a
value before its one rounding (float64 ``floor(x + 0.5)`` is not round half up:
``x + 0.5`` itself rounds, so 0.49999999999999994 would give 1).
"""

from __future__ import annotations

import math

import numpy as np

from ._formats import Format, Rounding, round_up

__all__ = ["Dyadic", "dyadic", "product", "round_dyadic", "light_terms", "fits", "quantise_real"]

#: ``(n, e)``: the real number n * 2^e.
Dyadic = tuple[int, int]


def dyadic(x: float) -> Dyadic:
    """The exact value of a finite float64 (or int) as ``(n, e)``."""
    n, d = float(x).as_integer_ratio()  # d is a power of two
    return n, -(d.bit_length() - 1)


def product(*xs: Dyadic) -> Dyadic:
    n, e = 1, 0
    for xn, xe in xs:
        n *= xn
        e += xe
    return n, e


def round_dyadic(x: Dyadic, shift: int, mode: Rounding) -> int:
    """``x * 2^shift`` rounded to an integer by ``mode``, exactly."""
    n, e = x
    e += shift
    if e >= 0:
        return n << e
    s = -e
    q = n >> s  # floor (Python's >> on int is floor for negatives too)
    r = n - (q << s)  # remainder in [0, 2^s)
    return q + (1 if round_up(mode, n < 0, q, r, 1 << (s - 1)) else 0)


def light_terms(lu: float, lv: float) -> list[Dyadic]:
    """m = (lu^2, lv^2, lu*lv, lu, lv, 1), exactly (no float64 product is formed)."""
    u, v = dyadic(lu), dyadic(lv)
    return [product(u, u), product(v, v), product(u, v), u, v, (1, 0)]


def fits(value: int, bits: int, signed: bool = True) -> bool:
    if signed:
        return -(1 << (bits - 1)) <= value < (1 << (bits - 1))
    return 0 <= value < (1 << bits)


def quantise_real(x, fmt: Format) -> tuple[np.ndarray, int]:
    """Real values (float64 array) at a datapath's edge: RND to ``fmt`` exactly, then SAT.

    Returns the raw int64 values and how many saturated. Exact because scaling by
    a power of two is exact in float64 (values are first clipped to just beyond
    the format's range, so nothing overflows to inf, and anything that would
    underflow rounds to 0 either way), ``floor`` is exact, and ``y - floor(y)``
    is exact for every finite y.
    """
    if fmt.bits > 53:
        raise ValueError(f"quantise_real holds formats of up to 53 bits (float64's integers), not {fmt}")
    x = np.asarray(x, dtype=np.float64)
    lim = math.ldexp(1.0, fmt.bits - fmt.frac_bits + 1)  # beyond either end of the format: saturates anyway
    y = np.clip(x, -lim, lim)  # a new array: the steps below work in place (light maps are frame-sized)
    y *= math.ldexp(1.0, fmt.frac_bits)
    raw = np.floor(y)
    y -= raw  # the fraction, exactly
    raw += y >= 0.5  # round half up: an integer plus 0 or 1, exact
    saturated = 0
    if raw.size and not (fmt.min_raw <= raw.min() and raw.max() <= fmt.max_raw):
        saturated = int(np.count_nonzero((raw < fmt.min_raw) | (raw > fmt.max_raw)))
        np.clip(raw, fmt.min_raw, fmt.max_raw, out=raw)
    return raw.astype(np.int64), saturated
