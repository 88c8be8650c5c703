"""jpview's relighting of one texel (HP Labs' Java PTM viewer, Clifford Lyon, 2004), one Java
operation at a time, in plain Python.

An oracle for ptm._jpview written from jpview's Java source, not from ptm._jpview and without
numpy: every Java float operation is done on Python floats and rounded to binary32 by `f32`, every
int operation is wrapped to 32 bits by `i32`, so the two readings share nothing but the source.

What was read
-------------
github:synergynet/synergynet3.1 at commit 9dd05da (the 2004 files as imported in 2015), directory
synergynet3-museum/synergynet3-museum-table/src/main/java/jpview/:
io/PTMIO.java (cFinal), io/LRGBReader.java, io/RGBReader.java, ptms/LRGBPTM.java, ptms/RGBPTM.java,
ptms/HPNormals.java, graphics/GraphicsGems.java, graphics/Vec3f.java, Utils.java,
transforms/DirectionalLightOp.java, transforms/DiffuseGainOp.java, transforms/SpecularOp.java,
transforms/NormalMapOp.java (CRLF files; line numbers are those of that commit).

Java semantics modelled
-----------------------
* float: IEEE binary32, round to nearest even, after every operation. `f32` rounds the double
  result of one Python operation on float32 operands; for + - * / and sqrt that equals the
  float32 result (double has >= 2*24 + 2 bits, so the double rounding is innocuous). Overflow
  gives +-inf, and x / 0, 0 / 0, inf - inf give what IEEE says (Python would raise on / 0, so
  every division goes through `_ddiv`). int -> float conversion rounds to nearest (`i2f`).
* double: Python float, with Java's left-to-right order of every expression kept as written
  (Python's precedence and associativity of + - * / and unary minus are Java's).
* int: 32-bit two's complement, wrapping on + - * (`i32`); `>>` is arithmetic (Python's >> on an
  int is a floor, as Java's on an int).
* (int) of a float or double (`f2i`): truncation toward zero, NaN -> 0, saturating at
  Integer.MIN_VALUE / MAX_VALUE.
* Math.round(float) -> int (`round_f`): floor(x + 1/2) computed exactly (ties toward +inf), NaN -> 0,
  saturating. That is the Java 7+ definition. Java <= 6 (jpview's time) computed floor(x + 0.5f)
  with a float add; over all floats that differs only for 0.49999997f (-> 1) and the odd integers
  of magnitude in [2^23, 2^24) (-> x + 1). The old rule is not modelled: it matters only for a light
  term from u*256 = 0.49999997f, or a specular sum that large (an intensity in the tens of
  thousands).
* Math.max / Math.min on floats: NaN if either is NaN; max(0f, -0f) is 0f, min(0f, -0f) is -0f.
* Math.sqrt: IEEE, exactly Python's math.sqrt (NaN for x < 0 instead of Python's ValueError).
  Math.pow, Math.cos, Math.sin, Math.acos: Python's math module, i.e. the C library's libm on
  finite arguments, with Java's special cases (NaN for acos outside [-1, 1], cos/sin of +-inf,
  pow(+-1, +-inf)). A JVM's Math functions are only specified to within 1 ulp (HotSpot uses its own
  intrinsics), so on rare arguments a JVM may differ from libm in the last bit; that can move a
  normal found on the circle (cos/sin samples, cbrt, acos) or a phong table entry (pow) by one
  float32 ulp, or flip a near-tie comparison. This oracle calls the same libm as ptm._jpview, so
  it shares that difference and cannot see it: a run of jpview's own classes on a JVM did (a rim
  normal's z, 0 here against 1.4e-8 there, no image byte; docs/reflectance.md).
* A Java double expression is FP-strict on any SSE2 JVM (and always from Java 17); the extended
  exponent range an x87 JVM could use without `strictfp` is not modelled.
* Java arrays are zero-filled and bounds-checked: the root solvers write into `_JavaArray`, which
  raises `JavaException` ("ArrayIndexOutOfBoundsException") where Java would throw.

Inputs
------
* Coefficients are the ints jpview holds (LRGBReader L113, RGBReader L123): `coefficients`.
* A light is the float pair (u, v) jpview derives from the mouse (DirectionalLightOp L142-146; the
  oracle takes them directly, rounded to float32; `mouse_to_light` does the mouse mapping).
* kd, ks and the diffuse gain are the floats the ops read from the PTM (getKDiff, getKSpec,
  getDGain), given as Python floats and rounded to float32 here; exp is the int getExp.
  LRGBPTM.setDGain clamps to >= 1.0f (LRGBPTM L613-614) before the op ever sees a gain; RGBPTM's
  setter does not (RGBPTM L273-276). The diffuse-gain functions take the value the op reads, so
  apply `lrgb_set_dgain` first to model the GUI path for an LRGB PTM.
* Luminance: the ops use `_lum = Math.round(getLuminance() * 256)`; the default 1.0 gives 256
  (LRGBPTM L701). The LRGB functions take an optional `lum`; the RGB ops do not use it (the
  directional and diffuse-gain RGB paths have it commented out) except SpecularOp.RGBXform.

Modelled as written, though surprising
--------------------------------------
* HPNormals L190 ``length2d = n0*n0 + n1*n0``: an interior maximum inside the disk can be sent
  to the circle, and one outside it kept and projected radially (disc < 0 -> n2 = 0).
* HPNormals L59-63 (the "TODO" quadric): with a2 = a3 = 0 and db1 = 0, db2 is -0.0, q = 0 / -0 is
  NaN and the circle search fails, leaving the stationary point (0, 0): a1 v^2 + 2 a1 v (a0 = a2 =
  a3 = 0), whose maximum on the disk is at (0, 1) or (0, -1), gets the normal (0, 0, 1).
* HPNormals L46-47 leaves db4 out of the "constant on the circle" test.
* A maximum found on the circle has 1 - n0^2 - n1^2 of a few 1e-17, so n2 is often ~1e-8, not 0.
* DiffuseGainOp L208-211: float rounding puts lu^2 + lv^2 of many horizontal normals just above 1,
  so the rescale runs (about 6% of them in a random sample); its second line uses the new lu.
* DiffuseGainOp L315-317 swaps green and blue in the RGB output.
* SpecularOp: e = 255, not 256, without an environment map (L264); LRGB has no N.L term and its
  specular part is scaled by the luminance I, not the albedo (L300-307); RGB triples ks (L90),
  leaves N.L unclamped and applies _lum (L128, L175) where the other RGB ops do not; phong's
  largest index is 999, so k never reaches 1.
* GraphicsGems cbrt (L66-72) returns 0 for NaN.

What could not be determined from the source
--------------------------------------------
* Which JDK's Math.round / Math.pow / Math.cos jpview ran on (see above).
* Environment maps (EnvironmentMap.getMapIndex / rotatedMap) are not modelled: the specular
  functions are the no-environment-map path (e = 255), the directional ones the useEnv() false path.
"""

