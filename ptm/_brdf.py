"""Complex shading as PTMs (the seed: "PTM models more complex reflectance effects: anisotropic,
Fresnel, off-specular; approximate Fresnel reflectance for copper using the measured properties
n = 0.617, k = 2.630"): analytic BRDFs shaded per normal over the bump-map table's dense hemisphere of
lights and fitted there, as bump maps are (docs/bumpmaps.md, "BRDFs as PTMs").

Shading of a texel with unit normal N under a unit light L, viewed from V = (0, 0, 1), in grey levels:
``I = 255 (kd max(N.L, 0) + ks max(N.L, 0) f_s(L, V))`` where f_s is the model's specular BRDF, 0
where N.L <= 0 or N.V <= 0. Models (no PyPI library keeps these for numpy; the formulas are the
papers'):

- ``cook-torrance`` (Cook and Torrance, "A Reflectance Model for Computer Graphics", ACM TOG 1(1),
  1982): ``f_s = F D G / (pi (N.L) (N.V))``, Beckmann's D with roughness m,
  ``D = exp(-tan^2 a / m^2) / (m^2 cos^4 a)`` (a the angle between N and H; the paper's form, without
  the 1/pi that makes it a distribution), the paper's masking ``G = min(1, 2 (N.H)(N.V) / (V.H),
  2 (N.H)(N.L) / (V.H))`` and the unpolarised Fresnel reflectance of a conductor of complex index
  n + ik at the angle between V and H (the exact form: e.g. Born and Wolf, as in the paper's
  appendix). The seed's copper: n = 0.617, k = 2.630, F at normal incidence 0.741.
- ``ward`` (Ward, "Measuring and Modeling Anisotropic Reflection", SIGGRAPH 1992): ``f_s =
  exp(-((H.X / ax)^2 + (H.Y / ay)^2) / (H.N)^2) / (4 pi ax ay sqrt((N.L)(N.V)))``, X the image's
  x axis made tangent to N (``normalize(x - (x.N) N)``), Y = N x X.
- ``lafortune`` (Lafortune, Foo, Torrance and Greenberg, "Non-linear Approximation of Reflectance
  Functions", SIGGRAPH 1997): one generalised cosine lobe ``f_s = max(0, Cx Lx Vx + Cy Ly Vy +
  Cz Lz Vz)^n`` in the normal's frame (X, Y as for Ward); Cx = Cy = -1, Cz = 1 is Phong's mirror
  lobe, and Cz below |Cx| moves the peak toward grazing: the off-specular lobe (default Cz = 0.6).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from ._container import Ptm
from ._errors import PtmError
from ._fit import FloatPtm, LightSolver, quantise
from ._fixed_order import dot3, matmul, unit3

__all__ = ["BRDF_MODELS", "Brdf", "brdf_shade", "brdf_table", "brdf_ptm", "brdf_fit_error", "brdf_compare",
           "conductor_fresnel"]

BRDF_MODELS = ("cook-torrance", "ward", "lafortune")
_VIEW = np.array([0.0, 0.0, 1.0])


@dataclasses.dataclass(frozen=True)
class Brdf:
    """A model and its parameters (hashable: the table is cached per Brdf). ``kd``, ``ks`` the diffuse and
    specular weights; ``roughness`` Beckmann's m (cook-torrance); ``n``, ``k`` the complex index
    (cook-torrance); ``ax``, ``ay`` Ward's widths; ``cz``, ``exponent`` the Lafortune lobe's Cz and n."""

    model: str = "cook-torrance"
    kd: float = 0.3
    ks: float = 0.7
    roughness: float = 0.3
    n: float = 0.617
    k: float = 2.630
    ax: float = 0.15
    ay: float = 0.45
    cz: float = 0.6
    exponent: float = 12.0

    def __post_init__(self) -> None:
        if self.model not in BRDF_MODELS:
            raise PtmError(f"unknown BRDF model {self.model!r}; choose one of {', '.join(BRDF_MODELS)}", field="model")
        checks = [("kd", self.kd, 0.0, 10.0), ("ks", self.ks, 0.0, 100.0), ("roughness", self.roughness, 0.01, 2.0),
                  ("n", self.n, 0.01, 100.0), ("k", self.k, 0.0, 100.0), ("ax", self.ax, 0.01, 2.0),
                  ("ay", self.ay, 0.01, 2.0), ("cz", self.cz, -2.0, 2.0), ("exponent", self.exponent, 0.1, 1000.0)]
        for name, v, lo, hi in checks:
            if not (math.isfinite(v) and lo <= v <= hi):
                raise PtmError(f"{name} = {v:g} is outside {lo:g}..{hi:g}", field=name)

    def describe(self) -> str:
        if self.model == "cook-torrance":
            return f"Cook-Torrance (m {self.roughness:g}, n {self.n:g} + {self.k:g}i, kd {self.kd:g}, ks {self.ks:g})"
        if self.model == "ward":
            return f"Ward anisotropic (ax {self.ax:g}, ay {self.ay:g}, kd {self.kd:g}, ks {self.ks:g})"
        return f"Lafortune lobe (Cz {self.cz:g}, n {self.exponent:g}, kd {self.kd:g}, ks {self.ks:g})"


def conductor_fresnel(cos_theta: np.ndarray, n: float, k: float) -> np.ndarray:
    """Unpolarised Fresnel reflectance of a conductor n + ik at incidence cos_theta (0..1), exact:
    a^2, b^2 from n^2 - k^2 - sin^2, then Rs and Rp = Rs (a^2 + b^2 - 2a s t + s^2 t^2) / (... + ...)."""
    c = np.clip(np.asarray(cos_theta, np.float64), 1e-12, 1.0)
    s2 = 1.0 - c * c
    t0 = n * n - k * k - s2
    root = np.sqrt(t0 * t0 + 4.0 * n * n * k * k)
    a2 = 0.5 * (root + t0)
    a = np.sqrt(np.maximum(a2, 0.0))
    b2 = 0.5 * (root - t0)
    rs = (a2 + b2 - 2.0 * a * c + c * c) / (a2 + b2 + 2.0 * a * c + c * c)
    st = s2 / c  # sin theta tan theta
    rp = rs * (a2 + b2 - 2.0 * a * st + st * st) / (a2 + b2 + 2.0 * a * st + st * st)
    return 0.5 * (rs + rp)


def _frame(nrm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tangent X (the image's x made orthogonal to N; y where N is along x) and Y = N x X, per normal."""
    x = np.broadcast_to(np.array([1.0, 0.0, 0.0]), nrm.shape).copy()
    along = np.abs(nrm[..., 0]) > 0.999
    x[along] = (0.0, 1.0, 0.0)
    t = x - (x * nrm).sum(-1, keepdims=True) * nrm
    t /= np.linalg.norm(t, axis=-1, keepdims=True)
    return t, np.cross(nrm, t)


