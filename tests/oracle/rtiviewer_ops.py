"""RTIViewer 1.1's normals, Diffuse Gain, Specular Enhancement and normals rendering, one texel,
in exact rationals rounded to float32 / float64 by hand.

A second, independent reading of the C++ source (ptm.h calculateNormal, ptm.cpp RGBPtm::loadData,
util.h, diffusegain.cpp, specularenhanc.cpp, normalsrendering.cpp, ptmCoeffVectorized.h, vcglib's
vcg/space/point3.h and vcg/math/base.h), written without ptm._rtiviewer or numpy. The companion
tests/oracle/rtiviewer.py (RTIViewer's default rendering) supplies `f32`, `f32_sqrt` and
`eval_poly`.

The build modelled: Linux x86-64, GCC >= 6 (C++14), -O2, no -ffast-math, SSE: every float
operation is the exact result rounded to float32, every double operation rounded to float64
(nearest, ties to even, subnormals, overflow to infinity), no FMA contraction, no x87 excess
precision; glibc's libm for the transcendental functions.

Representation of values
------------------------
* A finite value other than -0 is an exact `fractions.Fraction` (+0 is ``Fraction(0)``).
* -0.0, +inf, -inf and NaN are Python floats (``-0.0``, ``math.inf``, ``-math.inf``,
  ``math.nan``). Signed zeros are kept because their sign reaches results: in
  computeMaximumOnCircle ``db2 = -6 * a[2]`` is -0 for a[2] = 0, and ``db3 / (2 * db2)`` then
  decides the sign of an infinity.
* Every arithmetic step goes through the helpers below (`_add`, `_mul`, `_div`, `_sqrtf`, ...)
  that take a format (F32 or F64), compute the exact rational result for finite operands and
  round it by hand, and apply IEEE 754's rules for the special operands (inf - inf, 0 * inf,
  0 / 0 -> NaN; x / 0 -> signed inf; the sign of an exact zero sum is + unless both addends are
  -0). Comparisons (`_lt`, `_gt`, `_eq`) are false whenever a NaN is involved, as in C++.
  Python float arithmetic is never used on values; Python floats only hold the four special
  values and carry arguments to and results from libm.
* Transcendentals (acosf, cosf, sinf, powf, double cos, double pow) are glibc's own functions,
  called through ctypes on the exact float32/float64 argument; their result converts back to
  an exact Fraction. So results depend on the glibc this runs on (libm's float functions were
  rewritten in glibc 2.27-2.28; older builds may differ in the last bit).
* Returned values are Fractions, or floats for -0.0 / inf / NaN (``-0.0 == Fraction(0)`` is
  True in Python, so comparisons by value still work).

Undefined behaviour in the source, and what this module does
------------------------------------------------------------
* tobyte(NaN): ``static_cast<unsigned char>(NaN)`` is undefined; x86-64 GCC converts with
  cvttss2si, which gives 0x80000000 for NaN, whose low byte is 0: modelled as 0.
* diffusegain.cpp applyModel ``a[0]<<1`` / ``a[1]<<1`` of a negative int is undefined in
  C++14 (defined from C++20); GCC emits an add/shift, i.e. 2 * a modulo 2^32: modelled so.
* util.h solveQuartic: if the first solveQuadric returns -1 (its discriminant is NaN) the
  second call is ``solveQuadric(coeffs, s, -1)`` and may write ``s[-1]``, outside the caller's
  ``zeros[4]``: the oracle raises `UndefinedBehaviour` rather than guess the stack layout.
  Any other write outside s[0..3], or a read of an element never written, raises too.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
from fractions import Fraction

try:
    from tests.oracle import rtiviewer as _rv
except ImportError:  # run as a script from tests/oracle
    import rtiviewer as _rv  # type: ignore[no-redef]

__all__ = [
    "DEFAULT_EXP",
    "DEFAULT_GAIN",
    "DEFAULT_KD",
    "DEFAULT_KS",
    "ZEROTOL",
    "UndefinedBehaviour",
    "diffuse_gain_lrgb",
    "diffuse_gain_rgb",
    "f64",
    "gain_value",
    "light3",
    "normal",
    "normal_color",
    "normal_path",
    "normalize",
    "rgb_normal",
    "slider_fraction",
    "specular_lrgb",
    "specular_rgb",
    "tobyte",
]


class UndefinedBehaviour(ArithmeticError):
    """The C++ source does something undefined here that this oracle will not guess."""


# ---------------------------------------------------------------------------------------------
# Rounding
# ---------------------------------------------------------------------------------------------

def f64(x: Fraction) -> Fraction:
    """The float64 nearest ``x``, ties to even (finite results only): `rtiviewer.nearest` at 53 bits."""
    return _rv.nearest(x, 53, -1022, 1023)


F32, F64 = "f32", "f64"
# Smallest magnitude that rounds to infinity: halfway between the largest finite value
# (2^emax (2 - 2^(1-p))) and 2^(emax+1); the tie goes to the even side, which is infinity.
_OVERFLOW = {F32: Fraction(2) ** 128 - Fraction(2) ** 103, F64: Fraction(2) ** 1024 - Fraction(2) ** 970}
_FINITE_ROUND = {F32: _rv.f32, F64: f64}

INF = math.inf
NAN = math.nan


def _isnan(x) -> bool:
    return isinstance(x, float) and math.isnan(x)


def _isinf(x) -> bool:
    return isinstance(x, float) and (x == INF or x == -INF)


def _isfinite(x) -> bool:
    return isinstance(x, Fraction) or (isinstance(x, float) and x == 0.0)


def _signbit(x) -> bool:
    if isinstance(x, Fraction):
        return x < 0
    return math.copysign(1.0, x) < 0


def _exact(x) -> Fraction:
    """The exact value of a finite operand (-0.0 -> 0)."""
    return x if isinstance(x, Fraction) else Fraction(0)


def _zero(negative: bool):
    return -0.0 if negative else Fraction(0)


def _round(q: Fraction, fmt: str, zero_negative: bool = False):
    """Round the exact ``q`` to ``fmt``; a zero ``q`` takes the sign ``zero_negative``."""
    if q == 0:
        return _zero(zero_negative)
    if abs(q) >= _OVERFLOW[fmt]:
        return INF if q > 0 else -INF
    r = _FINITE_ROUND[fmt](q)
    if r == 0:  # underflow keeps the sign of the exact result
        return _zero(q < 0)
    return r


def _norm(x):
    """Bring an int / Fraction / float into this module's representation (exactly)."""
    if isinstance(x, Fraction):
        return x
    if isinstance(x, int):
        return Fraction(x)
    if isinstance(x, float):
        if math.isnan(x) or math.isinf(x):
            return x
        if x == 0.0:
            return _zero(_signbit(x))
        return Fraction(x)
    raise TypeError(f"not a number: {x!r}")


