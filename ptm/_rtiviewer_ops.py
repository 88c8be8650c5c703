"""RTIViewer's normals, diffuse gain, specular enhancement and normal map, byte for byte.

Read from RTIViewer 1.1's source (github.com/bakulf/RTIViewer, rtiviewer/src): ptm.h
``calculateNormal``, ptm.cpp ``loadData`` (an RGB PTM's normal: its channels' normals summed,
divided by 3, normalised), util.h (``computeMaximumOnCircle`` and its quadric, cubic and quartic
solvers, ``tobyte``, ``toColor``, ``zerotol = 1e-5``), diffusegain.cpp ``applyModel``,
specularenhanc.cpp, normalsrendering.cpp; vcglib's ``Point3f`` (Normalize divides by the float
norm when it is positive).

The build reproduced is a Linux x86-64 one: GCC 6 or later (C++14), qmake's -O2, no
-ffast-math, SSE arithmetic (every float operation rounded to float32, every double one to
float64, no FMA contraction). The source mixes the two on purpose or not: ``coeff / 256.0``,
``2.0 * a[0]`` and ``1.0 - lx*lx`` are double, then stored in floats; each is written below with
its precision. Because vcg/math/base.h includes <math.h>, libstdc++ brings the float overloads of
sqrt, acos, cos, sin and pow into the global namespace: a float argument calls sqrtf, acosf,
cosf, sinf, powf, a double one the double function. Those (but sqrt, which IEEE fixes) are this
machine's libm (glibc), called through ctypes on the exact arguments, so the profile renders what
RTIViewer built against this machine's libm would. Specular's ``pow(float, int)`` is the double
``pow`` since C++11; a C++98 build calls libgcc's ``__powisf2`` (square and multiply in float):
``pow_mode`` chooses ("double", the default, or "powi").

C++'s undefined behaviour, as x86-64 GCC compiles it: ``static_cast<unsigned char>`` of NaN
(``tobyte`` of a NaN normal or level) gives 0 (cvttss2si's 0x80000000, low byte); the quartic's
``s[-1]`` write, reachable only from non-finite intermediates, is dropped.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ._container import Ptm
from ._errors import PtmError
from ._libm import libm_call, libm_masked
from ._rtiviewer import F32, _eval_poly, _tobyte, rtiviewer_coefficients, rtiviewer_light_xyz

__all__ = ["RTIVIEWER_GAIN", "RTIVIEWER_SPECULAR", "POW_MODES", "rtiviewer_normals", "rtiviewer_normal_map",
           "rtiviewer_diffuse_gain", "rtiviewer_specular", "rtiviewer_gain_slider", "rtiviewer_slider_fraction",
           "rtiviewer_specular_parameters"]

F64 = np.float64
#: util.h ``static const float zerotol = 1.0e-5``; ``isZero``'s ``float limit = 1e-9``.
_ZEROTOL = F32(1.0e-5)
_ISZERO = F32(1e-9)

#: DiffuseGain's constructor default and slider range (diffusegain.cpp): gain 2.0 on 1..10.
RTIVIEWER_GAIN = {"default": 2.0, "min": 1.0, "max": 10.0}
#: SpecularEnhancement's defaults and ranges (specularenhanc.cpp): kd 0.4, ks 0.7 (sliders 0..100
#: mapped to 0..1), exponent 75 on 1..150 (an int).
RTIVIEWER_SPECULAR = {"kd": 0.4, "ks": 0.7, "exp": 75, "exp_min": 1, "exp_max": 150}
POW_MODES = ("double", "powi")


def _sqrtf(x):
    return np.sqrt(np.asarray(x, F32))  # IEEE square root: the hardware's sqrtss


def _is_zero(x):
    return (x > -_ISZERO) & (x < _ISZERO)


# ---- util.h's polynomial solvers, over arrays; s is (k, 4) float32, num (k,) int ----

_THIRD_F = F32(1.0) / F32(3.0)  # cubeRoot's 1.0f / 3.0f


def _cube_root(x: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """``cubeRoot``: powf(x, 1/3f) for x > 0, -powf(-x, 1/3f) for x < 0, else 0 (NaN included)."""
    pos, neg = mask & (x > 0), mask & (x < 0)
    out = np.zeros(x.shape, F32)
    out[pos] = libm_call("powf", x[pos], float(_THIRD_F))
    out[neg] = -libm_call("powf", -x[neg], float(_THIRD_F))
    return out


def _solve_quadric(c0, c1, c2):
    """``solveQuadric`` (normal form x^2 + px + q): (num, s0, s1); num -1 where D is NaN."""
    p = c1 / (F32(2) * c2)
    q = c0 / c2
    d = p * p - q
    zero = _is_zero(d)
    sq = _sqrtf(np.where(d > 0, d, F32(0)))
    num = np.where(zero, 1, np.where(d < 0, 0, np.where(d > 0, 2, -1)))
    s0 = np.where(zero, -p, sq - p).astype(F32)
    s1 = (-sq - p).astype(F32)
    return num, s0, s1


def _solve_cubic(c0, c1, c2, c3, mask):
    """``solveCubic`` (normal form x^3 + Ax^2 + Bx + C, Cardano): (num, s (k, 4))."""
    A, B, C = c2 / c3, c1 / c3, c0 / c3
    sq_a = A * A
    p = (F64(1.0 / 3) * (F64(-1.0 / 3) * sq_a.astype(F64) + B.astype(F64))).astype(F32)
    q = (F64(1.0 / 2) * ((F64(2.0 / 27) * A.astype(F64)) * sq_a.astype(F64)
                         - (F64(1.0 / 3) * A.astype(F64)) * B.astype(F64) + C.astype(F64))).astype(F32)
    cb_p = p * p * p
    d = q * q + cb_p
    k = A.shape[0]
    s = np.zeros((k, 4), F32)
    zero_d = _is_zero(d)
    triple = zero_d & _is_zero(q)
    double_root = zero_d & ~triple
    three = ~zero_d & (d < 0)
    one = ~zero_d & ~(d < 0)  # D > 0, or NaN: the source's final else
    # one single and one double solution
    u = _cube_root(-q, mask & double_root)
    s[:, 0] = np.where(double_root, F32(2) * u, s[:, 0])
    s[:, 1] = np.where(double_root, -u, s[:, 1])
    # casus irreducibilis: acos(float), cos(float) for s0, the double cos for s1, s2
    m3 = mask & three
    arg = np.where(three, -q / _sqrtf(np.where(three, -cb_p, F32(1))), F32(0))
    phi = (F64(1.0 / 3) * libm_masked("acosf", arg, m3).astype(F64)).astype(F32)
    t = F32(2) * _sqrtf(np.where(three, -p, F32(0)))
    s[:, 0] = np.where(three, t * libm_masked("cosf", phi, m3), s[:, 0])
    phi64 = phi.astype(F64)
    s[:, 1] = np.where(three, ((-t).astype(F64) * libm_masked("cos", phi64 + math.pi / 3, m3)).astype(F32), s[:, 1])
    s[:, 2] = np.where(three, ((-t).astype(F64) * libm_masked("cos", phi64 - math.pi / 3, m3)).astype(F32), s[:, 2])
    # one real solution
    m1 = mask & one
    sqrt_d = _sqrtf(d)  # NaN where D < 0: those lanes are not taken
    s0_one = _cube_root(sqrt_d - q, m1) + -_cube_root(sqrt_d + q, m1)
    s[:, 0] = np.where(one, s0_one, s[:, 0])
    s[:, 0] = np.where(triple, F32(0), s[:, 0])
    num = np.where(triple, 1, np.where(double_root, 2, np.where(three, 3, 1)))
    sub = (F64(1.0 / 3) * A.astype(F64)).astype(F32)
    for i in range(3):
        s[:, i] = np.where(i < num, s[:, i] - sub, s[:, i])
    return num, s


def _solve_quartic(c0, c1, c2, c3, c4, mask):
    """``solveQuartic`` (normal form x^4 + Ax^3 + Bx^2 + Cx + D, Ferrari): (num, s (k, 4))."""
    A, B, C, D = c3 / c4, c2 / c4, c1 / c4, c0 / c4
    a64, b64, c64, d64 = (v.astype(F64) for v in (A, B, C, D))
    sq_a = A * A
    sq64 = sq_a.astype(F64)
    p = (F64(-3.0 / 8) * sq64 + b64).astype(F32)
    q = ((F64(1.0 / 8) * sq64) * a64 - (F64(1.0 / 2) * a64) * b64 + c64).astype(F32)
    r = ((F64(-3.0 / 256) * sq64) * sq64 + (F64(1.0 / 16) * sq64) * b64 - (F64(1.0 / 4) * a64) * c64
         + d64).astype(F32)
    k = A.shape[0]
    zero_r = _is_zero(r)
    # no absolute term: y (y^3 + py + q) = 0
    one_f, zero_f = np.ones(k, F32), np.zeros(k, F32)
    num_a, s_a = _solve_cubic(q, p, zero_f, one_f, mask & zero_r)
    rows = np.arange(k)
    s_a[rows, np.minimum(num_a, 3)] = 0
    num_a = num_a + 1
    # the resolvent cubic, its one real solution z, two quadrics
    p64, q64, r64 = p.astype(F64), q.astype(F64), r.astype(F64)
    r0 = ((F64(1.0 / 2) * r64) * p64 - (F64(1.0 / 8) * q64) * q64).astype(F32)
    r2 = (F64(-1.0 / 2) * p64).astype(F32)
    _, s_z = _solve_cubic(r0, -r, r2, one_f, mask & ~zero_r)
    z = s_z[:, 0]
    u = z * z - r
    v = F32(2) * z - p
    no_roots = ~(_is_zero(u) | (u > 0)) | ~(_is_zero(v) | (v > 0))
    u = np.where(_is_zero(u), F32(0), _sqrtf(np.where(u > 0, u, F32(0))))
    v = np.where(_is_zero(v), F32(0), _sqrtf(np.where(v > 0, v, F32(0))))
    neg_q = q < 0
    n1, a1, b1 = _solve_quadric(z - u, np.where(neg_q, -v, v), one_f)
    n2, a2, b2 = _solve_quadric(z + u, np.where(neg_q, v, -v), one_f)
    s_b = np.zeros((k, 4), F32)
    s_b[:, 0] = a1
    s_b[:, 1] = b1
    # the second quadric's roots go to s[num]: at 0, 1 or 2 (num -1 would write s[-1]: dropped)
    for start in (0, 1, 2):
        at = n1 == start
        s_b[:, start] = np.where(at & (n2 >= 1), a2, s_b[:, start])
        s_b[:, start + 1] = np.where(at & (n2 >= 2), b2, s_b[:, start + 1])
    s_b[:, 0] = np.where((n1 == -1) & (n2 == 2), b2, s_b[:, 0])  # s[1 + -1]
    num_b = np.where(no_roots, 0, n1 + n2)
    num = np.where(zero_r, num_a, num_b)
    s = np.where(zero_r[:, None], s_a, s_b)
    sub = (F64(1.0 / 4) * a64).astype(F32)
    for i in range(4):
        s[:, i] = np.where(i < num, s[:, i] - sub, s[:, i])
    return num, s


def _poly_on_circle(a, u, v):
    """``a[0]*u*u + a[1]*v*v + a[2]*u*v + a[3]*u + a[4]*v + a[5]`` in float, left to right."""
    return (a[0] * u * u + a[1] * v * v + a[2] * u * v + a[3] * u + a[4] * v + a[5]).astype(F32)


@functools.cache
def _search_points() -> tuple[np.ndarray, np.ndarray]:
    """The 21 points ``computeMaximumOnCircle`` tries between 260 and 280 degrees: ``float inc =
    (1 / 9.0) / 20 * k``, ``float arg = M_PI * (26.0 / 18.0 + inc)`` (double, stored in a float),
    ``u = cosf(arg)``, ``v = sinf(arg)``."""
    inc = (F64((1 / 9.0) / 20) * np.arange(21, dtype=F64)).astype(F32)
    arg = (F64(math.pi) * (F64(26.0 / 18.0) + inc.astype(F64))).astype(F32)
    return libm_call("cosf", arg), libm_call("sinf", arg)


def _maximum_on_circle(a, lx, ly):
    """``computeMaximumOnCircle`` for rim texels: (stat (k,) bool, where it returned 1, lx, ly)."""
    a0, a1, a2, a3, a4 = a[:5]
    db0 = a2 - a3
    db1 = F32(4) * a1 - F32(2) * a4 - F32(4) * a0
    db2 = F32(-6) * a2
    db3 = F32(-4) * a1 - F32(2) * a4 + F32(4) * a0
    db4 = a2 + a3
    constant = ((np.abs(db0) < _ZEROTOL) & (np.abs(db1) < _ZEROTOL) & (np.abs(db2) < _ZEROTOL)
                & (np.abs(db3) < _ZEROTOL))
    k = a0.shape[0]
    quartic = ~constant & (db0 != 0)
    cubic = ~constant & ~quartic & (db1 != 0)  # else the quadric, whose result np.where takes last
    ones = np.ones(k, F32)
    with np.errstate(all="ignore"):
        n4, s4 = _solve_quartic(db4, db3, db2, db1, np.where(quartic, db0, ones), quartic)
        n3, s3 = _solve_cubic(db4, db3, db2, np.where(cubic, db1, ones), cubic)
        n2, q0, q1 = _solve_quadric(db4, db3, db2)
        s2 = np.zeros((k, 4), F32)
        s2[:, 0], s2[:, 1] = q0, q1
        nroots = np.where(quartic, n4, np.where(cubic, n3, n2))
        zeros = np.where(quartic[:, None], s4, np.where(cubic[:, None], s3, s2))
        # the best root: index 0 for one root, else the first largest value (NaN never wins)
        index = np.zeros(k, np.int64)
        best = None
        for i in range(4):
            zi = zeros[:, i]
            zz = zi * zi
            val = _poly_on_circle(a, F32(2) * zi / (F32(1) + zz), (F32(1) - zz) / (F32(1) + zz))
            if best is None:
                best = val
                continue
            take = (nroots > 1) & (i < nroots) & (val > best)
            index = np.where(take, i, index)
            best = np.where(take, val, best)
        zi = zeros[np.arange(k), index]
        zz = zi * zi
        u = F32(2) * zi / (F32(1) + zz)
        v = (F32(1) - zz) / (F32(1) + zz)
        # the 260..280 degree search (the point (0, -1) is only a limit of the parametrisation)
        su, sv = _search_points()
        maxval = np.full(k, F32(-1000))
        maxu = np.full(k, F32(-1))
        maxv = np.full(k, F32(-1))
        for j in range(su.size):
            pv = _poly_on_circle(a, su[j], sv[j])
            better = maxval < pv
            maxval, maxu, maxv = np.where(better, pv, maxval), np.where(better, su[j], maxu), np.where(better, sv[j], maxv)
        val1 = _poly_on_circle(a, u, v)
        search = maxval > val1
        found = nroots > 0
        out_x = np.where(search, maxu, u)
        out_y = np.where(search, maxv, v)
    stat = constant | found
    out_x = np.where(constant, F32(0), np.where(found, out_x, lx)).astype(F32)
    out_y = np.where(constant, F32(1), np.where(found, out_y, ly)).astype(F32)
    return stat, out_x, out_y, search & found & ~constant


#: `rtiviewer_normals` paths, by code.
NORMAL_PATHS = ("interior", "rim", "rim: solver failed", "rim: 260..280 degree search", "flat")


def _normalize(x, y, z):
    n = _sqrtf(x * x + y * y + z * z)
    pos = n > F32(0)
    with np.errstate(all="ignore"):
        return tuple(np.where(pos, c / n, c).astype(F32) for c in (x, y, z))


def _calculate_normal(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``calculateNormal`` on int coefficients c (k, 6): float32 (k, 3) and path codes (k,)."""
    with np.errstate(all="ignore"):
        a = [(c[:, i].astype(F64) / F64(256.0)).astype(F32) for i in range(6)]  # coeff[k]/256.0 in double
        a0, a1, a2, a3, a4, _ = a
        a64 = [v.astype(F64) for v in a]
        det1 = F32(4) * a1 * a0 - a2 * a2
        degenerate = np.abs(det1) < _ZEROTOL
        axis = ~degenerate & (np.abs(a2) < _ZEROTOL)
        den = (F64(4.0) * a64[0]) * a64[1] - (a2 * a2).astype(F64)
        lx_gen = (((a2 * a4).astype(F64) - (F64(2.0) * a64[1]) * a64[3]) / den).astype(F32)
        ly_gen = (((a2 * a3).astype(F64) - (F64(2.0) * a64[0]) * a64[4]) / den).astype(F32)
        lx_axis = ((-a64[3]) / (F64(2.0) * a64[0])).astype(F32)
        ly_axis = ((-a64[4]) / (F64(2.0) * a64[1])).astype(F32)
        lx = np.where(degenerate, F32(0), np.where(axis, lx_axis, lx_gen)).astype(F32)
        ly = np.where(degenerate, F32(0), np.where(axis, ly_axis, ly_gen)).astype(F32)
        flat = ((np.abs(a0) < _ZEROTOL) & (np.abs(a1) < _ZEROTOL) & (np.abs(a2) < _ZEROTOL)
                & (np.abs(a3) < _ZEROTOL) & (np.abs(a4) < _ZEROTOL))
        length2d = lx * lx + ly * ly
        maxfound = ((F32(4) * a0 * a1 - a2 * a2) > _ZEROTOL) & (a0 < -_ZEROTOL)
        rim = ~flat & ((length2d > F32(1) - _ZEROTOL) | ~maxfound)
    path = np.where(flat, 4, 0).astype(np.uint8)
    if rim.any():
        stat, rx, ry, searched = _maximum_on_circle([v[rim] for v in a], lx[rim], ly[rim])
        with np.errstate(all="ignore"):
            root = _sqrtf(length2d[rim])
            scale = ~stat & (root > _ZEROTOL)
            rx = np.where(scale, rx / root, rx).astype(F32)
            ry = np.where(scale, ry / root, ry).astype(F32)
        lx[rim], ly[rim] = rx, ry
        path[rim] = np.where(~stat, 2, np.where(searched, 3, 1))
    with np.errstate(all="ignore"):
        disc = ((F64(1.0) - (lx * lx).astype(F64)) - (ly * ly).astype(F64)).astype(F32)
        lz = np.where(disc < 0, F32(0), _sqrtf(np.where(disc < 0, F32(0), disc)))
    lx = np.where(flat, F32(0), lx)
    ly = np.where(flat, F32(0), ly)
    lz = np.where(flat, F32(1), lz).astype(F32)
    return np.stack(_normalize(lx, ly, lz), axis=1), path