from __future__ import annotations

import math
import struct
from fractions import Fraction

__all__ = [
    "INT_MAX",
    "INT_MIN",
    "JavaException",
    "coefficients",
    "diffuse_gain_coefficients",
    "diffuse_gain_lrgb",
    "diffuse_gain_rgb",
    "f2i",
    "f32",
    "i2f",
    "i32",
    "intensity",
    "light_terms",
    "lrgb_set_dgain",
    "luminance_q8",
    "mouse_to_light",
    "normal",
    "normal_map",
    "parse_float",
    "phong",
    "relight_lrgb",
    "relight_rgb",
    "round_f",
    "specular_lrgb",
    "specular_rgb",
]

INT_MIN = -(1 << 31)
INT_MAX = (1 << 31) - 1
_INF = math.inf
_NAN = math.nan


class JavaException(RuntimeError):
    """Java would throw here (the message names the exception and where)."""


# ---------------------------------------------------------------------------------------------
# Java primitive semantics
# ---------------------------------------------------------------------------------------------

_F32 = struct.Struct("<f")


def f32(x: float) -> float:
    """The binary32 value nearest the double ``x`` (a Java (float) cast of a double)."""
    try:
        return _F32.unpack(_F32.pack(x))[0]
    except OverflowError:  # older CPythons refuse to pack what rounds to infinity
        return math.copysign(_INF, x)


def i32(x: int) -> int:
    """``x`` wrapped to a Java int."""
    x &= 0xFFFFFFFF
    return x - (1 << 32) if x & 0x80000000 else x


def i2f(i: int) -> float:
    """int -> float widening (nearest even; exact below 2^24). float(i) is exact for an int, so
    one rounding follows."""
    return f32(float(i))


def f2i(x: float) -> int:
    """(int) of a float or double: toward zero, NaN -> 0, saturating (JLS 5.1.3)."""
    if x != x:
        return 0
    if x >= 2.0 ** 31:
        return INT_MAX
    if x <= -(2.0 ** 31):
        return INT_MIN
    return int(x)


def round_f(x: float) -> int:
    """Math.round(float): floor(x + 1/2) exactly, NaN -> 0, saturating to the int range."""
    if x != x:
        return 0
    if x == _INF:
        return INT_MAX
    if x == -_INF:
        return INT_MIN
    r = math.floor(Fraction(x) + Fraction(1, 2))
    return max(INT_MIN, min(INT_MAX, r))


def _signbit(x: float) -> bool:
    return math.copysign(1.0, x) < 0


def _ddiv(a: float, b: float) -> float:
    """IEEE double division (Java never throws on a floating divide by zero)."""
    if b == 0.0:
        if a != a or a == 0.0:
            return _NAN
        return _INF if _signbit(a) == _signbit(b) else -_INF
    return a / b


def _fadd(a: float, b: float) -> float:
    return f32(a + b)


def _fsub(a: float, b: float) -> float:
    return f32(a - b)


def _fmul(a: float, b: float) -> float:
    return f32(a * b)


def _fdiv(a: float, b: float) -> float:
    return f32(_ddiv(a, b))


def _jmax_f(a: float, b: float) -> float:
    if a != a or b != b:
        return _NAN
    if a == 0.0 and b == 0.0:  # Math.max orders -0f below 0f
        return -0.0 if _signbit(a) and _signbit(b) else 0.0
    return a if a >= b else b


def _jmin_f(a: float, b: float) -> float:
    if a != a or b != b:
        return _NAN
    if a == 0.0 and b == 0.0:
        return -0.0 if _signbit(a) or _signbit(b) else 0.0
    return a if a <= b else b


def _jsqrt(x: float) -> float:
    if x != x or x < 0.0:
        return _NAN
    return math.sqrt(x)  # exact IEEE; sqrt(-0.0) = -0.0 and sqrt(inf) = inf as in Java


def _jcos(x: float) -> float:
    return math.cos(x) if math.isfinite(x) else _NAN


def _jsin(x: float) -> float:
    return math.sin(x) if math.isfinite(x) else _NAN


def _jacos(x: float) -> float:
    if x != x or x > 1.0 or x < -1.0:
        return _NAN
    return math.acos(x)


def _jpow(x: float, y: float) -> float:
    """Math.pow: C's pow except where Java's special cases differ from C99's."""
    if y != y:
        return _NAN  # C gives pow(1, NaN) = 1
    if y == 0.0:
        return 1.0
    if x != x:
        return _NAN
    if abs(x) == 1.0 and math.isinf(y):
        return _NAN  # C gives 1
    try:
        return math.pow(x, y)
    except OverflowError:
        odd = y == math.floor(y) and abs(y) < 2.0 ** 53 and int(y) % 2 == 1
        return -_INF if x < 0 and odd else _INF
    except ValueError:  # negative base, non-integer exponent
        return _NAN


def parse_float(text: str) -> float:
    """Float.parseFloat of a decimal header field: the float32 nearest the decimal value, ties to
    even, chosen from the exact rational (rounding to double first could round twice). Java trims
    the text and accepts a trailing f/F/d/D; hexadecimal floats are not handled here."""
    t = text.strip()
    if t and t[-1] in "fFdD":
        t = t[:-1]
    special = {"NaN": _NAN, "Infinity": _INF, "+Infinity": _INF, "-Infinity": -_INF}
    if t in special:
        return special[t]
    exact = Fraction(t)
    if exact == 0:
        return -0.0 if t.startswith("-") else 0.0
    if abs(exact) >= _F32_OVERFLOW:
        return _INF if exact > 0 else -_INF
    # float(exact) is the double nearest; its float32 is at most one float32 step off.
    guess = f32(float(exact))
    candidates = [c for c in (guess, _f32_step(guess, -1), _f32_step(guess, 1)) if math.isfinite(c)]
    return min(candidates, key=lambda c: (abs(Fraction(c) - exact), _f32_odd(c)))


# Half-way between the largest float32 and 2^128: from here on (tie to even) a value rounds to inf.
_F32_OVERFLOW = Fraction(2) ** 128 - Fraction(2) ** 103


def _f32_bits(x: float) -> int:
    return struct.unpack("<I", _F32.pack(x))[0]