def brdf_shade(b: Brdf, nrm: np.ndarray, light: np.ndarray) -> np.ndarray:
    """Grey levels (...) of normals ``nrm`` (..., 3) under unit ``light`` (3,), seen from (0, 0, 1)."""
    light = np.asarray(light, np.float64)
    ndotl = dot3(nrm, light)  # every product with a vector in a fixed order (ptm._fixed_order.dot3), not BLAS's
    ndotv = nrm[..., 2]
    lit = (ndotl > 0) & (ndotv > 0)
    nl, nv = np.where(lit, ndotl, 1.0), np.where(lit, ndotv, 1.0)
    half = unit3(light + _VIEW)
    nh = np.clip(dot3(nrm, half), 1e-12, 1.0)
    if b.model == "cook-torrance":
        vh = float(np.clip(dot3(half, _VIEW), 1e-12, 1.0))
        m2 = b.roughness ** 2
        tan2 = (1.0 - nh * nh) / (nh * nh)
        d = np.exp(-tan2 / m2) / (m2 * nh ** 4)
        g = np.minimum(1.0, np.minimum(2 * nh * nv / vh, 2 * nh * nl / vh))
        f = conductor_fresnel(np.array(vh), b.n, b.k)
        spec = f * d * g / (math.pi * nl * nv)
    elif b.model == "ward":
        tx, ty = _frame(nrm)
        hx, hy = dot3(tx, half), dot3(ty, half)
        spec = np.exp(-((hx / b.ax) ** 2 + (hy / b.ay) ** 2) / (nh * nh)) / (4 * math.pi * b.ax * b.ay * np.sqrt(nl * nv))
    else:
        tx, ty = _frame(nrm)
        lx, ly, lz = dot3(tx, light), dot3(ty, light), ndotl
        vx, vy, vz = tx[..., 2], ty[..., 2], ndotv  # V = (0, 0, 1) in the frame
        spec = np.maximum(0.0, -lx * vx - ly * vy + b.cz * lz * vz) ** b.exponent
    return np.where(lit, 255.0 * (b.kd * nl + b.ks * nl * spec), 0.0)