_CHUNK = 1 << 16


def rtiviewer_normals(p: Ptm, progress=None) -> tuple[np.ndarray, np.ndarray]:
    """RTIViewer's per-texel normals: float32 (H, W, 3) and path codes (H, W) into `NORMAL_PATHS`.

    LRGB: ``calculateNormal`` of the int coefficients. RGB: the red, green and blue channels'
    normals summed (float32, in that order), ``/= 3``, normalised; the path is the red channel's."""
    a = rtiviewer_coefficients(p)
    h, w = p.height, p.width
    channels = [a.reshape(-1, 6)] if p.kind == "LRGB" else [a[:, :, c].reshape(-1, 6) for c in range(3)]
    n = h * w
    out = np.empty((n, 3), F32)
    path = np.empty(n, np.uint8)
    for s in range(0, n, _CHUNK):
        e = min(n, s + _CHUNK)
        total = None
        for ci, ch in enumerate(channels):
            nrm, pth = _calculate_normal(ch[s:e])
            if ci == 0:
                path[s:e] = pth
                total = nrm
            else:
                total = (total + nrm).astype(F32)
        if len(channels) == 3:
            with np.errstate(all="ignore"):
                total = (total / F32(3)).astype(F32)
            total = np.stack(_normalize(total[:, 0], total[:, 1], total[:, 2]), axis=1)
        out[s:e] = total
        if progress:
            progress("normals", e, n)
    return out.reshape(h, w, 3), path.reshape(h, w)


