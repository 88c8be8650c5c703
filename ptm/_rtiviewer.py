"""RTIViewer's default PTM rendering, byte for byte.

Read from RTIViewer 1.1's source (github.com/bakulf/RTIViewer, rtiviewer/src:
ptm.h, ptm.cpp ``loadData``, ptmCoeffVectorized.h ``LightMemoized`` and
``PTMCoefficient::evalPoly``, defaultrendering.h ``applyPtmLRGB`` /
``applyPtmRGB``, util.h ``tobyte``, lightControl.h ``calcLightVector``).
Every step is float32 as there (``float scale[6]``, ``int bias[6]``, int
coefficients, float light), one IEEE operation at a time, in the source's
order; numpy's float32 operations are those IEEE operations. The build
assumed is x86-64 (SSE float32, no x87 extended precision, no FMA
contraction), round to nearest even.

Not modelled: the light control's integer mouse position (ptmsim is given a
direction, not a pixel), mip-map levels other than 0 (full resolution), and
RTIViewer's other rendering modes.
"""

from __future__ import annotations

import numpy as np

from ._container import Ptm
from ._errors import PtmError

__all__ = ["rtiviewer_light", "rtiviewer_light_xyz", "rtiviewer_coefficients", "rtiviewer_relight"]

F32 = np.float32
#: static_cast<int> of a float outside int32 is undefined behaviour in C++: refused instead.
_INT32_LIMIT = F32(2.0**31)


def rtiviewer_light(lu, lv) -> tuple[np.ndarray, np.ndarray]:
    """The light (x, y) RTIViewer's renderer receives for direction (lu, lv) (`rtiviewer_light_xyz`)."""
    x, y, _ = rtiviewer_light_xyz(lu, lv)
    return x, y


def rtiviewer_light_xyz(lu, lv) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The light vector (x, y, z) RTIViewer's renderer receives for direction (lu, lv).

    ``calcLightVector``: the projected distance is clamped to 1, z is
    ``sqrt(1 - x^2 - y^2)`` (0 when that is not positive), and the vector
    (x, y, z) is normalised (vcg ``Point3f::Normalize``: divide by the norm
    when it is positive). All float32."""
    x = np.asarray(lu, dtype=F32)
    y = np.asarray(lv, dtype=F32)
    with np.errstate(invalid="ignore", divide="ignore"):
        d = np.sqrt(x * x + y * y)
        outside = d > F32(1)
        x = np.where(outside, x / d, x)
        y = np.where(outside, y / d, y)
        inner = F32(1) - x * x - y * y
        z = np.where(inner > F32(0), np.sqrt(np.maximum(inner, F32(0))), F32(0))
        norm = np.sqrt(x * x + y * y + z * z)
        positive = norm > F32(0)
        x = np.where(positive, x / norm, x)
        y = np.where(positive, y / norm, y)
        z = np.where(positive, z / norm, z)
    return x.astype(F32), y.astype(F32), z.astype(F32)


def rtiviewer_coefficients(p: Ptm) -> np.ndarray:
    """``static_cast<int>((c - bias[i]) * scale[i])`` with ``scale`` a float32:
    the int difference converted to float, the product rounded to float32,
    then truncated toward zero. int64 array, the shape of ``p.coeffs``."""
    with np.errstate(over="ignore", invalid="ignore"):
        scale = np.asarray(p.scale, dtype=np.float64).astype(F32)
        diff = p.coeffs.astype(np.int64) - np.asarray(p.bias, dtype=np.int64)
        if not np.all(np.abs(diff) < 2**31):
            raise PtmError("c - bias leaves int32, where RTIViewer's int arithmetic overflows; the rtiviewer "
                           "profile cannot model this file", field="bias")
        product = diff.astype(F32) * scale
    if not np.all(np.abs(product) < _INT32_LIMIT):
        raise PtmError("a coefficient (c - bias) * scale reaches 2^31 in float32, where RTIViewer's "
                       "conversion to int is undefined; the rtiviewer profile cannot model this file",
                       field="scale")
    return np.trunc(product).astype(np.int64)


def _eval_poly(a: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``PTMCoefficient::evalPoly``: ``r = a5; r += a_i * m_i`` for i = 0..4, with
    ``LightMemoized`` m = (x*x, y*y, x*y, x, y) in float32."""
    m = (x * x, y * y, x * y, x, y)
    if a.ndim == 4 and x.ndim == 2:
        m = tuple(t[:, :, None] for t in m)
    af = a.astype(F32)  # int -> float, as C++ converts each a_i before the multiply
    r = af[..., 5]
    for i in range(5):
        r = r + af[..., i] * m[i]
    return r


def _tobyte(v: np.ndarray) -> np.ndarray:
    """util.h ``tobyte``: below 0 -> 0, above 255 -> 255, else truncated; NaN (the operations' normals
    can give one) -> 0: ``static_cast<unsigned char>`` of NaN is undefined in C++, and x86-64 GCC's
    cvttss2si gives 0x80000000, whose low byte is 0."""
    with np.errstate(invalid="ignore"):
        out = np.where(v < 0, F32(0), np.where(v > 255, F32(255), np.trunc(v)))
    return np.nan_to_num(out, nan=0.0).astype(np.uint8)


def rtiviewer_relight(p: Ptm, lu, lv) -> tuple[np.ndarray, np.ndarray]:
    """(image uint8 (H, W, 3), evalPoly's float32 value as float64)."""
    a = rtiviewer_coefficients(p)
    x, y = rtiviewer_light(lu, lv)
    r = _eval_poly(a, x, y)
    if p.kind == "LRGB":
        lum = r / F32(255)                     # evalPoly(lVec) / 255.0f
        image = _tobyte(p.rgb.astype(F32) * lum[..., None])  # tobyte(rgb * lum)
    else:
        image = _tobyte(r)
    return image, r.astype(np.float64)