def _to(x, fmt: str):
    """Conversion to ``fmt``: int -> float (cvtsi2ss, nearest), double -> float, float -> double."""
    x = _norm(x)
    if not isinstance(x, Fraction):
        return x  # -0, inf and NaN convert to themselves
    return _round(x, fmt)


def _f32_value(x, what: str):
    """An input that must already be a float32 value (a gain, kd, ks, a normal component)."""
    v = _norm(x)
    if isinstance(v, Fraction) and _rv.f32(v) != v:
        raise ValueError(f"{what} = {x!r} is not a float32 value")
    return v


# ---------------------------------------------------------------------------------------------
# IEEE 754 arithmetic on the representation
# ---------------------------------------------------------------------------------------------

def _neg(x):
    x = _norm(x)
    if isinstance(x, Fraction):
        return -x if x != 0 else -0.0
    if x == 0.0:
        return Fraction(0)
    return -x  # inf / NaN: the sign flip itself


def _abs(x):  # fabsf (vcg::math::Abs)
    x = _norm(x)
    if isinstance(x, Fraction):
        return abs(x)
    if x == 0.0:
        return Fraction(0)
    return abs(x)  # inf / NaN


def _add(x, y, fmt: str):
    x, y = _norm(x), _norm(y)
    if _isnan(x) or _isnan(y):
        return NAN
    if _isinf(x):
        if _isinf(y) and (x > 0) != (y > 0):
            return NAN
        return x
    if _isinf(y):
        return y
    vx, vy = _exact(x), _exact(y)
    s = vx + vy
    if s == 0:  # round to nearest: -0 only for (-0) + (-0)
        return _zero(vx == 0 and vy == 0 and _signbit(x) and _signbit(y))
    return _round(s, fmt)


def _sub(x, y, fmt: str):
    return _add(x, _neg(y), fmt)


def _mul(x, y, fmt: str):
    x, y = _norm(x), _norm(y)
    if _isnan(x) or _isnan(y):
        return NAN
    negative = _signbit(x) != _signbit(y)
    if _isinf(x) or _isinf(y):
        other = y if _isinf(x) else x
        if _isfinite(other) and _exact(other) == 0:
            return NAN
        return -INF if negative else INF
    return _round(_exact(x) * _exact(y), fmt, negative)


def _div(x, y, fmt: str):
    x, y = _norm(x), _norm(y)
    if _isnan(x) or _isnan(y):
        return NAN
    negative = _signbit(x) != _signbit(y)
    if _isinf(x):
        if _isinf(y):
            return NAN
        return -INF if negative else INF
    if _isinf(y):
        return _zero(negative)
    vx, vy = _exact(x), _exact(y)
    if vy == 0:
        if vx == 0:
            return NAN
        return -INF if negative else INF
    return _round(vx / vy, fmt, negative)


def _sqrtf(x):
    """sqrtf (and vcg::math::Sqrt of a float): correctly rounded, IEEE specials."""
    x = _norm(x)
    if _isnan(x):
        return NAN
    if isinstance(x, float):
        if x == 0.0:
            return x  # sqrt(-0) = -0
        return INF if x > 0 else NAN
    if x < 0:
        return NAN
    return _rv.f32_sqrt(x)


def _key(x):
    """Order key of a non-NaN value."""
    if _isinf(x):
        return (1 if x > 0 else -1, Fraction(0))
    return (0, _exact(x))


def _lt(x, y) -> bool:
    x, y = _norm(x), _norm(y)
    if _isnan(x) or _isnan(y):
        return False
    return _key(x) < _key(y)


def _gt(x, y) -> bool:
    return _lt(y, x)


def _eq(x, y) -> bool:
    x, y = _norm(x), _norm(y)
    if _isnan(x) or _isnan(y):
        return False
    return _key(x) == _key(y)


def add32(x, y):
    return _add(x, y, F32)


def sub32(x, y):
    return _sub(x, y, F32)


def mul32(x, y):
    return _mul(x, y, F32)


def div32(x, y):
    return _div(x, y, F32)


def add64(x, y):
    return _add(x, y, F64)


def sub64(x, y):
    return _sub(x, y, F64)


def mul64(x, y):
    return _mul(x, y, F64)


def div64(x, y):
    return _div(x, y, F64)


def to32(x):
    return _to(x, F32)


def i2f(n: int):
    """An int operand converted to float (the usual arithmetic conversions)."""
    return _to(Fraction(int(n)), F32)


# ---------------------------------------------------------------------------------------------
# glibc libm through ctypes
# ---------------------------------------------------------------------------------------------

_libm = ctypes.CDLL(ctypes.util.find_library("m"))