def rtiviewer_normal_map(normals: np.ndarray) -> np.ndarray:
    """normalsrendering.cpp: ``toColor(n) = tobyte(((n + 1.0f) / 2.0f) * 255.0f)`` per component."""
    n = np.asarray(normals, F32)
    return _tobyte((n + F32(1)) / F32(2) * F32(255))


def rtiviewer_gain_slider(value: int) -> float:
    """DiffuseGain::setGain: ``minGain + value * (maxGain - minGain) / 100`` in float32 (value 0..100)."""
    return float(F32(1) + F32(value) * (F32(10) - F32(1)) / F32(100))


def rtiviewer_slider_fraction(value: int) -> float:
    """SpecularEnhancement::setKd / setKs: ``0.0f + value * (1.0f - 0.0f) / 100`` in float32."""
    return float(F32(0) + F32(value) * (F32(1) - F32(0)) / F32(100))


def rtiviewer_specular_parameters(kd: float, ks: float, n: float) -> tuple[float, float, int]:
    """kd, ks (fractions) and the exponent as RTIViewer's sliders can set them: kd and ks on 1% steps
    (each then ``v / 100`` in float32, `rtiviewer_slider_fraction`), n an integer 1..150; anything else
    is refused naming the slider (``field`` specular)."""
    steps = []
    for name, v in (("KD", kd), ("KS", ks)):
        step = round(v * 100) if math.isfinite(v) else -1
        if not (0 <= step <= 100 and abs(v * 100 - step) <= 1e-9):
            raise PtmError(f"RTIViewer's {name} slider moves in steps of 1% over 0..100%: {v * 100:g}% is not one",
                           field="specular")
        steps.append(step)
    lo, hi = RTIVIEWER_SPECULAR["exp_min"], RTIVIEWER_SPECULAR["exp_max"]
    if not (math.isfinite(n) and n == int(n) and lo <= n <= hi):
        raise PtmError(f"RTIViewer's highlight size N is an integer {lo}..{hi}, got {n:g}", field="specular")
    return rtiviewer_slider_fraction(steps[0]), rtiviewer_slider_fraction(steps[1]), int(n)