def _f32_odd(x: float) -> bool:
    return bool(_f32_bits(x) & 1)


def _f32_step(x: float, direction: int) -> float:
    """The float32 next to the finite float32 ``x`` toward +inf (direction 1) or -inf (-1)."""
    if x == 0.0:
        return math.copysign(struct.unpack("<f", struct.pack("<I", 1))[0], direction)
    bits = _f32_bits(x)
    away = (direction > 0) == (x > 0)
    bits = bits + 1 if away else bits - 1
    return struct.unpack("<f", struct.pack("<I", bits))[0]


class _JavaArray:
    """A zero-filled double[] that throws where Java's bounds check would."""

    def __init__(self, length: int, where: str):
        self._v = [0.0] * length
        self._where = where

    def _check(self, i: int) -> None:
        if not 0 <= i < len(self._v):
            raise JavaException(f"ArrayIndexOutOfBoundsException: {i} ({self._where})")

    def __getitem__(self, i: int) -> float:
        self._check(i)
        return self._v[i]

    def __setitem__(self, i: int, x: float) -> None:
        self._check(i)
        self._v[i] = x


def _java_ints(values, what: str) -> list[int]:
    """Values a Java int[] could hold (a wider one is a caller's error, not something to wrap)."""
    out = [int(x) for x in values]
    if any(not INT_MIN <= x <= INT_MAX for x in out):
        raise ValueError(f"{what} {out} outside the Java int range")
    return out


def _clamp_byte(c: int) -> int:
    # The ops test > 255 before < 0 (e.g. DirectionalLightOp L179-191); for ints the order is moot.
    if c > 255:
        c = 255
    if c < 0:
        c = 0
    return c


# ---------------------------------------------------------------------------------------------
# Loading: PTMIO.cFinal and the readers
# ---------------------------------------------------------------------------------------------

def _per_coefficient(x, n: int) -> list:
    if isinstance(x, (list, tuple)):
        if len(x) != n:
            raise ValueError(f"{len(x)} values for {n} coefficients")
        return list(x)
    return [x] * n


def _scale_f32(s) -> float:
    return parse_float(s) if isinstance(s, str) else f32(float(s))


def coefficients(raw_bytes, scale, bias) -> list[int]:
    """``(int) PTMIO.cFinal(c, bias[i], scale[i])`` for one polynomial's raw bytes (LRGBReader L113,
    RGBReader L123; cFinal PTMIO L19-21): the int difference ``c - bias`` times the float scale, a
    float32 product, truncated toward zero.

    ``raw_bytes`` are InputStream.read() values (0..255; -1 past the end, which jpview does not
    check). ``scale`` and ``bias`` are one value for all coefficients or one per coefficient. A
    Python float scale is rounded to float32, which is what Float.parseFloat of the header text gives
    whenever the text's double rounds to the same float32 as the text itself (always, unless the
    decimal lies within 2^-29 relative of a float32 rounding boundary); a str scale is parsed as
    Float.parseFloat does. ``bias`` is the int of Integer.parseInt."""
    raw = list(raw_bytes)
    scales = [_scale_f32(s) for s in _per_coefficient(scale, len(raw))]
    biases = [int(b) for b in _per_coefficient(bias, len(raw))]
    return [f2i(_fmul(i2f(i32(int(c) - b)), s)) for c, s, b in zip(raw, scales, biases)]


def _pack_rgb(rgb) -> int:
    """The LRGB plane's pixel: read() & 0xff per channel, ``r << 16 | g << 8 | b`` (LRGBReader
    L117-120 / L154-157)."""
    r, g, b = (int(c) & 0xFF for c in rgb)
    return r << 16 | g << 8 | b


# ---------------------------------------------------------------------------------------------
# Light: the mouse mapping and the Q8 terms (identical in the three ops)
# ---------------------------------------------------------------------------------------------

def mouse_to_light(mouse_x: int, mouse_y: int, width: int, height: int) -> tuple[float, float]:
    """``u = ((float) mouseX - w) / w; v = -((float) mouseY - h) / h`` with int ``w = W / 2``,
    ``h = H / 2`` (DirectionalLightOp L137-143). No clamp to the unit disk."""
    w, h = _java_half(int(width)), _java_half(int(height))
    u = _fdiv(_fsub(i2f(mouse_x), i2f(w)), i2f(w))
    v = _fdiv(-_fsub(i2f(mouse_y), i2f(h)), i2f(h))
    return u, v


def _java_half(n: int) -> int:
    """Java's ``n / 2`` on an int: truncation toward zero."""
    return n // 2 if n >= 0 else -((-n) // 2)


def light_terms(lu: float, lv: float) -> list[int]:
    """[_uu, _vv, _uv, _u, _v]: ``Math.round(x * 256)`` of the float u, v and of the float products
    uu = u*u, vv = v*v, uv = u*v (DirectionalLightOp L144-153), each rounded on its own."""
    u, v = f32(lu), f32(lv)
    uu, vv, uv = _fmul(u, u), _fmul(v, v), _fmul(u, v)
    return [round_f(_fmul(x, 256.0)) for x in (uu, vv, uv, u, v)]


def intensity(a, terms) -> int:
    """``((a0*_uu) >> 8) + ((a1*_vv) >> 8) + ((a2*_uv) >> 8) + ((a3*_u) >> 8) + ((a4*_v) >> 8) + a5``
    in int arithmetic (DirectionalLightOp L161-165): each product shifted on its own, a5 unshifted,
    no clamp."""
    a = _java_ints(a, "coefficients")
    terms = _java_ints(terms, "light terms")
    acc = 0
    for ai, t in zip(a[:5], terms):
        acc = i32(acc + (i32(ai * int(t)) >> 8))
    return i32(acc + a[5])


def luminance_q8(lum: float = 1.0) -> int:
    """``_lum = Math.round(ptm.getLuminance() * 256)``."""
    return round_f(_fmul(f32(lum), 256.0))


# ---------------------------------------------------------------------------------------------
# DirectionalLightOp (the default op)
# ---------------------------------------------------------------------------------------------

def _lrgb_colour(I: int, rgb, lum: float) -> list[int]:
    """``m = _lum * I; c = (c8 * m) >> 16``, clamped (DirectionalLightOp L167-193; also
    DiffuseGainOp.LRGBXform L95-121)."""
    m = i32(luminance_q8(lum) * I)
    pixel = _pack_rgb(rgb)
    return [_clamp_byte(i32(((pixel >> s) & 0xFF) * m) >> 16) for s in (16, 8, 0)]