def _bind(name: str, ctype, nargs: int):
    fn = getattr(_libm, name)
    fn.argtypes = [ctype] * nargs
    fn.restype = ctype
    return fn


_c_acosf = _bind("acosf", ctypes.c_float, 1)
_c_cosf = _bind("cosf", ctypes.c_float, 1)
_c_sinf = _bind("sinf", ctypes.c_float, 1)
_c_powf = _bind("powf", ctypes.c_float, 2)
_c_cos = _bind("cos", ctypes.c_double, 1)
_c_pow = _bind("pow", ctypes.c_double, 2)


def _c_arg(x) -> float:
    """The exact float32/float64 value as a Python float (float32 and float64 values are
    exactly representable; Fraction.__float__ is correctly rounded, so exact here)."""
    x = _norm(x)
    if isinstance(x, Fraction):
        out = float(x)
        assert Fraction(out) == x
        return out
    return x


def _c_res(r: float):
    return _norm(float(r))


def acosf(x):
    return _c_res(_c_acosf(_c_arg(x)))


def cosf(x):
    return _c_res(_c_cosf(_c_arg(x)))


def sinf(x):
    return _c_res(_c_sinf(_c_arg(x)))


def powf(x, y):
    return _c_res(_c_powf(_c_arg(x), _c_arg(y)))


def cos64(x):
    return _c_res(_c_cos(_c_arg(x)))


def pow64(x, y):
    return _c_res(_c_pow(_c_arg(x), _c_arg(y)))


# ---------------------------------------------------------------------------------------------
# Constants, as the compiler makes them
# ---------------------------------------------------------------------------------------------

ZEROTOL = to32(f64(Fraction(1, 10 ** 5)))              # static const float zerotol = 1.0e-5;
_ONE_MINUS_ZEROTOL = sub32(Fraction(1), ZEROTOL)        # 1 - zerotol (int 1 -> float)
_NEG_ZEROTOL = _neg(ZEROTOL)
_ISZERO_LIMIT = to32(f64(Fraction(1, 10 ** 9)))         # float limit = 1e-9;
_M_PI = f64(Fraction("3.14159265358979323846"))         # glibc <math.h> M_PI, a double
assert _M_PI == Fraction(math.pi)
_D_THIRD = f64(Fraction(1, 3))                          # 1.0 / 3
_D_NEG_THIRD = f64(Fraction(-1, 3))                     # -1.0 / 3  ((-1.0) / 3)
_D_TWO_27 = f64(Fraction(2, 27))                        # 2.0 / 27
_D_HALF = f64(Fraction(1, 2))                           # 1.0 / 2
_D_NEG_HALF = f64(Fraction(-1, 2))                      # -1.0 / 2
_D_EIGHTH = f64(Fraction(1, 8))                         # 1.0 / 8
_D_NEG_3_8 = f64(Fraction(-3, 8))                       # -3.0 / 8
_D_NEG_3_256 = f64(Fraction(-3, 256))                   # -3.0 / 256
_D_SIXTEENTH = f64(Fraction(1, 16))                     # 1.0 / 16
_D_QUARTER = f64(Fraction(1, 4))                        # 1.0 / 4
_D_PI_3 = f64(_M_PI / 3)                                # M_PI / 3
_D_26_18 = f64(Fraction(26, 18))                        # 26.0 / 18.0
_D_INC_STEP = f64(f64(Fraction(1, 9)) / 20)             # (1 / 9.0) / 20
_F_THIRD = _rv.f32(Fraction(1, 3))                      # 1.0f / 3.0f


def _search_points():
    """computeMaximumOnCircle's 21 points from 260 to 280 degrees (independent of the texel)."""
    pts = []
    for k in range(21):
        inc = to32(mul64(_D_INC_STEP, Fraction(k)))           # float inc = (1 / 9.0) / 20 * k;
        arg = to32(mul64(_M_PI, add64(_D_26_18, inc)))        # float arg = M_PI * (26.0 / 18.0 + inc);
        pts.append((cosf(arg), sinf(arg)))                    # u = cos(arg); v = sin(arg): float overloads
    return pts


_SEARCH = _search_points()


# ---------------------------------------------------------------------------------------------
# util.h
# ---------------------------------------------------------------------------------------------

def tobyte(value) -> int:
    """util.h tobyte(float). NaN: undefined in C++; x86-64 GCC's cvttss2si gives 0x80000000,
    whose low byte is 0, so 0."""
    value = _norm(value)
    if _lt(value, 0):
        return 0
    if _gt(value, 255):
        return 255
    if _isnan(value):
        return 0
    return int(_exact(value))  # truncation toward zero; value in [0, 255] (or -0)


def _to_color(c) -> int:
    """util.h toColor: ((normal + 1.0f) / 2.0f) * 255.0f, then tobyte."""
    return tobyte(mul32(div32(add32(c, 1), 2), 255))


def _is_zero(x) -> bool:
    return _gt(x, _neg(_ISZERO_LIMIT)) and _lt(x, _ISZERO_LIMIT)


def _cube_root(x):
    if _gt(x, 0):
        return powf(x, _F_THIRD)           # pow(float, float) -> powf
    if _lt(x, 0):
        return _neg(powf(_neg(x), _F_THIRD))
    return Fraction(0)                     # also for NaN: neither comparison holds


class _Roots:
    """float s[4] of the caller, uninitialised: reads of unwritten slots and writes outside
    0..3 raise."""

    def __init__(self):
        self._v = [None] * 4

    def __getitem__(self, i):
        if not 0 <= i < 4 or self._v[i] is None:
            raise UndefinedBehaviour(f"read of zeros[{i}], never written")
        return self._v[i]

    def __setitem__(self, i, value):
        if not 0 <= i < 4:
            raise UndefinedBehaviour(f"write to zeros[{i}], outside float zeros[4]")
        self._v[i] = value