def _check_range(name: str, x: float, lo: float, hi: float, field: str) -> F32:
    v = F32(x)
    if not (math.isfinite(x) and lo <= float(v) <= hi):
        raise PtmError(f"RTIViewer's {name} lies in {lo:g}..{hi:g}, got {x:.9g}", field=field)
    return v


def _shl1(a: np.ndarray) -> np.ndarray:
    """``a << 1`` of a C++ int as x86-64 GCC computes it: doubled modulo 2^32, as int32 (undefined for a
    negative a before C++20; |a| >= 2^30 wraps)."""
    return ((2 * a.astype(np.int64) + (1 << 31)) % (1 << 32)) - (1 << 31)


def _apply_model(a: np.ndarray, nu, nv, lu, lv, g: F32) -> np.ndarray:
    """diffusegain.cpp ``applyModel(a, nu, nv, lu, lv)``: int a (..., 6), float32 everything."""
    ai = [a[..., i] for i in range(6)]
    af = [x.astype(F32) for x in ai]
    a0, a1, a2 = g * af[0], g * af[1], g * af[2]
    one_g = F32(1) - g
    a3t = _shl1(ai[0]).astype(F32) * nu + af[2] * nv  # (a[0]<<1)*nu: the int doubled, then float
    a3 = one_g * a3t + af[3]
    a4t = _shl1(ai[1]).astype(F32) * nv + af[2] * nu
    a4 = one_g * a4t + af[4]
    a5 = (one_g * (af[0] * nu * nu + af[1] * nv * nv + af[2] * nu * nv) + (af[3] - a3) * nu
          + (af[4] - a4) * nv + af[5])
    return (a0 * lu * lu + a1 * lv * lv + a2 * lu * lv + a3 * lu + a4 * lv + a5).astype(F32)