def relight_lrgb(a, rgb, lu: float, lv: float, lum: float = 1.0) -> list[int]:
    """DirectionalLightOp.LRGBXform (no environment map) of one texel: [r, g, b] bytes."""
    return _lrgb_colour(intensity(a, light_terms(lu, lv)), rgb, lum)


def relight_rgb(a3, lu: float, lv: float) -> list[int]:
    """DirectionalLightOp.RGBXform (L364-429): each channel's own polynomial, clamped; no
    luminance (L384 is commented out)."""
    terms = light_terms(lu, lv)
    return [_clamp_byte(intensity(a, terms)) for a in a3]


# ---------------------------------------------------------------------------------------------
# GraphicsGems root finders (GraphicsGems.java), double, the Java's expression order
# ---------------------------------------------------------------------------------------------

EQN_EPS = 1e-9


def _is_zero(x: float) -> bool:
    return -EQN_EPS < x < EQN_EPS


def _cbrt(x: float) -> float:
    # L66-72: NaN is neither > 0 nor < 0, so cbrt(NaN) is 0 here.
    if x > 0:
        return _jpow(x, 1.0 / 3.0)
    if x < 0:
        return -_jpow(-x, 1.0 / 3.0)
    return 0.0


def _solve_quadric(c, s: _JavaArray, n: int = 0) -> int:
    """SolveQuadric L98-122. A NaN discriminant falls through every test and returns -1."""
    p = _ddiv(c[1], 2 * c[2])
    q = _ddiv(c[0], c[2])
    D = p * p - q
    if _is_zero(D):
        s[0 + n] = -p
        return 1
    elif D < 0:
        return 0
    elif D > 0:
        sqrt_D = _jsqrt(D)
        s[0 + n] = sqrt_D - p
        s[1 + n] = -sqrt_D - p
        return 2
    return -1


def _solve_cubic(c, s: _JavaArray) -> int:
    """SolveCubic L133-195."""
    A = _ddiv(c[2], c[3])
    B = _ddiv(c[1], c[3])
    C = _ddiv(c[0], c[3])
    sq_A = A * A
    p = 1.0 / 3 * (-1.0 / 3 * sq_A + B)
    q = 1.0 / 2 * (2.0 / 27 * A * sq_A - 1.0 / 3 * A * B + C)
    cb_p = p * p * p
    D = q * q + cb_p
    if _is_zero(D):
        if _is_zero(q):
            s[0] = 0.0
            num = 1
        else:
            u = _cbrt(-q)
            s[0] = 2 * u
            s[1] = -u
            num = 2
    elif D < 0:
        phi = 1.0 / 3 * _jacos(_ddiv(-q, _jsqrt(-cb_p)))
        t = 2 * _jsqrt(-p)
        s[0] = t * _jcos(phi)
        s[1] = -t * _jcos(phi + math.pi / 3)
        s[2] = -t * _jcos(phi - math.pi / 3)
        num = 3
    else:  # also a NaN D
        sqrt_D = _jsqrt(D)
        u = _cbrt(sqrt_D - q)
        v = -_cbrt(sqrt_D + q)
        s[0] = u + v
        num = 1
    sub = 1.0 / 3 * A
    for i in range(num):
        s[i] = s[i] - sub
    return num


def _solve_quartic(c, s: _JavaArray) -> int:
    """SolveQuartic L206-296. If the first quadric returns -1 (NaN discriminant) the second is
    called with offset -1 and may write s[-1]: Java throws, and so does `_JavaArray`."""
    coeffs = [0.0] * 4
    A = _ddiv(c[3], c[4])
    B = _ddiv(c[2], c[4])
    C = _ddiv(c[1], c[4])
    D = _ddiv(c[0], c[4])
    sq_A = A * A
    p = -3.0 / 8 * sq_A + B
    q = 1.0 / 8 * sq_A * A - 1.0 / 2 * A * B + C
    r = -3.0 / 256 * sq_A * sq_A + 1.0 / 16 * sq_A * B - 1.0 / 4 * A * C + D
    if _is_zero(r):
        coeffs[0] = q
        coeffs[1] = p
        coeffs[2] = 0.0
        coeffs[3] = 1.0
        num = _solve_cubic(coeffs, s)
        s[num] = 0.0
        num += 1
    else:
        coeffs[0] = 1.0 / 2 * r * p - 1.0 / 8 * q * q
        coeffs[1] = -r
        coeffs[2] = -1.0 / 2 * p
        coeffs[3] = 1.0
        _solve_cubic(coeffs, s)
        z = s[0]
        u = z * z - r
        v = 2 * z - p
        if _is_zero(u):
            u = 0.0
        elif u > 0:
            u = _jsqrt(u)
        else:
            return 0
        if _is_zero(v):
            v = 0.0
        elif v > 0:
            v = _jsqrt(v)
        else:
            return 0
        coeffs[0] = z - u
        coeffs[1] = -v if q < 0 else v
        coeffs[2] = 1.0
        num = _solve_quadric(coeffs, s)
        coeffs[0] = z + u
        coeffs[1] = v if q < 0 else -v
        coeffs[2] = 1.0
        num += _solve_quadric(coeffs, s, num)
    sub = 1.0 / 4 * A
    for i in range(num):
        s[i] = s[i] - sub
    return num


# ---------------------------------------------------------------------------------------------
# HPNormals (ptms/HPNormals.java)
# ---------------------------------------------------------------------------------------------

ZEROTOL = 1.0e-5
_EPS = ZEROTOL


def _eval_poly(a, t: float) -> float:
    """evalPoly L22-27: the polynomial at the circle point (2t/(1+t^2), (1-t^2)/(1+t^2))."""
    u = _ddiv(2 * t, 1 + t * t)
    v = _ddiv(1 - t * t, 1 + t * t)
    return a[0] * u * u + a[1] * v * v + a[2] * u * v + a[3] * u + a[4] * v + a[5]


def _index_of_max(vals) -> int:
    """Utils.indexOfMax L52-61: the first strict maximum (a NaN first value keeps index 0)."""
    best, idx = vals[0], 0
    for i, x in enumerate(vals):
        if x > best:
            best, idx = x, i
    return idx