def _solve_quadric(c, s: _Roots, n: int = 0) -> int:
    p = div32(c[1], mul32(2, c[2]))        # p = c[1] / (2 * c[2]);
    q = div32(c[0], c[2])
    d = sub32(mul32(p, p), q)
    if _is_zero(d):
        s[0 + n] = _neg(p)
        return 1
    elif _lt(d, 0):
        return 0
    elif _gt(d, 0):
        sqrt_d = _sqrtf(d)
        s[0 + n] = sub32(sqrt_d, p)
        s[1 + n] = sub32(_neg(sqrt_d), p)
        return 2
    return -1                              # D is NaN


def _solve_cubic(c, s: _Roots) -> int:
    a = div32(c[2], c[3])
    b = div32(c[1], c[3])
    cc = div32(c[0], c[3])
    sq_a = mul32(a, a)
    # p = 1.0 / 3 * (-1.0 / 3 * sq_A + B);
    p = to32(mul64(_D_THIRD, add64(mul64(_D_NEG_THIRD, sq_a), b)))
    # q = 1.0 / 2 * (2.0 / 27 * A * sq_A - 1.0 / 3 * A * B + C);
    q = to32(mul64(_D_HALF, add64(sub64(mul64(mul64(_D_TWO_27, a), sq_a),
                                        mul64(mul64(_D_THIRD, a), b)), cc)))
    cb_p = mul32(mul32(p, p), p)
    d = add32(mul32(q, q), cb_p)
    if _is_zero(d):
        if _is_zero(q):
            s[0] = Fraction(0)
            num = 1
        else:
            u = _cube_root(_neg(q))
            s[0] = mul32(2, u)
            s[1] = _neg(u)
            num = 2
    elif _lt(d, 0):
        # float phi = 1.0 / 3 * acos(-q / sqrt(-cb_p));  acos(float) = acosf, then double product
        phi = to32(mul64(_D_THIRD, acosf(div32(_neg(q), _sqrtf(_neg(cb_p))))))
        t = mul32(2, _sqrtf(_neg(p)))
        s[0] = mul32(t, cosf(phi))                                    # cos(float) = cosf
        s[1] = to32(mul64(_neg(t), cos64(add64(phi, _D_PI_3))))       # double cos
        s[2] = to32(mul64(_neg(t), cos64(sub64(phi, _D_PI_3))))
        num = 3
    else:  # D > 0, or NaN
        sqrt_d = _sqrtf(d)
        u = _cube_root(sub32(sqrt_d, q))
        v = _neg(_cube_root(add32(sqrt_d, q)))
        s[0] = add32(u, v)
        num = 1
    sub = to32(mul64(_D_THIRD, a))                                    # sub = 1.0 / 3 * A;
    for i in range(num):
        s[i] = sub32(s[i], sub)
    return num


def _solve_quartic(c, s: _Roots) -> int:
    a = div32(c[3], c[4])
    b = div32(c[2], c[4])
    cc = div32(c[1], c[4])
    dd = div32(c[0], c[4])
    sq_a = mul32(a, a)
    p = to32(add64(mul64(_D_NEG_3_8, sq_a), b))
    q = to32(add64(sub64(mul64(mul64(_D_EIGHTH, sq_a), a), mul64(mul64(_D_HALF, a), b)), cc))
    r = to32(add64(sub64(add64(mul64(mul64(_D_NEG_3_256, sq_a), sq_a),
                               mul64(mul64(_D_SIXTEENTH, sq_a), b)),
                         mul64(mul64(_D_QUARTER, a), cc)), dd))
    if _is_zero(r):
        coeffs = [q, p, Fraction(0), Fraction(1)]
        num = _solve_cubic(coeffs, s)
        s[num] = Fraction(0)
        num += 1
    else:
        coeffs = [to32(sub64(mul64(mul64(_D_HALF, r), p), mul64(mul64(_D_EIGHTH, q), q))),
                  _neg(r),
                  to32(mul64(_D_NEG_HALF, p)),
                  Fraction(1)]
        _solve_cubic(coeffs, s)
        z = s[0]
        u = sub32(mul32(z, z), r)
        v = sub32(mul32(2, z), p)
        if _is_zero(u):
            u = Fraction(0)
        elif _gt(u, 0):
            u = _sqrtf(u)
        else:
            return 0
        if _is_zero(v):
            v = Fraction(0)
        elif _gt(v, 0):
            v = _sqrtf(v)
        else:
            return 0
        q_neg = _lt(q, 0)
        coeffs = [sub32(z, u), _neg(v) if q_neg else v, Fraction(1)]
        num = _solve_quadric(coeffs, s, 0)
        coeffs = [add32(z, u), v if q_neg else _neg(v), Fraction(1)]
        # if num is -1 here, solveQuadric(coeffs, s, -1) writes s[-1] unless it finds no
        # root: _Roots raises UndefinedBehaviour
        num += _solve_quadric(coeffs, s, num)
    sub = to32(mul64(_D_QUARTER, a))                                  # sub = 1.0 / 4 * A;
    for i in range(num):
        s[i] = sub32(s[i], sub)
    return num


def _poly_float(a, u, v):
    """a[0]*u*u + a[1]*v*v + a[2]*u*v + a[3]*u + a[4]*v + a[5] with float a[], u, v,
    left to right."""
    t = mul32(mul32(a[0], u), u)
    t = add32(t, mul32(mul32(a[1], v), v))
    t = add32(t, mul32(mul32(a[2], u), v))
    t = add32(t, mul32(a[3], u))
    t = add32(t, mul32(a[4], v))
    return add32(t, a[5])