def rtiviewer_diffuse_gain(p: Ptm, lu, lv, gain: float = RTIVIEWER_GAIN["default"], normals=None) -> np.ndarray:
    """RTIViewer's diffuse gain, uint8 (H, W, 3): LRGB ``tobyte(rgb * (applyModel / 256.0f))``, RGB
    ``tobyte(applyModel)`` per channel, about `rtiviewer_normals` (pass them to reuse them)."""
    g = _check_range("diffuse gain", gain, RTIVIEWER_GAIN["min"], RTIVIEWER_GAIN["max"], "diffuse_gain")
    a = rtiviewer_coefficients(p)
    x, y, _ = rtiviewer_light_xyz(lu, lv)
    nrm = rtiviewer_normals(p)[0] if normals is None else normals
    nu, nv = nrm[..., 0], nrm[..., 1]
    with np.errstate(all="ignore"):
        if p.kind == "LRGB":
            lum = _apply_model(a, nu, nv, x, y, g) / F32(256)
            return _tobyte(p.rgb.astype(F32) * lum[..., None])
        return _tobyte(_apply_model(a, nu[..., None], nv[..., None], x, y, g))


def _power(x: np.ndarray, n: int, pow_mode: str) -> np.ndarray:
    if pow_mode == "double":  # C++11: pow(double(x), double(n)), stored in a float
        return libm_call("pow", x.astype(F64), float(n)).astype(F32)
    y = x if n % 2 else np.ones_like(x)  # libgcc __powisf2, in float
    m = n
    while m > 1:
        m >>= 1
        x = x * x
        if m % 2:
            y = y * x
    return y.astype(F32)