def _compute_maximum_on_circle(a, normal: list) -> int:
    """computeMaximumOnCircle L29-118; writes normal[0], normal[1] only when it returns 1."""
    zeros = _JavaArray(4, "HPNormals.computeMaximumOnCircle zeros[4]")
    maxu, maxv = -1.0, -1.0
    db0 = a[2] - a[3]
    db1 = 4 * a[1] - 2 * a[4] - 4 * a[0]
    db2 = -6 * a[2]  # -0.0 when a2 == 0: the quadric's 2*c[2] is then -0 and signs its infinities
    db3 = -4 * a[1] - 2 * a[4] + 4 * a[0]
    db4 = a[2] + a[3]

    # db4 is not among the tests (L46-47).
    if abs(db0) < ZEROTOL and abs(db1) < ZEROTOL and abs(db2) < ZEROTOL and abs(db3) < ZEROTOL:
        normal[0] = 0.0
        normal[1] = 1.0
        return 1

    if db0 != 0:
        nroots = _solve_quartic([db4, db3, db2, db1, db0], zeros)
    elif db1 != 0:
        nroots = _solve_cubic([db4, db3, db2, db1], zeros)
    else:  # the Java's "TODO case where db2 is zero": a zero db2 divides by (-)0
        nroots = _solve_quadric([db4, db3, db2], zeros)
    if nroots <= 0:
        return -1

    if nroots == 1:
        index = 0
    else:
        index = _index_of_max([_eval_poly(a, zeros[i]) for i in range(nroots)])

    z = zeros[index]
    normal[0] = _ddiv(2 * z, 1 + z * z)
    normal[1] = _ddiv(1 - z * z, 1 + z * z)

    # (0, -1) is t -> infinity: sample 260..280 degrees in case it is the maximum (L80-116).
    maxval = -1000.0
    for k in range(21):
        inc = (1 / 9.0) / 20 * k
        arg = math.pi * (26.0 / 18.0 + inc)
        u = _jcos(arg)
        v = _jsin(arg)
        polyval = a[0] * u * u + a[1] * v * v + a[2] * u * v + a[3] * u + a[4] * v + a[5]
        if maxval < polyval:
            maxval = polyval
            maxu = u
            maxv = v
    val1 = _eval_poly(a, zeros[index])
    if maxval > val1:
        normal[0] = maxu
        normal[1] = maxv
    return 1


def normal(coeffs) -> tuple[float, float, float]:
    """HPNormals.getNormals (L124-238) for one polynomial of 6 ints: the Vec3f as three Python
    floats, each a float32 value."""
    a = [float(c) for c in _java_ints(coeffs, "coefficients")]  # (double) of the ints
    a = [x / 256 for x in a]  # L144-149: exact
    normal_ = [0.0, 0.0, 0.0]

    # Stationary point of the polynomial (L162-174).
    if abs(a[2] * a[2] - 4 * a[1] * a[0]) < ZEROTOL:
        normal_[0] = 0.0
        normal_[1] = 0.0
    elif abs(a[2]) < ZEROTOL:
        normal_[0] = _ddiv(-1.0 * a[3], 2.0 * a[0])
        normal_[1] = _ddiv(-1.0 * a[4], 2.0 * a[1])
    else:
        normal_[0] = _ddiv(2.0 * a[1] * a[3] - a[2] * a[4], a[2] * a[2] - 4.0 * a[1] * a[0])
        normal_[1] = _ddiv(-2.0 * a[0] * normal_[0] - a[3], a[2])

    if (abs(a[0]) < ZEROTOL and abs(a[1]) < ZEROTOL and abs(a[2]) < ZEROTOL
            and abs(a[3]) < ZEROTOL and abs(a[4]) < ZEROTOL):
        normal_ = [0.0, 0.0, 1.0]
    else:
        # L190 as written: n1 * n0, not n1 * n1, so this may be negative.
        length2d = normal_[0] * normal_[0] + normal_[1] * normal_[0]
        maxfound = 1 if (4 * a[0] * a[1] - a[2] * a[2] > _EPS and a[0] < -_EPS) else 0
        if length2d > 1 - _EPS or maxfound == 0:
            stat = _compute_maximum_on_circle(a, normal_)
            if stat == -1:
                length2d = _jsqrt(length2d)  # NaN for a negative length2d: the test below fails
                if length2d > ZEROTOL:
                    normal_[0] = _ddiv(normal_[0], length2d)
                    normal_[1] = _ddiv(normal_[1], length2d)
        disc = 1.0 - normal_[0] * normal_[0] - normal_[1] * normal_[1]
        if disc < 0.0:
            normal_[2] = 0.0
        else:
            normal_[2] = f32(_jsqrt(disc))  # (float) Math.sqrt stored back into the double[]

    # Utils.normalize3(double[]) L77-80, then new Vec3f((float) ..) L234-235.
    n0, n1, n2 = normal_
    length = _jsqrt(n0 * n0 + n1 * n1 + n2 * n2)
    return (f32(_ddiv(n0, length)), f32(_ddiv(n1, length)), f32(_ddiv(n2, length)))


# ---------------------------------------------------------------------------------------------
# NormalMapOp and Vec3f.toPixel
# ---------------------------------------------------------------------------------------------

def normal_map(n) -> list[int]:
    """NormalMapOp.transformPixels (L21-27): 0 for an exactly zero normal (-0f compares equal),
    else Vec3f.toPixel (L281-289): ``clamp(Math.round(((x + 1f) / 2f) * 255f))`` per component."""
    x, y, z = (f32(c) for c in n)
    if x == 0 and y == 0 and z == 0:
        return [0, 0, 0]
    return [_clamp_byte(round_f(_fmul(_fdiv(_fadd(c, 1.0), 2.0), 255.0))) for c in (x, y, z)]


# ---------------------------------------------------------------------------------------------
# DiffuseGainOp
# ---------------------------------------------------------------------------------------------

def lrgb_set_dgain(gain: float) -> float:
    """LRGBPTM.setDGain (L613-614): ``Math.max(f, 1.0f)``, what an LRGB op then reads."""
    return _jmax_f(f32(gain), 1.0)