def _circle_point(z):
    zz = mul32(z, z)
    u = div32(mul32(2, z), add32(1, zz))          # 2 * zeros[i] / (1 + zeros[i] * zeros[i])
    v = div32(sub32(1, zz), add32(1, zz))         # (1 - zeros[i]*zeros[i]) / (1 + ...)
    return u, v


def _maximum_on_circle(a):
    """util.h computeMaximumOnCircle: (stat, lx, ly, how); lx, ly only meaningful if stat == 1."""
    db0 = sub32(a[2], a[3])
    db1 = sub32(sub32(mul32(4, a[1]), mul32(2, a[4])), mul32(4, a[0]))
    db2 = mul32(-6, a[2])
    db3 = add32(sub32(mul32(-4, a[1]), mul32(2, a[4])), mul32(4, a[0]))
    db4 = add32(a[2], a[3])
    if (_lt(_abs(db0), ZEROTOL) and _lt(_abs(db1), ZEROTOL) and _lt(_abs(db2), ZEROTOL)
            and _lt(_abs(db3), ZEROTOL)):
        return 1, Fraction(0), Fraction(1), "rim-constant"
    zeros = _Roots()
    if not _eq(db0, 0):
        nroots = _solve_quartic([db4, db3, db2, db1, db0], zeros)
    elif not _eq(db1, 0):
        nroots = _solve_cubic([db4, db3, db2, db1], zeros)
    else:
        nroots = _solve_quadric([db4, db3, db2], zeros)
    if nroots <= 0:
        return -1, None, None, "rim-failed"
    index = 0
    if nroots != 1:
        vals = []
        for i in range(nroots):
            u, v = _circle_point(zeros[i])
            vals.append(_poly_float(a, u, v))
            if _gt(vals[i], vals[index]):
                index = i
    lx, ly = _circle_point(zeros[index])
    maxval, maxu, maxv = Fraction(-1000), Fraction(-1), Fraction(-1)
    for u, v in _SEARCH:
        polyval = _poly_float(a, u, v)
        if _lt(maxval, polyval):
            maxval, maxu, maxv = polyval, u, v
    u, v = _circle_point(zeros[index])
    val1 = _poly_float(a, u, v)
    if _gt(maxval, val1):
        # note: if no search point beat -1000, this is (-1, -1), off the circle
        return 1, maxu, maxv, "rim-search"
    return 1, lx, ly, "rim"


# ---------------------------------------------------------------------------------------------
# vcg::Point3f
# ---------------------------------------------------------------------------------------------

def _dot(p, q):
    return add32(add32(mul32(p[0], q[0]), mul32(p[1], q[1])), mul32(p[2], q[2]))


def normalize(v) -> tuple:
    """vcg Point3f::Normalize: n = Sqrt(x*x + y*y + z*z); if (n > 0) divide each by n."""
    n = _sqrtf(_dot(v, v))
    if _gt(n, 0):
        return tuple(div32(c, n) for c in v)
    return tuple(v)


# ---------------------------------------------------------------------------------------------
# ptm.h calculateNormal, ptm.cpp RGB normals
# ---------------------------------------------------------------------------------------------

def _calculate_normal(coeff):
    if len(coeff) != 6:
        raise ValueError("six coefficients")
    a = [to32(div64(_to(Fraction(int(c)), F64), 256)) for c in coeff]   # a[k] = coeff[k]/256.0;
    det1 = sub32(mul32(mul32(4, a[1]), a[0]), mul32(a[2], a[2]))       # 4 * a[1] * a[0] - a[2] * a[2]
    if _lt(_abs(det1), ZEROTOL):
        lx, ly = Fraction(0), Fraction(0)
    elif _lt(_abs(a[2]), ZEROTOL):
        lx = to32(div64(_neg(a[3]), mul64(2, a[0])))                  # -a[3] / (2.0 * a[0])
        ly = to32(div64(_neg(a[4]), mul64(2, a[1])))
    else:
        den = sub64(mul64(mul64(4, a[0]), a[1]), mul32(a[2], a[2]))   # 4.0*a[0]*a[1] - a[2]*a[2]
        lx = to32(div64(sub64(mul32(a[2], a[4]), mul64(mul64(2, a[1]), a[3])), den))
        ly = to32(div64(sub64(mul32(a[2], a[3]), mul64(mul64(2, a[0]), a[4])), den))

    if all(_lt(_abs(a[i]), ZEROTOL) for i in range(5)):
        return normalize((Fraction(0), Fraction(0), Fraction(1))), "flat"

    path = "interior"
    length2d = add32(mul32(lx, lx), mul32(ly, ly))
    det2 = sub32(mul32(mul32(4, a[0]), a[1]), mul32(a[2], a[2]))       # 4 * a[0] * a[1] - a[2] * a[2]
    maxfound = _gt(det2, ZEROTOL) and _lt(a[0], _NEG_ZEROTOL)
    if _gt(length2d, _ONE_MINUS_ZEROTOL) or not maxfound:
        stat, cx, cy, path = _maximum_on_circle(a)
        if stat == -1:
            length2d = _sqrtf(length2d)
            if _gt(length2d, ZEROTOL):
                lx = div32(lx, length2d)
                ly = div32(ly, length2d)
        else:
            lx, ly = cx, cy
    disc = to32(sub64(sub64(1, mul32(lx, lx)), mul32(ly, ly)))      # float disc = 1.0 - lx*lx - ly*ly;
    lz = Fraction(0) if _lt(disc, 0) else _sqrtf(disc)
    return normalize((lx, ly, lz)), path


def normal(a) -> tuple:
    """calculateNormal on six int coefficients: the float32 (x, y, z) after Normalize."""
    return _calculate_normal(a)[0]


def normal_and_path(a) -> tuple:
    """(`normal`, `normal_path`) of one texel, the oracle's slow work done once for both."""
    return _calculate_normal(a)