def _entries(b: Brdf, xb: np.ndarray, yb: np.ndarray) -> np.ndarray:
    """The table's entries (k, 6) for normal-map bytes (x, y): the least-squares biquadratic of
    `brdf_shade` over the bump table's lights of the normal they encode (z from x and y)."""
    from ._bump import bump_lights, table_normals

    lights = bump_lights()
    solver = LightSolver(lights[:, 0], lights[:, 1])
    nrm = table_normals(xb, yb)
    shades = np.stack([brdf_shade(b, nrm, l) for l in lights])  # (lights, k)
    return matmul(solver.pinv, shades).T


@functools.lru_cache(maxsize=4)
def brdf_table(b: Brdf) -> np.ndarray:
    """Float coefficients (256, 256, 6) indexed by the normal map's x and y bytes (as `bump_table`)."""
    byte = np.arange(256, dtype=np.float64)
    xb, yb = np.meshgrid(byte, byte, indexing="ij")
    return _entries(b, xb.reshape(-1), yb.reshape(-1)).reshape(256, 256, 6)


def brdf_ptm(normal_bytes: np.ndarray, b: Brdf) -> Ptm:
    """An LRGB PTM (white colour) whose luminance per texel is its normal's table entry (the entries the
    map uses, or the whole `brdf_table` when it uses more than a quarter of them: the same values)."""
    if normal_bytes.ndim != 3 or normal_bytes.shape[2] < 3 or normal_bytes.dtype != np.uint8:
        raise PtmError(f"a normal map is an 8-bit RGB image, got {normal_bytes.dtype} {normal_bytes.shape}",
                       field="normal map")
    key = normal_bytes[..., 0].astype(np.int64) * 256 + normal_bytes[..., 1]
    used, inverse = np.unique(key.reshape(-1), return_inverse=True)
    if used.size > 16384:
        coeffs = brdf_table(b)[normal_bytes[..., 0], normal_bytes[..., 1]]
    else:
        coeffs = _entries(b, (used // 256).astype(np.float64), (used % 256).astype(np.float64))[inverse]
        coeffs = coeffs.reshape(normal_bytes.shape[:2] + (6,))
    h, w = normal_bytes.shape[:2]
    return quantise(FloatPtm(coeffs, np.full((h, w, 3), 255.0)))


def brdf_fit_error(p: Ptm, normal_bytes: np.ndarray, b: Brdf) -> dict:
    """How far ``p`` (from `brdf_ptm`) relights from the model's direct shading of its normal map, in grey
    levels of the unrounded luminance, over the bump table's lights: mean and max, and over the lights
    30 degrees and higher (as `bump_fit_error`)."""
    from ._bump import shading_fit_error

    return shading_fit_error(p, normal_bytes, lambda n, l: brdf_shade(b, n, l))


def brdf_compare(p: Ptm, normal_bytes: np.ndarray, b: Brdf, lu: float, lv: float) -> np.ndarray:
    """A grey picture (2H, 2W, 3) uint8: ``p`` relit at (lu, lv) (left) beside the model's direct shading
    (right), four times their difference below the PTM (the unrounded luminance, rounded half up)."""
    from ._bump import normals_from_bytes
    from ._relight import relight

    if lu * lu + lv * lv > 1.0:
        raise PtmError(f"the light ({lu:g}, {lv:g}) lies outside the unit disk: the shading has no light there",
                       field="light")
    light = np.array([lu, lv, math.sqrt(max(0.0, 1.0 - lu * lu - lv * lv))])
    relit = relight(p, (lu, lv)).luminance
    direct = brdf_shade(b, normals_from_bytes(normal_bytes), light)
    to_u8 = lambda x: np.clip(np.floor(x + 0.5), 0, 255).astype(np.uint8)
    top = np.concatenate([to_u8(relit), to_u8(direct)], axis=1)
    diff = to_u8(4 * np.abs(relit - direct))
    grey = np.concatenate([top, np.concatenate([diff, np.zeros_like(diff)], axis=1)], axis=0)
    return np.repeat(grey[..., None], 3, axis=2)