def diffuse_gain_coefficients(c, n, gain: float) -> list[int]:
    """computeDGainCoeffLRGB's loop body (DiffuseGainOp L206-224; RGB L250-269 is the same per
    channel): the six new ints from the ints ``c``, the float32 normal ``n`` and the float gain."""
    c = _java_ints(c, "coefficients")
    g = f32(gain)
    lu, lv = f32(n[0]), f32(n[1])
    # The float sum is widened for Math.sqrt; the second rescale reads the already rescaled lu.
    if _jsqrt(_fadd(_fmul(lu, lu), _fmul(lv, lv))) > 1:
        lu = f32(_ddiv(lu, _jsqrt(_fadd(_fmul(lu, lu), _fmul(lv, lv)))))
        lv = f32(_ddiv(lv, _jsqrt(_fadd(_fmul(lu, lu), _fmul(lv, lv)))))
    lu2 = _fmul(lu, lu)
    lv2 = _fmul(lv, lv)
    one_minus_g = _fsub(1.0, g)

    ap = [0] * 6
    ap[0] = f2i(_fmul(g, i2f(c[0])))
    ap[1] = f2i(_fmul(g, i2f(c[1])))
    ap[2] = f2i(_fmul(g, i2f(c[2])))
    # (2 * c0) is an int product before it meets the float lu.
    ap[3] = f2i(_fadd(_fmul(one_minus_g, _fadd(_fmul(i2f(i32(2 * c[0])), lu), _fmul(i2f(c[2]), lv))),
                      i2f(c[3])))
    ap[4] = f2i(_fadd(_fmul(one_minus_g, _fadd(_fmul(i2f(i32(2 * c[1])), lv), _fmul(i2f(c[2]), lu))),
                      i2f(c[4])))
    quad = _fadd(_fadd(_fmul(i2f(c[0]), lu2), _fmul(i2f(c[1]), lv2)), _fmul(_fmul(i2f(c[2]), lu), lv))
    # a5' uses the truncated a3', a4' (int differences), summed left to right in float.
    acc = _fadd(_fmul(one_minus_g, quad), _fmul(i2f(i32(c[3] - ap[3])), lu))
    acc = _fadd(acc, _fmul(i2f(i32(c[4] - ap[4])), lv))
    acc = _fadd(acc, i2f(c[5]))
    ap[5] = f2i(acc)
    return ap


def diffuse_gain_lrgb(a, rgb, lu: float, lv: float, gain: float, lum: float = 1.0) -> list[int]:
    """DiffuseGainOp.LRGBXform (L61-123) on computeDGainCoeffLRGB's ints, the normal being
    `normal(a)` (LRGBPTM.getNormals -> HPNormals). ``gain`` is the float the op reads."""
    ap = diffuse_gain_coefficients(a, normal(a), gain)
    return _lrgb_colour(intensity(ap, light_terms(lu, lv)), rgb, lum)


def diffuse_gain_rgb(a3, lu: float, lv: float, gain: float) -> list[int]:
    """DiffuseGainOp.RGBXform (L276-335) on computeDGainCoeffRGB's ints, each channel with its own
    normal. As written (L315-317) ``red = I[0]; blue = I[1]; green = I[2]``, so the output's G byte
    is the blue polynomial and its B byte the green one. No luminance."""
    terms = light_terms(lu, lv)
    I = [intensity(diffuse_gain_coefficients(a, normal(a), gain), terms) for a in a3]
    red, blue, green = I[0], I[1], I[2]
    return [_clamp_byte(red), _clamp_byte(green), _clamp_byte(blue)]


# ---------------------------------------------------------------------------------------------
# SpecularOp
# ---------------------------------------------------------------------------------------------

def phong(i: int, exp: int) -> float:
    """``phong[i] = (float) Math.pow(((float) i) / 1000, EXP)`` (SpecularOp L94-97 / L229-232)."""
    if not 0 <= i < 1000:
        raise JavaException(f"ArrayIndexOutOfBoundsException: {i} (SpecularOp phong[1000])")
    return f32(_jpow(_fdiv(i2f(i), 1000.0), float(int(exp))))


def _normalize3f(a) -> list[float]:
    """Utils.normalize3(float[]) L72-75: float sum, double sqrt cast to float, float divides."""
    length = f32(_jsqrt(_fadd(_fadd(_fmul(a[0], a[0]), _fmul(a[1], a[1])), _fmul(a[2], a[2]))))
    return [_fdiv(a[0], length), _fdiv(a[1], length), _fdiv(a[2], length)]


def _dot3f(x, y) -> float:
    """Vec3f.dot L171-173."""
    return _fadd(_fadd(_fmul(x[0], y[0]), _fmul(x[1], y[1])), _fmul(x[2], y[2]))


def _light_and_halfway(u: float, v: float) -> tuple[list[float], list[float]]:
    """L and H (SpecularOp L244-251 / L113-126), float32."""
    uu, vv = _fmul(u, u), _fmul(v, v)
    inner = _fsub(_fsub(1.0, uu), vv)
    w = f32(_jsqrt(inner)) if inner > 0 else 0.0
    L = _normalize3f([u, v, w])
    V = [0.0, 0.0, 1.0]
    summed = [_fadd(L[0], V[0]), _fadd(L[1], V[1]), _fadd(L[2], V[2])]  # Utils.vecSum3
    H = _normalize3f([_fmul(x, 0.5) for x in summed])  # Utils.scalarMult3(.., 0.5f)
    return L, H


def _k(n, H, exp: int) -> float:
    """``phong[Math.round(Math.min(1f, Math.max(0f, N.dot(_H))) * 999)]``; a NaN dot gives index 0."""
    n_dot_h = _jmin_f(1.0, _jmax_f(0.0, _dot3f(n, H)))
    return phong(round_f(_fmul(n_dot_h, 999.0)), exp)


def specular_lrgb(a, rgb, lu: float, lv: float, kd: float, ks: float, exp: int,
                  lum: float = 1.0) -> list[int]:
    """SpecularOp.LRGBXform (L202-334) without an environment map (``_er = _eg = _eb = 255``) for
    the normal `normal(a)`. Per channel::

        c = Math.round(((((c8 * I * KDIFF) >> 8) * 255) >> 8) + (255 * k * KSPEC * I))
        c = ((c * _lum) >> 8) >> 8, clamped

    with KDIFF = Math.round(kd * 256) and KSPEC = ks. There is no N.L term and the specular part
    is not multiplied by the albedo."""
    u, v = f32(lu), f32(lv)
    terms = light_terms(u, v)
    KSPEC = f32(ks)
    KDIFF = round_f(_fmul(f32(kd), 256.0))
    lumq = luminance_q8(lum)
    _, H = _light_and_halfway(u, v)
    k = _k(normal(a), H, exp)
    I = intensity(a, terms)
    e = 255
    pixel = _pack_rgb(rgb)
    out = []
    for shift in (16, 8, 0):
        c8 = (pixel >> shift) & 0xFF
        diffuse = i32((i32(i32(c8 * I) * KDIFF) >> 8) * e) >> 8
        specular = _fmul(_fmul(_fmul(i2f(e), k), KSPEC), i2f(I))
        c = round_f(_fadd(i2f(diffuse), specular))
        c = i32(c * lumq) >> 8
        c >>= 8
        out.append(_clamp_byte(c))
    return out