def normal_path(a) -> str:
    """Which way calculateNormal went: "flat" (a0..a4 all below zerotol), "interior" (a maximum
    strictly inside the disk), "rim" (computeMaximumOnCircle's best root), "rim-search" (its
    260..280 degree search won), "rim-constant" (its db0..db3 all below zerotol: (0, 1)),
    "rim-failed" (it returned -1: the stationary point, scaled onto the circle if longer than
    zerotol). "rim-search" includes the case where no search point beat maxval = -1000, which
    leaves (lx, ly) = (maxu, maxv) = (-1, -1)."""
    return _calculate_normal(a)[1]


def rgb_normal(a_r, a_g, a_b) -> tuple:
    """RGBPtm::loadData: n = N(r); n += N(g); n += N(b); n /= 3; n.Normalize()."""
    n = normal(a_r)
    for other in (normal(a_g), normal(a_b)):
        n = tuple(add32(p, q) for p, q in zip(n, other))
    n = tuple(div32(c, 3) for c in n)
    return normalize(n)


def normal_color(n) -> list[int]:
    """normalsrendering.cpp renderNormals: toColor per component."""
    return [_to_color(_norm(c)) for c in n]


# ---------------------------------------------------------------------------------------------
# Light
# ---------------------------------------------------------------------------------------------

def light3(lu, lv) -> tuple:
    """The full light vector of a projected direction, as tests/oracle/rtiviewer.py's light()
    reads calcLightVector: float32 (lu, lv), onto the unit circle when longer than 1,
    z = sqrt(1 - x*x - y*y) (0 unless positive), Normalize."""
    x, y = to32(_norm(lu)), to32(_norm(lv))
    for c in (x, y):
        if not _isfinite(c):
            raise ValueError("a finite light direction")
    d = _sqrtf(add32(mul32(x, x), mul32(y, y)))
    if _gt(d, 1):
        x, y = div32(x, d), div32(y, d)
    inner = sub32(sub32(1, mul32(x, x)), mul32(y, y))
    z = _sqrtf(inner) if _gt(inner, 0) else Fraction(0)
    return normalize((x, y, z))


def _light_xy(light):
    out = []
    for c in light[:2]:
        c = _norm(c)
        if not _isfinite(c):
            raise ValueError("light components must be finite (calcLightVector gives no other)")
        out.append(_f32_value(c, "light component"))
    return out


def _memo_eval(a, lx, ly):
    """PTMCoefficient::evalPoly(LightMemoized(lx, ly)), by tests/oracle/rtiviewer.py's eval_poly.
    It holds zeros unsigned; the sign of a zero light component or of a zero result never
    reaches a byte here."""
    return _rv.eval_poly([int(c) for c in a], _exact(lx), _exact(ly))


# ---------------------------------------------------------------------------------------------
# Diffuse Gain
# ---------------------------------------------------------------------------------------------

def _shl1(n: int) -> int:
    """int a << 1 as GCC emits it (2a modulo 2^32; UB in C++14 for negative a)."""
    v = (int(n) * 2) & 0xFFFFFFFF
    return v - (1 << 32) if v & 0x80000000 else v


def _apply_model(a, nu, nv, lu, lv, gain):
    """DiffuseGain::applyModel(const int* a, float nu, float nv, float lu, float lv)."""
    fa = [i2f(c) for c in a]
    a0 = mul32(gain, fa[0])
    a1 = mul32(gain, fa[1])
    a2 = mul32(gain, fa[2])
    one_minus_gain = sub32(Fraction(1), gain)                                # 1.0f - gain
    a3t = add32(mul32(i2f(_shl1(a[0])), nu), mul32(fa[2], nv))              # (a[0]<<1)*nu + a[2]*nv
    a3 = add32(mul32(one_minus_gain, a3t), fa[3])
    a4t = add32(mul32(i2f(_shl1(a[1])), nv), mul32(fa[2], nu))              # (a[1]<<1)*nv + a[2]*nu
    a4 = add32(mul32(one_minus_gain, a4t), fa[4])
    quad = add32(add32(mul32(mul32(fa[0], nu), nu), mul32(mul32(fa[1], nv), nv)),
                 mul32(mul32(fa[2], nu), nv))                                # a[0]*nu*nu + a[1]*nv*nv + a[2]*nu*nv
    a5 = mul32(one_minus_gain, quad)
    a5 = add32(a5, mul32(sub32(fa[3], a3), nu))                             # + (a[3] - a3) * nu
    a5 = add32(a5, mul32(sub32(fa[4], a4), nv))                             # + (a[4] - a4) * nv
    a5 = add32(a5, fa[5])                                                    # + a[5]
    return _poly_float([a0, a1, a2, a3, a4, a5], lu, lv)


def _check_coeffs(a):
    if len(a) != 6:
        raise ValueError("six coefficients")
    return [int(c) for c in a]


def diffuse_gain_lrgb(a, rgb, n, light_xy, gain) -> list[int]:
    """DiffuseGain::applyPtmLRGB, one texel: lum = applyModel(a, n.X, n.Y, l.X, l.Y) / 256.0f,
    then tobyte(rgb[i] * lum)."""
    a = _check_coeffs(a)
    gain = _f32_value(gain, "gain")
    nu, nv = _norm(n[0]), _norm(n[1])
    lu, lv = _light_xy(light_xy)
    lum = div32(_apply_model(a, nu, nv, lu, lv, gain), 256)
    return [tobyte(mul32(i2f(c), lum)) for c in rgb]


def diffuse_gain_rgb(a_r, a_g, a_b, n, light_xy, gain) -> list[int]:
    """DiffuseGain::applyPtmRGB, one texel: tobyte(applyModel(...)) per channel."""
    gain = _f32_value(gain, "gain")
    nu, nv = _norm(n[0]), _norm(n[1])
    lu, lv = _light_xy(light_xy)
    return [tobyte(_apply_model(_check_coeffs(a), nu, nv, lu, lv, gain)) for a in (a_r, a_g, a_b)]


