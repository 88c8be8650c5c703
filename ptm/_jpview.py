"""jpview's relighting, normals, diffuse gain, specular enhancement and normal map, byte for byte.

jpview is HP Labs' Java PTM viewer (Clifford Lyon, 2004). Read from its source as the synergynet
project keeps it (github.com/synergynet/synergynet3.1, ``synergynet3-museum-table/src/main/java/
jpview``, commit 9dd05da, the 2004 code; the 2016 edition there changes no arithmetic): io/PTMIO
``cFinal``, io/LRGBReader, io/RGBReader, transforms/DirectionalLightOp (the default view),
DiffuseGainOp, SpecularOp, NormalMapOp, ptms/HPNormals with graphics/GraphicsGems (Schwarze's
quadric, cubic and quartic solvers in double), graphics/Vec3f, Utils. docs/reflectance.md, "jpview",
says what each step is and where jpview's code does something surprising. The sliders (gui/
SpecularControls, DiffuseGainControls: ``((float) val) / 100`` and ``/ 8`` of a 0..100 JSlider) are
from the 2004 gui classes, which the synergynet copy does not keep (read in a public code index).

Java's arithmetic, modelled exactly: float is binary32 with every operation rounded (numpy float32),
double is float64, int is 32 bits and wraps (`_i32`), ``>>`` floors, ``(int)`` truncates, saturates
and takes NaN to 0 (`_to_int`), ``Math.round(float)`` is floor(x + 1/2) exactly, saturating
(`_round`: Java 7's rule; Java 6's floor(x + 0.5f), with a float add, differs only at 0.49999997f
and odd integers from 2^23 to 2^24). Java's Math.pow, acos, cos and sin are specified to an ulp and
differ between JVMs; this machine's libm stands in for them (`ptm._libm`). Measured against
jpview's own classes on OpenJDK 17 (docs/reflectance.md, "jpview's operations"): every image byte
equal; a rim normal's x and y equal; its z, where 1 - n0^2 - n1^2 is within rounding of 0, can be 0
here and at most 2^-26 there (HotSpot's Math.cos differs from glibc's cos in the last bit on such
arguments), which moved no byte of any image. A phong table entry would move only where its double
lies within an ulp of a float32 rounding boundary.

What ptmsim gives jpview: the light's float (u, v) directly (jpview computes it from the mouse,
``u = (x - W/2) / (W/2)``, and never clamps it to the unit disk); the luminance slider at its default
1.0; the scale rounded to float32 from ptmsim's float64 (jpview's Float.parseFloat of the header text
is the same float unless the decimal lies within about 2^-53, relative, of a midpoint between two
floats, where rounding through float64 first can land on the other one).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ._container import Ptm
from ._errors import PtmError
from ._libm import libm_call, libm_masked

__all__ = ["NORMAL_PATHS", "JPVIEW_GAIN", "JPVIEW_SPECULAR", "jpview_coefficients", "jpview_relight", "jpview_normals",
           "jpview_normal_map", "jpview_diffuse_gain", "jpview_specular", "jpview_specular_parameters"]

F32, F64 = np.float32, np.float64
_INT_MIN, _INT_MAX = -(2 ** 31), 2 ** 31 - 1
#: HPNormals' ``zerotol`` and ``eps``; GraphicsGems' ``EQN_EPS``.
_ZEROTOL = 1.0e-5
_EQN_EPS = 1e-9

#: The diffuse gain: LRGBPTM's default 3.5; the slider (0..100) sets value / 8; an LRGB PTM keeps at
#: least 1 (``setDGain`` takes max(f, 1)), an RGB PTM's does not clamp.
JPVIEW_GAIN = {"default": 3.5, "step": 0.125, "max": 12.5, "min_lrgb": 1.0, "min_rgb": 0.0}
#: The specular sliders: kd and ks value / 100 (0..1), the exponent the value itself (0..100);
#: LRGBPTM's defaults kd 0.4, ks 0.78, exponent 75; RGBPTM's kd 0.25.
JPVIEW_SPECULAR = {"kd": 0.4, "kd_rgb": 0.25, "ks": 0.78, "exp": 75, "exp_min": 0, "exp_max": 100}
#: ``Math.round(getLuminance() * 256)`` at the luminance slider's default 1.0.
_LUM_Q = 256


# ---- Java's int, casts and rounding -------------------------------------------------------------

def _i32(x) -> np.ndarray:
    """int64 values wrapped to Java's 32-bit int (two's complement)."""
    x = np.asarray(x, np.int64)
    return ((x + 2 ** 31) & 0xFFFFFFFF) - 2 ** 31


def _to_int(x) -> np.ndarray:
    """Java's ``(int)`` of a float or double: toward zero, NaN 0, saturating; int64 values."""
    x = np.asarray(x, F64)
    with np.errstate(invalid="ignore"):
        t = np.trunc(np.where(np.isnan(x), 0.0, x))
    return np.clip(t, _INT_MIN, _INT_MAX).astype(np.int64)