def specular_rgb(a3, lu: float, lv: float, kd: float, ks: float, exp: int,
                 lum: float = 1.0) -> list[int]:
    """SpecularOp.RGBXform (L77-196), each channel with its own normal. Per channel::

        c = Math.round(((I * KDIFF) >> 8) * N.dot(L) + (k * KSPEC * I))
        c = (c * _lum) >> 8, clamped

    with KDIFF = Math.round(kd * 256), KSPEC = ks * 3 (L90) and N.L unclamped."""
    u, v = f32(lu), f32(lv)
    terms = light_terms(u, v)
    KSPEC = _fmul(f32(ks), 3.0)
    KDIFF = round_f(_fmul(f32(kd), 256.0))
    lumq = luminance_q8(lum)
    L, H = _light_and_halfway(u, v)
    out = []
    for a in a3:
        n = normal(a)
        k = _k(n, H, exp)
        I = intensity(a, terms)
        c = round_f(_fadd(_fmul(i2f(i32(I * KDIFF) >> 8), _dot3f(n, L)), _fmul(_fmul(k, KSPEC), i2f(I))))
        c = i32(c * lumq) >> 8
        out.append(_clamp_byte(c))
    return out


# ---------------------------------------------------------------------------------------------
# Hand cases
# ---------------------------------------------------------------------------------------------