def gain_value(slider: int) -> Fraction:
    """DiffuseGain::setGain: gain = minGain + value * (maxGain - minGain)/100, all float
    (minGain 1.0f, maxGain 10.0f). The constructor's default gain is 2.0f (`DEFAULT_GAIN`),
    which no slider value gives: the control shows roundParam(100/9) = 11, and any move of it
    sets gain_value(11) = 1.99f."""
    span = sub32(Fraction(10), Fraction(1))
    return add32(Fraction(1), div32(mul32(i2f(slider), span), 100))


DEFAULT_GAIN = Fraction(2)


# ---------------------------------------------------------------------------------------------
# Specular Enhancement
# ---------------------------------------------------------------------------------------------

def slider_fraction(value: int) -> Fraction:
    """setKd / setKs: minK + value * (maxK - minK)/100 with minK 0.0f, maxK 1.0f, in float."""
    span = sub32(Fraction(1), Fraction(0))
    return add32(Fraction(0), div32(mul32(i2f(value), span), 100))


DEFAULT_KD = _rv.f32(Fraction(4, 10))   # kd(0.4f)
DEFAULT_KS = _rv.f32(Fraction(7, 10))   # ks(0.7f)
DEFAULT_EXP = 75


def _powi(x, m: int):
    """libgcc __powisf2 (what __builtin_powif calls for a variable exponent), in float."""
    n = -m if m < 0 else m
    y = x if n % 2 else Fraction(1)
    n >>= 1
    while n:
        x = mul32(x, x)
        if n % 2:
            y = mul32(y, x)
        n >>= 1
    return div32(Fraction(1), y) if m < 0 else y


def _pow_float_int(x, e: int, pow_mode: str):
    if pow_mode == "double":   # C++11: pow(double(x), double(e)), glibc pow, rounded on assignment
        return to32(pow64(x, Fraction(int(e))))
    if pow_mode == "powi":     # -std=gnu++98: std::pow(float, int) = __builtin_powif
        return _powi(x, int(e))
    raise ValueError(f"pow_mode must be 'double' or 'powi', not {pow_mode!r}")


def _n_dot_h(light_xyz, n, e: int, pow_mode: str):
    lx, ly, lz = (_f32_value(c, "light component") for c in light_xyz)
    h = (add32(0, lx), add32(0, ly), add32(1, lz))   # Point3f h(0, 0, 1); h += info.light;
    h = tuple(div32(c, 2) for c in h)                 # h /= 2;  (float 2.0f)
    h = normalize(h)
    d = _dot(h, [_norm(c) for c in n])                # h * normalsPtr[offset]
    if _lt(d, 0):
        d = Fraction(0)
    elif _gt(d, 1):
        d = Fraction(1)
    return _pow_float_int(d, e, pow_mode)


def specular_lrgb(a, rgb, n, light_xyz, kd, ks, exp, pow_mode="double") -> list[int]:
    """SpecularEnhancement::applyPtmLRGB, one texel."""
    a = _check_coeffs(a)
    kd, ks = _f32_value(kd, "kd"), _f32_value(ks, "ks")
    lx, ly = _light_xy(light_xyz)
    lum = div32(_memo_eval(a, lx, ly), 255)           # evalPoly(lVec) / 255.0f
    n_dot_h = _n_dot_h(light_xyz, n, exp, pow_mode)
    n_dot_h = mul32(n_dot_h, mul32(ks, 255))          # nDotH *= ks*255;
    return [tobyte(mul32(add32(mul32(i2f(c), kd), n_dot_h), lum)) for c in rgb]


def specular_rgb(a_r, a_g, a_b, n, light_xyz, kd, ks, exp, pow_mode="double") -> list[int]:
    """SpecularEnhancement::applyPtmRGB, one texel."""
    kd, ks = _f32_value(kd, "kd"), _f32_value(ks, "ks")
    lx, ly = _light_xy(light_xyz)
    n_dot_h = _n_dot_h(light_xyz, n, exp, pow_mode)
    r, g, b = (_memo_eval(_check_coeffs(a), lx, ly) for a in (a_r, a_g, a_b))
    temp = div32(add32(add32(r, g), b), 3)                        # (r + g + b)/3
    lum = mul32(mul32(mul32(temp, ks), 2), n_dot_h)               # temp * ks * 2 * nDotH
    return [tobyte(add32(mul32(c, kd), lum)) for c in (r, g, b)]


# ---------------------------------------------------------------------------------------------
# Self-check on hand-derived texels
# ---------------------------------------------------------------------------------------------

def _close(v, want, tol=Fraction(1, 10 ** 6)) -> bool:
    return all(_isfinite(_norm(x)) and abs(_exact(_norm(x)) - Fraction(w)) <= tol for x, w in zip(v, want))