def rtiviewer_specular(p: Ptm, lu, lv, kd: float = RTIVIEWER_SPECULAR["kd"], ks: float = RTIVIEWER_SPECULAR["ks"],
                       exp: int = RTIVIEWER_SPECULAR["exp"], pow_mode: str = "double", normals=None) -> np.ndarray:
    """RTIViewer's specular enhancement, uint8 (H, W, 3).

    H = normalize(((0, 0, 1) + light) / 2), ``nDotH = pow(clamp(H . N, 0, 1), exp)``; LRGB
    ``tobyte((rgb kd + 255 ks nDotH) L / 255)`` (the highlight modulated by the luminance), RGB
    ``tobyte(c kd + (r + g + b) / 3 ks 2 nDotH)``. kd, ks float32 in 0..1, exp an int 1..150."""
    if pow_mode not in POW_MODES:
        raise PtmError(f"unknown pow mode {pow_mode!r}; choose one of {', '.join(POW_MODES)}", field="pow_mode")
    kd32 = _check_range("kd", kd, 0.0, 1.0, "specular")
    ks32 = _check_range("ks", ks, 0.0, 1.0, "specular")
    if not (isinstance(exp, (int, np.integer)) and RTIVIEWER_SPECULAR["exp_min"] <= exp <= RTIVIEWER_SPECULAR["exp_max"]):
        raise PtmError(f"RTIViewer's highlight size (the exponent) is an integer in 1..150, got {exp}", field="specular")
    a = rtiviewer_coefficients(p)
    x, y, z = rtiviewer_light_xyz(lu, lv)
    nrm = rtiviewer_normals(p)[0] if normals is None else normals
    with np.errstate(all="ignore"):
        hx, hy, hz = F32(0) + x, F32(0) + y, F32(1) + z
        hx, hy, hz = hx / F32(2), hy / F32(2), hz / F32(2)
        hx, hy, hz = _normalize(np.asarray(hx, F32), np.asarray(hy, F32), np.asarray(hz, F32))
        ndoth = (hx * nrm[..., 0] + hy * nrm[..., 1] + hz * nrm[..., 2]).astype(F32)
        ndoth = np.where(ndoth < 0, F32(0), np.where(ndoth > 1, F32(1), ndoth)).astype(F32)
        ndoth = _power(ndoth, int(exp), pow_mode)
        if p.kind == "LRGB":
            lum = _eval_poly(a, x, y) / F32(255)
            ndoth = ndoth * (ks32 * F32(255))
            return _tobyte((p.rgb.astype(F32) * kd32 + ndoth[..., None]) * lum[..., None])
        r = _eval_poly(a, x, y)  # (H, W, 3): each channel's evalPoly
        temp = (r[..., 0] + r[..., 1] + r[..., 2]) / F32(3)
        lum = temp * ks32 * F32(2) * ndoth
        return _tobyte(r * kd32 + lum[..., None])