def _round(x) -> np.ndarray:
    """Java's ``Math.round(float)``: the nearest int, ties toward +infinity (floor(x + 1/2), exact in
    float64 for a float32 x), NaN 0, saturating; int64 values."""
    x = np.asarray(x, F32).astype(F64)
    with np.errstate(invalid="ignore"):
        return _to_int(np.floor(x + 0.5))


def _clamp_byte(x) -> np.ndarray:
    return np.clip(x, 0, 255).astype(np.uint8)


def _f32(x) -> np.ndarray:
    return np.asarray(x, F32)


# ---- loading and the default view ----------------------------------------------------------------

def jpview_coefficients(p: Ptm) -> np.ndarray:
    """The ints jpview keeps per coefficient (PTMIO ``cFinal``): ``(int)((raw - bias) * scale)``, the int
    difference converted to float and multiplied by the float scale; int64, shaped like ``p.coeffs``."""
    diff = _i32(p.coeffs.astype(np.int64) - p.bias)
    with np.errstate(over="ignore", invalid="ignore"):
        return _to_int(diff.astype(F32) * p.scale.astype(F32))


def _light_terms(lu, lv) -> list[np.ndarray]:
    """DirectionalLightOp's ints [_uu, _vv, _uv, _u, _v]: each ``Math.round(x * 256)`` of the float
    u^2, v^2, uv, u, v (the squares and product float32, rounded on their own: no Q8 products)."""
    u, v = _f32(lu), _f32(lv)
    with np.errstate(over="ignore", invalid="ignore"):
        return [_round(t * F32(256)) for t in (u * u, v * v, u * v, u, v)]


def _intensity(a: np.ndarray, terms: list[np.ndarray]) -> np.ndarray:
    """``((a0 _uu) >> 8) + ((a1 _vv) >> 8) + ((a2 _uv) >> 8) + ((a3 _u) >> 8) + ((a4 _v) >> 8) + a5`` in
    int32; a (..., 6), terms broadcast against a[..., 0]."""
    total = a[..., 5]
    for i in range(5):
        total = total + (_i32(a[..., i] * terms[i]) >> 8)
    return _i32(total)


def _lrgb_colour(rgb: np.ndarray, level: np.ndarray) -> np.ndarray:
    """``m = _lum * I``, each channel ``(c * m) >> 16``, clamped to a byte."""
    m = _i32(_LUM_Q * level)
    return _clamp_byte(_i32(rgb.astype(np.int64) * m[..., None]) >> 16)


def _broadcast_terms(p: Ptm, terms: list[np.ndarray]) -> list[np.ndarray]:
    """Light terms against a polynomial axis: per-texel maps (H, W) gain a channel axis for RGB PTMs."""
    if p.kind == "RGB":
        return [t[..., None] if t.ndim == 2 else t for t in terms]
    return terms


def jpview_relight(p: Ptm, lu, lv) -> tuple[np.ndarray, np.ndarray]:
    """DirectionalLightOp: (image uint8 (H, W, 3), the int luminance per texel, or per channel for RGB
    PTMs, as float64). LRGB: ``(c (256 I)) >> 16`` clamped; RGB: each channel's I clamped."""
    a = jpview_coefficients(p)
    level = _intensity(a, _broadcast_terms(p, _light_terms(lu, lv)))
    if p.kind == "LRGB":
        return _lrgb_colour(p.rgb, level), level.astype(F64)
    return _clamp_byte(level), level.astype(F64)