def _self_check() -> None:
    # Interior maximum at the origin.
    a = [-256, -256, 0, 0, 0, 256]
    assert normal_path(a) == "interior" and normal(a) == (0, 0, 1)
    # Flat: a0..a4 zero.
    assert normal_path([0, 0, 0, 0, 0, 77]) == "flat" and normal([0, 0, 0, 0, 0, 77]) == (0, 0, 1)
    # Interior, a2 = 0: L = -u^2 - v^2 + u/4 + v/8, maximum (1/8, 1/16); every step exact but z.
    a = [-256, -256, 0, 64, 32, 0]
    assert normal_path(a) == "interior"
    lz = _rv.f32_sqrt(Fraction(251, 256))
    want = normalize((Fraction(1, 8), Fraction(1, 16), lz))
    assert normal(a) == want, (normal(a), want)
    # Interior, a2 != 0: a = (-2, -1, 1/2, 1, 0, 0): maximum (8/31, 2/31), via doubles.
    a = [-512, -256, 128, 256, 0, 0]
    assert normal_path(a) == "interior"
    lx, ly = to32(f64(Fraction(8, 31))), to32(f64(Fraction(2, 31)))
    disc = to32(f64(f64(1 - mul32(lx, lx)) - mul32(ly, ly)))
    assert normal(a) == normalize((lx, ly, _sqrtf(disc)))
    n = normal(a)
    assert _close(n[:2], (Fraction(8, 31), Fraction(2, 31))) and abs(n[2] ** 2 - Fraction(893, 961)) < Fraction(1, 10 ** 6)
    # Rim, hand-derived: L = u, maximum at (1, 0); the quartic's roots are exactly +-1.
    assert normal_path([0, 0, 0, 256, 0, 0]) == "rim" and normal([0, 0, 0, 256, 0, 0]) == (1, 0, 0)
    # Saddle: L = u^2 - v^2, maxima at (+-1, 0): the first of the cubic's roots, (1, 0).
    assert normal_path([256, -256, 0, 0, 0, 0]).startswith("rim")
    assert _close(normal([256, -256, 0, 0, 0, 0]), (1, 0, 0), Fraction(1, 1000))
    # computeMaximumOnCircle fails (db0 = db1 = db2 = 0, db3 != 0: 1/(-0) and 0/(-0)):
    # the stationary point stays (0, 0).
    a = [0, 256, 0, 0, 512, 0]
    assert normal_path(a) == "rim-failed" and normal(a) == (0, 0, 1)
    # Constant on the circle (db0..db3 = 0): (0, 1).
    a = [256, 256, 0, 0, 0, 0]
    assert normal_path(a) == "rim-constant" and normal(a) == (0, 1, 0)
    # Every search value below -1000: maxu = maxv = -1 survive, off the circle.
    a = [0, 0, 0, 256, 0, -300000]
    assert normal_path(a) == "rim-search"
    assert normal(a) == normalize((Fraction(-1), Fraction(-1), Fraction(0)))
    # RGB normal of three equal channels: their normal again (up to the sum's rounding).
    n = normal([-512, -256, 128, 256, 0, 0])
    assert _close(rgb_normal(*[[-512, -256, 128, 256, 0, 0]] * 3), n, Fraction(1, 10 ** 7))
    # Light.
    for lu, lv in [(0.6, 0.0), (3.0, -4.0), (0.3, 0.2), (-0.7071067811865476, 0.7071067811865476)]:
        assert light3(lu, lv)[:2] == _rv.light(lu, lv)
    assert light3(0.0, 0.0) == (0, 0, 1)
    # Diffuse gain 1 equals the default polynomial / 256 where every product is exact.
    a, rgb, lxy = [10, -20, 30, 40, -50, 60], [200, 100, 50], (Fraction(1, 2), Fraction(1, 4))
    n = normal(a)
    assert diffuse_gain_lrgb(a, rgb, n, lxy, Fraction(1)) == [
        tobyte(mul32(c, div32(_rv.eval_poly(a, *lxy), 256))) for c in rgb]
    assert diffuse_gain_rgb(a, a, a, n, lxy, Fraction(1)) == [tobyte(_rv.eval_poly(a, *lxy))] * 3
    # Gains.
    assert gain_value(0) == 1 and gain_value(100) == 10 and gain_value(50) == Fraction(11, 2)
    assert slider_fraction(100) == 1 and slider_fraction(50) == Fraction(1, 2)
    assert slider_fraction(40) == DEFAULT_KD and slider_fraction(70) == DEFAULT_KS
    # Specular with ks = 0: rgb * kd * lum, the highlight gone.
    l3 = light3(0.3, 0.2)
    a, rgb = [10, -20, 30, 40, -50, 200], [200, 100, 50]
    kd = slider_fraction(40)
    lum = div32(_rv.eval_poly(a, l3[0], l3[1]), 255)
    for mode in ("double", "powi"):
        assert specular_lrgb(a, rgb, normal(a), l3, kd, Fraction(0), 75, mode) == [
            tobyte(mul32(mul32(c, kd), lum)) for c in rgb]
    # Specular: normal = light = (0, 0, 1): nDotH = 1, so (rgb*kd + ks*255) * lum.
    ks = slider_fraction(70)
    z = (0, 0, 1)
    a = [0, 0, 0, 0, 0, 255]
    for mode in ("double", "powi"):
        assert specular_lrgb(a, [100, 0, 255], z, z, kd, ks, 75, mode) == [
            tobyte(add32(mul32(c, kd), mul32(ks, 255))) for c in (100, 0, 255)]
    assert specular_rgb(a, a, a, z, z, kd, ks, 1) == [tobyte(add32(mul32(255, kd), mul32(mul32(255, ks), 2)))] * 3
    # powi against exact powers: 0.5^e exact.
    assert _powi(Fraction(1, 2), 150) == 0  # 2^-22 * 2^-128 = 2^-150: a tie, to even (0)
    assert to32(pow64(Fraction(1, 2), 150)) == 0
    assert _powi(Fraction(1, 2), 20) == Fraction(1, 2 ** 20)
    # Normal colours.
    assert normal_color((0, 0, 1)) == [127, 127, 255]
    assert normal_color((-1, NAN, Fraction(1, 2))) == [0, 0, 191]
    # IEEE specials.
    assert _isnan(div32(0, 0)) and div32(1, -0.0) == -INF and _signbit(mul32(-6, 0))
    assert tobyte(NAN) == 0 and tobyte(INF) == 255 and tobyte(-INF) == 0


if __name__ == "__main__":
    _self_check()
    print("rtiviewer_ops self-check passed")
