"""RTIViewer's default rendering of one texel, in exact rationals rounded to float32 by hand.

An oracle for ptm._rtiviewer that shares none of numpy's float32: every
value is a Fraction, and every C++ float operation is the exact result
rounded by `f32` (nearest, ties to even, 24-bit significand, subnormals
below 2^-126). The sequence of operations is read again from RTIViewer's
source (ptm.cpp loadData, ptmCoeffVectorized.h, defaultrendering.h, util.h,
lightControl.h calcLightVector) rather than from ptm._rtiviewer.
"""

from __future__ import annotations

from fractions import Fraction
from math import isqrt

_MANT = 24
_EMIN = -126  # smallest normal exponent: values below 2^-126 keep a fixed quantum of 2^-149


def nearest(x: Fraction, mant: int, emin: int, emax: int) -> Fraction:
    """The binary floating-point value nearest ``x`` with a ``mant``-bit significand, smallest normal
    exponent ``emin`` (a fixed quantum of 2^(emin - mant + 1) below it) and largest exponent ``emax``,
    ties to even (finite results only). Integer arithmetic on the numerator and denominator throughout
    (the oracle's hot spot: a Fraction power or comparison costs a gcd each)."""
    x = Fraction(x)
    n, d = x.numerator, x.denominator  # d > 0, the fraction in lowest terms
    if n == 0:
        return Fraction(0)
    sign = -1 if n < 0 else 1
    n = abs(n)
    e = n.bit_length() - d.bit_length()  # 2^(e-1) < n/d < 2^(e+1): one step down at most
    if (n << -e if e < 0 else n) < (d << e if e > 0 else d):
        e -= 1  # now 2^e <= n/d < 2^(e+1)
    quantum_exp = max(e, emin) - (mant - 1)
    num, den = (n, d << quantum_exp) if quantum_exp >= 0 else (n << -quantum_exp, d)  # n/d / 2^quantum_exp
    q, r = divmod(num, den)
    if 2 * r > den or (2 * r == den and q % 2 == 1):
        q += 1
    out = Fraction(sign * q << quantum_exp) if quantum_exp >= 0 else Fraction(sign * q, 1 << -quantum_exp)
    assert q.bit_length() + quantum_exp <= emax + 1, "overflow: not modelled"  # q 2^quantum_exp < 2^(emax + 1)
    return out


def f32(x: Fraction) -> Fraction:
    """The float32 nearest ``x``, ties to even (finite results only)."""
    return nearest(x, _MANT, _EMIN, 127)


def f32_sqrt(x: Fraction) -> Fraction:
    """The float32 nearest sqrt(x) for a float32 ``x`` >= 0 (no ties: a tie would need a
    49-bit odd square equal to a 24-bit significand)."""
    if x == 0:
        return Fraction(0)
    k = 200  # bits of headroom: floor(sqrt(x * 4^k)) carries far more than 24 bits
    big = x * Fraction(4) ** k
    n = big.numerator // big.denominator
    root = isqrt(n)
    exact = root * root == n and big.denominator == 1
    # root <= sqrt(x) 2^k < root + 1; nudge by half a unit below any rounding point unless exact
    approx = Fraction(root) + (0 if exact else Fraction(1, 2))
    return f32(approx / Fraction(2) ** k)


def light(lu: float, lv: float) -> tuple[Fraction, Fraction]:
    """calcLightVector's clamp and normalisation, float32 step by step."""
    x, y = f32(Fraction(lu)), f32(Fraction(lv))
    d = f32_sqrt(f32(f32(x * x) + f32(y * y)))
    if d > 1:
        x, y = f32(x / d), f32(y / d)
    inner = f32(f32(1 - f32(x * x)) - f32(y * y))
    z = f32_sqrt(inner) if inner > 0 else Fraction(0)
    norm = f32_sqrt(f32(f32(f32(x * x) + f32(y * y)) + f32(z * z)))
    if norm > 0:
        x, y = f32(x / norm), f32(y / norm)
    return x, y


def coefficient(c: int, bias: int, scale: float) -> int:
    """static_cast<int>((c - bias[i]) * scale[i]) with float scale[i] = (float) toDouble()."""
    product = f32(f32(Fraction(c - bias)) * f32(Fraction(scale)))
    return int(product)  # int() of a Fraction truncates toward zero, as static_cast<int>


def eval_poly(a: list[int], x: Fraction, y: Fraction) -> Fraction:
    """float r = a[5]; for i in 0..4: r += a[i] * m[i], m = (x*x, y*y, x*y, x, y)."""
    m = [f32(x * x), f32(y * y), f32(x * y), x, y]
    r = f32(Fraction(a[5]))
    for i in range(5):
        r = f32(r + f32(f32(Fraction(a[i])) * m[i]))
    return r


def tobyte(v: Fraction) -> int:
    if v < 0:
        return 0
    if v > 255:
        return 255
    return int(v)


def texel_lrgb(coeffs, rgb, scale, bias, lu: float, lv: float) -> list[int]:
    a = [coefficient(int(c), int(b), float(s)) for c, b, s in zip(coeffs, bias, scale)]
    x, y = light(lu, lv)
    lum = f32(eval_poly(a, x, y) / 255)
    return [tobyte(f32(Fraction(int(c)) * lum)) for c in rgb]


def texel_rgb(coeffs_by_channel, scale, bias, lu: float, lv: float) -> list[int]:
    x, y = light(lu, lv)
    out = []
    for coeffs in coeffs_by_channel:
        a = [coefficient(int(c), int(b), float(s)) for c, b, s in zip(coeffs, bias, scale)]
        out.append(tobyte(eval_poly(a, x, y)))
    return out