# ---- HPNormals, in double ------------------------------------------------------------------------

def _is_zero(x):
    return (x > -_EQN_EPS) & (x < _EQN_EPS)


def _cbrt(x: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """GraphicsGems ``cbrt``: Math.pow(x, 1.0 / 3.0) for x > 0, -Math.pow(-x, 1.0 / 3.0) for x < 0,
    else 0 (NaN included)."""
    out = np.zeros(x.shape, F64)
    pos, neg = mask & (x > 0), mask & (x < 0)
    out[pos] = libm_call("pow", x[pos], 1.0 / 3.0)
    out[neg] = -libm_call("pow", -x[neg], 1.0 / 3.0)
    return out


def _solve_quadric(c0, c1, c2):
    """``SolveQuadric`` (x^2 + px + q): (num, s0, s1); num -1 where D is NaN (the source's "never reached":
    only the quadric-only rim case, db2 = 0, reaches it, and returns it as a failed solve)."""
    p = c1 / (2 * c2)
    q = c0 / c2
    d = p * p - q
    zero = _is_zero(d)
    sq = np.sqrt(np.where(d > 0, d, 0.0))
    num = np.where(zero, 1, np.where(d < 0, 0, np.where(d > 0, 2, -1)))
    return num, np.where(zero, -p, sq - p), -sq - p


def _solve_cubic(c0, c1, c2, c3, mask):
    """``SolveCubic`` (x^3 + Ax^2 + Bx + C, Cardano) in double: (num, s (k, 3))."""
    A, B, C = c2 / c3, c1 / c3, c0 / c3
    sq_a = A * A
    p = 1.0 / 3 * (-1.0 / 3 * sq_a + B)
    q = 1.0 / 2 * (2.0 / 27 * A * sq_a - 1.0 / 3 * A * B + C)
    cb_p = p * p * p
    d = q * q + cb_p
    k = A.shape[0]
    s = np.zeros((k, 3), F64)
    zero_d = _is_zero(d)
    triple = zero_d & _is_zero(q)
    double_root = zero_d & ~triple
    three = ~zero_d & (d < 0)
    one = ~zero_d & ~(d < 0)  # D > 0, or NaN: the source's final else
    u = _cbrt(-q, mask & double_root)
    s[:, 0] = np.where(double_root, 2 * u, s[:, 0])
    s[:, 1] = np.where(double_root, -u, s[:, 1])
    m3 = mask & three
    arg = np.where(three, -q / np.sqrt(np.where(three, -cb_p, 1.0)), 0.0)
    phi = 1.0 / 3 * libm_masked("acos", arg, m3)
    t = 2 * np.sqrt(np.where(three, -p, 0.0))
    s[:, 0] = np.where(three, t * libm_masked("cos", phi, m3), s[:, 0])
    s[:, 1] = np.where(three, -t * libm_masked("cos", phi + math.pi / 3, m3), s[:, 1])
    s[:, 2] = np.where(three, -t * libm_masked("cos", phi - math.pi / 3, m3), s[:, 2])
    m1 = mask & one
    sqrt_d = np.sqrt(d)  # NaN where D < 0: those lanes are not taken
    s[:, 0] = np.where(one, _cbrt(sqrt_d - q, m1) + -_cbrt(sqrt_d + q, m1), s[:, 0])
    s[:, 0] = np.where(triple, 0.0, s[:, 0])
    num = np.where(triple, 1, np.where(double_root, 2, np.where(three, 3, 1)))
    sub = 1.0 / 3 * A
    for i in range(3):
        s[:, i] = np.where(i < num, s[:, i] - sub, s[:, i])
    return num, s


def _solve_quartic(c0, c1, c2, c3, c4, mask):
    """``SolveQuartic`` (x^4 + Ax^3 + Bx^2 + Cx + D, Ferrari) in double: (num, s (k, 4))."""
    A, B, C, D = c3 / c4, c2 / c4, c1 / c4, c0 / c4
    sq_a = A * A
    p = -3.0 / 8 * sq_a + B
    q = 1.0 / 8 * sq_a * A - 1.0 / 2 * A * B + C
    r = -3.0 / 256 * sq_a * sq_a + 1.0 / 16 * sq_a * B - 1.0 / 4 * A * C + D
    k = A.shape[0]
    rows = np.arange(k)
    zero_r = _is_zero(r)
    ones, zeros = np.ones(k, F64), np.zeros(k, F64)
    # no absolute term: y (y^3 + py + q) = 0, then s[num++] = 0
    num_a, s3 = _solve_cubic(q, p, zeros, ones, mask & zero_r)
    s_a = np.zeros((k, 4), F64)
    s_a[:, :3] = s3
    s_a[rows, num_a] = 0.0
    num_a = num_a + 1
    # the resolvent cubic's first solution z, then two quadrics
    _, s_z = _solve_cubic(1.0 / 2 * r * p - 1.0 / 8 * q * q, -r, -1.0 / 2 * p, ones, mask & ~zero_r)
    z = s_z[:, 0]
    u = z * z - r
    v = 2 * z - p
    no_roots = ~(_is_zero(u) | (u > 0)) | ~(_is_zero(v) | (v > 0))  # "else return 0", before resubstituting
    u = np.where(_is_zero(u), 0.0, np.sqrt(np.where(u > 0, u, 0.0)))
    v = np.where(_is_zero(v), 0.0, np.sqrt(np.where(v > 0, v, 0.0)))
    neg_q = q < 0
    n1, a1, b1 = _solve_quadric(z - u, np.where(neg_q, -v, v), ones)
    n2, a2, b2 = _solve_quadric(z + u, np.where(neg_q, v, -v), ones)
    # SolveQuadric's "never reached" -1 needs a NaN D, and with coefficients of ints / 256 z, u and v stay
    # finite (below about 1e125), so n1 is never -1 here and the second quadric's offset never negative.
    s_b = np.zeros((k, 4), F64)
    s_b[:, 0] = np.where(n1 >= 1, a1, s_z[:, 0])  # an unwritten s keeps the cubic's value (never read)
    s_b[:, 1] = np.where(n1 >= 2, b1, s_z[:, 1])
    for start in (0, 1, 2):  # the second quadric writes at offset num
        at = n1 == start
        s_b[:, start] = np.where(at & (n2 >= 1), a2, s_b[:, start])
        s_b[:, start + 1] = np.where(at & (n2 >= 2), b2, s_b[:, start + 1])
    num_b = np.where(no_roots, 0, n1 + n2)
    num = np.where(zero_r, num_a, num_b)
    s = np.where(zero_r[:, None], s_a, s_b)
    sub = 1.0 / 4 * A
    for i in range(4):
        s[:, i] = np.where(i < num, s[:, i] - sub, s[:, i])
    return num, s


def _poly(a, u, v):
    """``a[0]*u*u + a[1]*v*v + a[2]*u*v + a[3]*u + a[4]*v + a[5]`` in double, left to right."""
    return a[0] * u * u + a[1] * v * v + a[2] * u * v + a[3] * u + a[4] * v + a[5]


def _on_circle(t):
    """The circle's parametrisation: (2t / (1 + t^2), (1 - t^2) / (1 + t^2))."""
    return 2 * t / (1 + t * t), (1 - t * t) / (1 + t * t)


@functools.cache
def _search_points() -> tuple[np.ndarray, np.ndarray]:
    """The 21 points between 260 and 280 degrees: ``inc = (1 / 9.0) / 20 * k``, ``arg = Math.PI * (26.0 /
    18.0 + inc)``, ``(Math.cos(arg), Math.sin(arg))``."""
    arg = math.pi * (26.0 / 18.0 + (1 / 9.0) / 20 * np.arange(21, dtype=F64))
    return libm_call("cos", arg), libm_call("sin", arg)


def _maximum_on_circle(a, n0, n1):
    """``computeMaximumOnCircle`` for the rim texels: (stat (k,) bool: it returned 1, n0, n1, where the
    260..280 degree search won)."""
    a0, a1, a2, a3, a4 = a[:5]
    db0 = a2 - a3
    db1 = 4 * a1 - 2 * a4 - 4 * a0
    db2 = -6 * a2
    db3 = -4 * a1 - 2 * a4 + 4 * a0
    db4 = a2 + a3
    constant = ((np.abs(db0) < _ZEROTOL) & (np.abs(db1) < _ZEROTOL) & (np.abs(db2) < _ZEROTOL)
                & (np.abs(db3) < _ZEROTOL))
    k = a0.shape[0]
    quartic = ~constant & (db0 != 0)
    cubic = ~constant & ~quartic & (db1 != 0)
    ones = np.ones(k, F64)
    n4, s4 = _solve_quartic(db4, db3, db2, db1, np.where(quartic, db0, ones), quartic)
    n3, s3 = _solve_cubic(db4, db3, db2, np.where(cubic, db1, ones), cubic)
    n2, q0, q1 = _solve_quadric(db4, db3, db2)  # db2 may be 0 ("TODO"): IEEE infinities and NaNs, as in Java
    s2 = np.zeros((k, 4), F64)
    s2[:, 0], s2[:, 1] = q0, q1
    s3 = np.concatenate([s3, np.zeros((k, 1), F64)], axis=1)
    nroots = np.where(quartic, n4, np.where(cubic, n3, n2))
    zeros = np.where(quartic[:, None], s4, np.where(cubic[:, None], s3, s2))
    # one root: index 0; else Utils.indexOfMax over the roots' values (the first largest; NaN never wins)
    index = np.zeros(k, np.int64)
    best = _poly(a, *_on_circle(zeros[:, 0]))
    for i in range(1, 4):
        val = _poly(a, *_on_circle(zeros[:, i]))
        take = (nroots > 1) & (i < nroots) & (val > best)
        index, best = np.where(take, i, index), np.where(take, val, best)
    z = zeros[np.arange(k), index]
    u, v = _on_circle(z)
    # the 260..280 degree search (the point (0, -1) is only a limit of the parametrisation)
    su, sv = _search_points()
    maxval, maxu, maxv = np.full(k, -1000.0), np.full(k, -1.0), np.full(k, -1.0)
    for j in range(su.size):
        pv = _poly(a, su[j], sv[j])
        better = maxval < pv
        maxval, maxu, maxv = np.where(better, pv, maxval), np.where(better, su[j], maxu), np.where(better, sv[j], maxv)
    search = maxval > _poly(a, *_on_circle(z))
    found = nroots > 0
    out0 = np.where(constant, 0.0, np.where(found, np.where(search, maxu, u), n0))
    out1 = np.where(constant, 1.0, np.where(found, np.where(search, maxv, v), n1))
    return constant | found, out0, out1, search & found & ~constant


#: `jpview_normals` paths, by code: the rim maximum (found, found by the 260..280 degree search, or the
#: solver failing and the point scaled), the interior maximum (inside the disk, or outside it and kept
#: because ``n0 n0 + n1 n0`` is not the radius), the flat polynomial.
NORMAL_PATHS = ("interior", "rim", "rim: solver failed", "rim: 260..280 degree search", "flat",
                "interior outside the disk (kept: n0 n0 + n1 n0 < 1)")


def _hp_normals(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``HPNormals.getNormals`` on int coefficients c (k, 6): float32 (k, 3) and path codes (k,) into
    `NORMAL_PATHS`."""
    a = [c[:, i].astype(F64) / 256 for i in range(6)]
    a0, a1, a2, a3, a4, _ = a
    with np.errstate(all="ignore"):
        det = a2 * a2 - 4 * a1 * a0
        degenerate = np.abs(det) < _ZEROTOL
        axis = ~degenerate & (np.abs(a2) < _ZEROTOL)
        n0_gen = (2.0 * a1 * a3 - a2 * a4) / (a2 * a2 - 4.0 * a1 * a0)
        n1_gen = (-2.0 * a0 * n0_gen - a3) / a2
        n0 = np.where(degenerate, 0.0, np.where(axis, -1.0 * a3 / (2.0 * a0), n0_gen))
        n1 = np.where(degenerate, 0.0, np.where(axis, -1.0 * a4 / (2.0 * a1), n1_gen))
        flat = ((np.abs(a0) < _ZEROTOL) & (np.abs(a1) < _ZEROTOL) & (np.abs(a2) < _ZEROTOL)
                & (np.abs(a3) < _ZEROTOL) & (np.abs(a4) < _ZEROTOL))
        length2d = n0 * n0 + n1 * n0  # sic: n1 * n0, not n1 * n1 (HPNormals as written)
        maxfound = (4 * a0 * a1 - a2 * a2 > _ZEROTOL) & (a0 < -_ZEROTOL)
        rim = ~flat & ((length2d > 1 - _ZEROTOL) | ~maxfound)
        path = np.where(flat, 4, 0).astype(np.uint8)
        if rim.any():
            stat, r0, r1, searched = _maximum_on_circle([x[rim] for x in a], n0[rim], n1[rim])
            path[rim] = np.where(~stat, 2, np.where(searched, 3, 1))
            root = np.sqrt(length2d[rim])  # NaN for a negative length2d: the test below is then false
            scale = ~stat & (root > _ZEROTOL)
            n0[rim] = np.where(scale, r0 / root, r0)
            n1[rim] = np.where(scale, r1 / root, r1)
        disc = 1.0 - n0 * n0 - n1 * n1
        path[~flat & ~rim & (disc < 0.0)] = 5
        n2 = np.where(disc < 0.0, 0.0, np.sqrt(disc).astype(F32).astype(F64))  # (float) Math.sqrt(disc)
        n0, n1, n2 = np.where(flat, 0.0, n0), np.where(flat, 0.0, n1), np.where(flat, 1.0, n2)
        length = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2)  # Utils.normalize3(double[])
        return np.stack([n0 / length, n1 / length, n2 / length], axis=1).astype(F32), path


_CHUNK = 1 << 16


def jpview_normals(p: Ptm, progress=None) -> tuple[np.ndarray, np.ndarray]:
    """jpview's normals (HPNormals on its int coefficients, in double, stored as float) and their path
    codes into `NORMAL_PATHS`: float32 (H, W, 3) and (H, W) for an LRGB PTM, (H, W, 3, 3) and (H, W, 3)
    for an RGB PTM (each channel's, as RGBPTM.getChannelNormals)."""
    c = jpview_coefficients(p).reshape(-1, 6)
    out = np.empty((c.shape[0], 3), F32)
    path = np.empty(c.shape[0], np.uint8)
    for k0 in range(0, c.shape[0], _CHUNK):
        out[k0:k0 + _CHUNK], path[k0:k0 + _CHUNK] = _hp_normals(c[k0:k0 + _CHUNK])
        if progress is not None:
            progress("normals", min(c.shape[0], k0 + _CHUNK), c.shape[0])
    return out.reshape(p.coeffs.shape[:-1] + (3,)), path.reshape(p.coeffs.shape[:-1])


def jpview_normal_map(normals: np.ndarray) -> np.ndarray:
    """NormalMapOp (Vec3f.toPixel): each component ``Math.round(((x + 1f) / 2f) * 255f)`` clamped, uint8;
    black for an exactly zero normal (which HPNormals never gives)."""
    n = _f32(normals)
    with np.errstate(invalid="ignore"):
        out = _clamp_byte(_round((n + F32(1)) / F32(2) * F32(255)))
    return np.where(np.all(n == 0, axis=-1, keepdims=True), np.uint8(0), out)


# ---- the operations ------------------------------------------------------------------------------

def _check(name: str, x: float, lo: float, hi: float, step: float | None, field: str) -> None:
    if not (isinstance(x, (int, float, np.floating, np.integer)) and math.isfinite(x) and lo <= x <= hi):
        raise PtmError(f"jpview's {name} lies in {lo:g}..{hi:g}, got {x}", field=field)
    if step is not None and abs(x / step - round(x / step)) > 1e-9:
        raise PtmError(f"jpview's {name} slider moves in steps of {step:g}; {x} is not one of them", field=field)


def _gain_coefficients(a: np.ndarray, normals: np.ndarray, g: F32) -> np.ndarray:
    """``computeDGainCoeffLRGB`` (and per channel RGB): the int coefficients about each normal's (x, y)."""
    lu, lv = normals[..., 0].astype(F32), normals[..., 1].astype(F32)
    with np.errstate(all="ignore"):
        r = np.sqrt((lu * lu + lv * lv).astype(F64))
        big = r > 1  # then lu /= sqrt(lu^2 + lv^2) in double, and lv by the norm of the new lu (as written)
        lu = np.where(big, (lu.astype(F64) / r).astype(F32), lu)
        lv = np.where(big, (lv.astype(F64) / np.sqrt((lu * lu + lv * lv).astype(F64))).astype(F32), lv)
        lu2, lv2 = lu * lu, lv * lv
        af = [a[..., i].astype(F32) for i in range(6)]
        one_g = F32(1) - g
        ap = [_to_int(g * af[0]), _to_int(g * af[1]), _to_int(g * af[2])]
        two0 = _i32(2 * a[..., 0]).astype(F32)  # 2 * coeff[0]: the int doubled, then float
        two1 = _i32(2 * a[..., 1]).astype(F32)
        ap.append(_to_int(one_g * (two0 * lu + af[2] * lv) + af[3]))
        ap.append(_to_int(one_g * (two1 * lv + af[2] * lu) + af[4]))
        d3 = _i32(a[..., 3] - ap[3]).astype(F32)
        d4 = _i32(a[..., 4] - ap[4]).astype(F32)
        ap.append(_to_int(one_g * (af[0] * lu2 + af[1] * lv2 + af[2] * lu * lv) + d3 * lu + d4 * lv + af[5]))
    return np.stack(ap, axis=-1)


def jpview_diffuse_gain(p: Ptm, lu, lv, gain: float = JPVIEW_GAIN["default"], normals=None) -> np.ndarray:
    """DiffuseGainOp, uint8 (H, W, 3): the coefficients transformed about jpview's normals, then evaluated as
    DirectionalLightOp does. An RGB PTM's output carries, as jpview's does, the green channel's level in
    blue and the blue channel's in green (RGBXform's ``blue = intensity[1]; green = intensity[2]``)."""
    lrgb = p.kind == "LRGB"
    _check("diffuse gain", gain, JPVIEW_GAIN["min_lrgb"] if lrgb else JPVIEW_GAIN["min_rgb"], JPVIEW_GAIN["max"],
           JPVIEW_GAIN["step"], "diffuse_gain")
    from ._relight import parse_light  # (which imports this module)

    lu, lv, _ = parse_light(p, (lu, lv))  # finite and within +-MAX_LIGHT, as every profile's
    a = jpview_coefficients(p)
    nrm = jpview_normals(p)[0] if normals is None else normals
    ap = _gain_coefficients(a, nrm, F32(gain))
    level = _intensity(ap, _broadcast_terms(p, _light_terms(lu, lv)))
    if lrgb:
        return _lrgb_colour(p.rgb, level)
    return _clamp_byte(level[..., [0, 2, 1]])


def jpview_specular_parameters(kd: float, ks: float, exp: float) -> tuple[float, float, int]:
    """kd and ks on jpview's sliders (value / 100, 0..1) and the exponent an integer 0..100, refused
    otherwise: (kd, ks, exp)."""
    _check("kd", kd, 0.0, 1.0, 0.01, "specular")
    _check("ks", ks, 0.0, 1.0, 0.01, "specular")
    _check("exponent", exp, JPVIEW_SPECULAR["exp_min"], JPVIEW_SPECULAR["exp_max"], 1, "specular")
    return float(kd), float(ks), int(exp)


def _slider_float(x: float) -> F32:
    """A 0..1 slider's float, value / 100 in float (an int value divided by 100 as a float)."""
    return F32(round(x * 100)) / F32(100)


def _normalize3(x, y, z):
    """Utils.normalize3(float[]): each component / (float) Math.sqrt(x x + y y + z z), the sum in float."""
    n = np.sqrt((x * x + y * y + z * z).astype(F64)).astype(F32)
    return x / n, y / n, z / n


def _phong(exp: int, index: np.ndarray) -> np.ndarray:
    """``phong[i] = (float) Math.pow(((float) i) / 1000, exp)`` at the indices used."""
    used, inverse = np.unique(index, return_inverse=True)
    base = (used.astype(F32) / F32(1000)).astype(F64)
    return libm_call("pow", base, float(exp)).astype(F32)[inverse].reshape(index.shape)


def jpview_specular(p: Ptm, lu, lv, kd: float | None = None, ks: float = JPVIEW_SPECULAR["ks"],
                    exp: int = JPVIEW_SPECULAR["exp"], normals=None) -> np.ndarray:
    """SpecularOp at luminance 1.0 without an environment map, uint8 (H, W, 3).

    L = normalize(u, v, sqrt(1 - u^2 - v^2) or 0), H = normalize((L + (0, 0, 1)) / 2), both float;
    ``k = phong[Math.round(clamp(N . H, 0, 1) 999)]``. LRGB: each channel
    ``Math.round(((((c I KD) >> 8) 255) >> 8) + 255 k ks I)``, then ``(x 256) >> 8 >> 8`` clamped, with
    KD = Math.round(kd 256): no N . L, the highlight white and times the luminance I. RGB: each channel
    ``Math.round(((I_c KD) >> 8) (N_c . L) + k_c (3 ks) I_c)``, ``(x 256) >> 8``, clamped.
    kd defaults to the PTM kind's (0.4 LRGB, 0.25 RGB)."""
    from ._relight import parse_light  # (which imports this module)

    lrgb = p.kind == "LRGB"
    lu, lv, _ = parse_light(p, (lu, lv))
    kd = JPVIEW_SPECULAR["kd" if lrgb else "kd_rgb"] if kd is None else kd
    kd, ks, exp = jpview_specular_parameters(kd, ks, exp)
    kd32, ks32 = _slider_float(kd), _slider_float(ks)
    kdiff = int(_round(kd32 * F32(256)))
    kspec = ks32 if lrgb else ks32 * F32(3)
    a = jpview_coefficients(p)
    nrm = (jpview_normals(p)[0] if normals is None else normals).astype(F32)
    u, v = _f32(lu), _f32(lv)
    terms = _broadcast_terms(p, _light_terms(u, v))
    with np.errstate(all="ignore"):
        inner = F32(1) - u * u - v * v
        w = np.where(inner > 0, np.sqrt(np.where(inner > 0, inner, F32(0)).astype(F64)).astype(F32), F32(0))
        lx, ly, lz = _normalize3(u, v, w.astype(F32))
        hx, hy, hz = _normalize3((lx + F32(0)) * F32(0.5), (ly + F32(0)) * F32(0.5), (lz + F32(1)) * F32(0.5))
        if not lrgb:  # per channel: the channel's normal (H, W, 3 channels, 3)
            lx, ly, lz, hx, hy, hz = (np.asarray(x)[..., None] if np.ndim(x) == 2 else x
                                      for x in (lx, ly, lz, hx, hy, hz))
        ndoth = nrm[..., 0] * hx + nrm[..., 1] * hy + nrm[..., 2] * hz
        ndoth = np.minimum(F32(1), np.maximum(F32(0), ndoth))  # NaN stays NaN (Math.min/max)
        k = _phong(exp, _round(ndoth * F32(999)))
        level = _intensity(a, terms)
        level_f = level.astype(F32)
        if lrgb:
            diffuse = _i32(_i32(_i32(p.rgb.astype(np.int64) * level[..., None]) * kdiff) >> 8)
            diffuse = _i32(diffuse * 255) >> 8
            highlight = (F32(255) * k * kspec * level_f)[..., None]
            c = _round(diffuse.astype(F32) + highlight)
            return _clamp_byte(_i32(_i32(c) * _LUM_Q) >> 8 >> 8)
        ndotl = nrm[..., 0] * lx + nrm[..., 1] * ly + nrm[..., 2] * lz
        c = _round((_i32(level * kdiff) >> 8).astype(F32) * ndotl + k * kspec * level_f)
        return _clamp_byte(_i32(_i32(c) * _LUM_Q) >> 8)