def _self_check() -> None:
    def const(k: int) -> list[int]:
        return [0, 0, 0, 0, 0, k]

    # Math.round(float): ties toward +inf, NaN -> 0, saturation; the float just below 1/2 -> 0.
    assert [round_f(x) for x in (2.5, -2.5, -0.5, 0.5, -1.5)] == [3, -2, 0, 1, -1]
    assert round_f(f32(0.49999997)) == 0 and f32(0.49999997) < 0.5
    assert (round_f(_NAN), round_f(_INF), round_f(-_INF), round_f(f32(3e9))) == (0, INT_MAX, INT_MIN, INT_MAX)
    # (int) casts.
    assert (f2i(_NAN), f2i(-1.9), f2i(1.9), f2i(1e20), f2i(-_INF)) == (0, -1, 1, INT_MAX, INT_MIN)
    # int wrap and the arithmetic shift.
    assert i32(1 << 31) == INT_MIN and i32(INT_MAX + 2) == INT_MIN + 1 and i32(-1) == -1
    assert intensity([1 << 30, 0, 0, 0, 0, 5], [256, 0, 0, 0, 0]) == 5  # 2^38 wraps to 0
    assert intensity([-1, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0]) == -1  # floor, not toward zero
    assert intensity([0, 0, 0, 0, 0, INT_MAX], [0, 0, 0, 0, 256]) == INT_MAX  # a5 unshifted
    assert intensity([0, 0, 0, 0, 1, INT_MAX], [0, 0, 0, 0, 256]) == INT_MIN  # the sum wraps

    # cFinal: 90 * 1.3f = 116.99999237f truncates to 116 (the double product is 117.0).
    assert f32(1.3) * 90 == 116.99999570846558 and _fmul(f32(1.3), 90.0) == 116.99999237060547
    assert coefficients([90] * 6, 1.3, 0) == [116] * 6
    assert coefficients([10, 0, 255, 128, 127, 200], [2.0, 1.0, 0.5, 1.0, 1.0, 1.0],
                        [0, 128, 0, 128, 128, 0]) == [20, -128, 127, 0, -1, 200]
    assert coefficients([-1], 1.0, 0) == [-1]  # EOF read
    assert parse_float("1.3") == f32(1.3) and parse_float(" 0.5f ") == 0.5
    # A decimal whose double rounds to a float32 tie: 1 + 2^-24 + 2^-60 parses up, f32(double) goes even.
    n = (1 << 60) + (1 << 36) + 1  # (1 + 2^-24 + 2^-60) * 2^60, written out exactly in decimal
    digits = str(n * 5 ** 60)
    tie_above = digits[:-60] + "." + digits[-60:]
    assert parse_float(tie_above) == 1.0000001192092896 and f32(float(tie_above)) == 1.0

    # Light terms: u = 0.3f -> u*256 = 76.8000031 -> 77, uu*256 = 23.04 -> 23 (600 px, mouse x 390).
    assert mouse_to_light(390, 300, 600, 600) == (f32(0.3), 0.0)
    assert light_terms(0.3, 0.0) == [23, 0, 0, 77, 0]
    assert light_terms(0.5 / 256, -0.5 / 256)[3:] == [1, 0]
    # u = -1.5/256: uu*256 = 0.0088 -> 0, uv*256 = u*256 = -1.5 -> -1 (ties up), v = 1 -> 256.
    assert light_terms(-1.5 / 256, 1.0) == [0, 256, -1, -1, 256]

    # Normals. A constant polynomial is (0, 0, 1) (HPNormals L177-183).
    assert normal(const(100)) == (0.0, 0.0, 1.0)
    # Interior maximum of -u^2 - v^2 + 0.25u - 0.5v (a2 = 0, L167-168): (0.125, -0.25) exactly;
    # n2 = (float) sqrt(1 - 1/64 - 1/16) kept as a double, then the double normalize3.
    n2 = f32(math.sqrt(0.921875))
    length = math.sqrt(0.125 * 0.125 + 0.25 * 0.25 + n2 * n2)
    want = (f32(0.125 / length), f32(-0.25 / length), f32(n2 / length))
    assert normal([-256, -256, 0, 64, -128, 0]) == want
    # With a2 = 0.5 (L170-172) the stationary point is (1/15, -7/30).
    got = normal([-256, -256, 128, 64, -128, 0])
    want = (1 / 15, -7 / 30, math.sqrt(1 - 1 / 225 - 49 / 900))
    assert all(abs(g - w) < 1e-7 for g, w in zip(got, want)), got
    # On the circle: u has its maximum at t = 1 (quartic), v at t = 0 (cubic), u^2 - v^2 at t = +-1.
    assert normal([0, 0, 0, 256, 0, 0]) == (1.0, 0.0, 0.0)
    assert normal([0, 0, 0, 0, 256, 0]) == (0.0, 1.0, 0.0)
    n = normal([256, -256, 0, 0, 0, 0])
    assert abs(abs(n[0]) - 1) < 1e-7 and abs(n[1]) < 1e-7 and n[2] == 0.0, n
    # -v: the maximum (0, -1) is t -> infinity, found by the 21 samples; k = 10 is 3pi/2 itself.
    cos_k10 = math.cos(math.pi * (26.0 / 18.0 + (1 / 9.0) / 20 * 10))
    assert normal([0, 0, 0, 0, -256, 0]) == (f32(cos_k10), -1.0, 0.0)
    # length2d = n0^2 + n1*n0 (L190): the maximum (0.75, 0.625) lies inside the disk (radius^2
    # 0.953) but 0.5625 + 0.46875 > 1 sends it to the circle, where -1 + 1.5u + 1.25v peaks
    # along (1.5, 1.25). (1 - n0^2 - n1^2 of that circle point is 5.6e-17, not 0: n2 is a float's
    # sqrt of it, 7.45e-9.)
    n = normal([-256, -256, 0, 384, 320, 0])
    r = math.hypot(1.5, 1.25)
    assert 0 < n[2] < 1e-8 and abs(n[0] - 1.5 / r) < 1e-6 and abs(n[1] - 1.25 / r) < 1e-6, n
    # ... and a maximum outside the disk whose length2d is 0.25 is projected radially instead of
    # being searched for on the circle (the circle's best point is elsewhere).
    c = [-164, -127, -130, 251, -82, 0]
    circle = [0.0, 0.0, 0.0]
    assert _compute_maximum_on_circle([x / 256 for x in c], circle) == 1
    n = normal(c)
    assert n[2] == 0.0 and abs(n[0] - circle[0]) > 0.03
    # db0 = db1 = 0 and a2 = 0: the quadric divides by 2 * (-0.0), its q is 0 / -0 = NaN and it
    # returns -1; the stationary point (0, 0) stays and the normal is (0, 0, 1).
    assert normal([0, 1, 0, 0, 2, 0]) == (0.0, 0.0, 1.0)
    # Java's bounds check where SolveQuartic would pass the offset -1 on.
    try:
        _solve_quadric([-1.0, 0.0, 1.0], _JavaArray(4, "check"), -1)
    except JavaException:
        pass
    else:
        raise AssertionError("s[-1] must throw")

    # NormalMapOp: 0.5 of 255 = 127.5 rounds up; an all-zero normal (even -0) is black.
    assert normal_map((0.0, 0.0, 1.0)) == [128, 128, 255]
    assert normal_map((-0.0, 0.0, 0.0)) == [0, 0, 0] and normal_map((-1.0, -1.0, -1.0)) == [0, 0, 0]
    assert normal_map((1.0, -0.0, 0.5)) == [255, 128, 191]

    # Directional light: I = 255, m = 65280: 255 * 65280 >> 16 = 254, 128 * 65280 >> 16 = 127.
    assert relight_lrgb(const(255), [255, 128, 0], 0.3, 0.2) == [254, 127, 0]
    assert relight_rgb([const(300), const(-5), const(77)], 0.1, 0.1) == [255, 0, 77]

    # Diffuse gain 2 about the interior maximum (0.125, -0.25) of -u^2 - v^2 + 0.25u - 0.5v:
    # a3' = (int)(-1 * (-512 * 0.125 + 0 * -0.25) + 64) = 128, a4' = -256, a5' = (int)(-1 *
    # (-4 - 16 + 0) + (64 - 128) * 0.125 + (-128 + 256) * -0.25 + 0) = -20. At the maximum
    # both polynomials give I = 20 (terms 4, 16, -8, 32, -64); 255 * 5120 >> 16 = 19.
    c = [-256, -256, 0, 64, -128, 0]
    assert diffuse_gain_coefficients(c, normal(c), 2.0) == [-512, -512, 0, 128, -256, -20]
    assert light_terms(0.125, -0.25) == [4, 16, -8, 32, -64]
    assert diffuse_gain_lrgb(c, [255, 100, 0], 0.125, -0.25, 2.0) == [19, 7, 0]
    assert relight_lrgb(c, [255, 100, 0], 0.125, -0.25) == [19, 7, 0]
    # Elsewhere the gain shows: with the normal (0, 0, 1) only a0, a1 scale.
    c = [-256, -256, 0, 0, 0, 200]
    assert diffuse_gain_coefficients(c, normal(c), 2.0) == [-512, -512, 0, 0, 0, 200]
    assert diffuse_gain_lrgb(c, [255, 255, 255], 0.5, 0.0, 2.0) == [71, 71, 71]  # I = -128 + 200
    assert relight_lrgb(c, [255, 255, 255], 0.5, 0.0) == [135, 135, 135]  # I = -64 + 200
    # RGB: the output's G byte is the third (blue) polynomial, its B byte the second.
    assert diffuse_gain_rgb([const(10), const(20), const(30)], 0.2, 0.3, 3.5) == [10, 30, 20]
    assert lrgb_set_dgain(0.5) == 1.0 and lrgb_set_dgain(2.25) == 2.25

    # Specular, exp 0 (every phong entry 1), light (0, 0): L = H = N = (0, 0, 1), I = 256.
    # LRGB, kd 0.25 (KDIFF 64), ks 0.5: red (((255 * 256 * 64) >> 8) * 255) >> 8 = 16256, plus
    # 255 * 1 * 0.5 * 256 = 32640, is 48896, >> 8 >> 8 with _lum 256: 191; black channels 127.
    assert specular_lrgb(const(256), [255, 0, 0], 0.0, 0.0, 0.25, 0.5, 0) == [191, 127, 127]
    # RGB, KSPEC = 1.5: I = 100: 25 + 150 = 175; I = 40: 10 + 60 = 70; I = 200: 50 + 300 -> 255.
    assert specular_rgb([const(100), const(40), const(200)], 0.0, 0.0, 0.25, 0.5, 0) == [175, 70, 255]
    # phong[999] is (float) pow(0.999f, 75), not 0.999^75; at N.H = 1 black gets 255 k 0.78f 256 >> 16.
    assert phong(999, 75) == f32(math.pow(f32(0.999), 75)) != f32(0.999 ** 75)
    assert specular_lrgb(const(256), [0, 0, 0], 0.0, 0.0, 0.4, 0.78, 75) == [184, 184, 184]
    # u = 0.6: L = (0.6, 0, 0.8), H along (0.6, 0, 1.8); past the disk (u = 1.2) L lies flat.
    L, H = _light_and_halfway(f32(0.6), 0.0)
    assert all(abs(x - y) < 1e-7 for x, y in zip(L + H, [0.6, 0, 0.8, 0.1 * 10 ** 0.5, 0, 0.3 * 10 ** 0.5]))
    assert _light_and_halfway(f32(1.2), 0.0)[0] == [1.0, 0.0, 0.0]


if __name__ == "__main__":
    _self_check()
    print("jpview oracle: self-check passed")
