"""The float64 reference relighting, and the viewers' compatibility profiles.

``canonical`` is the truth every fixed-point datapath is measured against.
``rtiviewer`` and ``jpview`` reproduce what those viewers compute, so a user
comparing ptmsim against them can tell the arithmetic apart from a bug.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ._container import Ptm
from ._errors import PtmError
from ._fit import light_terms
from ._jpview import jpview_relight
from ._rtiviewer import rtiviewer_relight

__all__ = ["PROFILES", "Relighting", "relight", "parse_light", "evaluate_polynomial"]

PROFILES = ("canonical", "rtiviewer", "jpview")


@dataclasses.dataclass(frozen=True, eq=False)
class Relighting:
    """``image`` uint8 (H, W, 3); ``luminance`` the unclamped L before the
    colour stage: (H, W) for LRGB, (H, W, 3) per channel for RGB PTMs (float64
    for canonical, rtiviewer's float32 L as float64, the integer L as float64 for jpview)."""

    image: np.ndarray
    luminance: np.ndarray


#: The largest |lu| or |lv| any engine accepts. The seed extrapolates outside the unit disk on purpose,
#: to a few units; a thousand keeps every float64 term (lu^2 up to 1e6) and every fixed-point wire
#: meaningful, where 1e154 squared overflows to inf.
MAX_LIGHT = 1000.0


def parse_light(ptm: Ptm, light) -> tuple[np.ndarray | float, np.ndarray | float, bool]:
    """Validate ``light``: ``(lu, lv)`` numbers, or a pair of (H, W) arrays.

    Returns (lu, lv, per_texel). Any finite value with |lu|, |lv| <= `MAX_LIGHT`
    is accepted: the seed evaluates outside the unit disk on purpose.
    """
    try:
        lu, lv = light
    except (TypeError, ValueError):
        raise PtmError("light must be a pair (lu, lv)", field="light") from None
    try:
        lu = np.asarray(lu, dtype=np.float64)
        lv = np.asarray(lv, dtype=np.float64)
    except (TypeError, ValueError):
        raise PtmError(f"lu and lv must be numbers or arrays of numbers, got {lu!r}, {lv!r}", field="light") from None
    if lu.ndim == 0 and lv.ndim == 0:
        per_texel = False
    elif lu.shape == lv.shape == (ptm.height, ptm.width):
        per_texel = True
    else:
        raise PtmError(f"lu and lv must both be numbers or both ({ptm.height}, {ptm.width}) arrays, "
                       f"got shapes {lu.shape} and {lv.shape}", field="light")
    # Four reductions and no temporaries (light maps are frame-sized): a NaN anywhere makes the
    # minimum and maximum NaN, an infinity makes one of them infinite.
    ends = [float(lu.min()), float(lu.max()), float(lv.min()), float(lv.max())]
    if not all(np.isfinite(ends)):
        raise PtmError("lu and lv must be finite", field="light")
    worst = max(abs(x) for x in ends)
    if worst > MAX_LIGHT:
        raise PtmError(f"|lu| and |lv| must be at most {MAX_LIGHT:g} (the seed extrapolates to a few units; "
                       f"beyond this the float64 terms lose meaning), got {worst:g}", field="light")
    if per_texel:
        return lu, lv, True
    return float(lu), float(lv), False


def evaluate_polynomial(coeffs: np.ndarray, lu, lv) -> np.ndarray:
    """``sum_i coeffs[..., i] * m_i(lu, lv)`` in float64; lu, lv scalars or (H, W).

    ``coeffs`` is (H, W, 6) or (H, W, 3, 6).
    """
    m = light_terms(lu, lv)  # (6,) or (H, W, 6)
    if coeffs.ndim == 4 and m.ndim == 3:
        m = m[:, :, None, :]
    # Summed left to right, a0*m0 + a1*m1 + ... + a5*m5, spelt out so that
    # other implementations of the reference (the OpenCL study kernel) can
    # match it bit for bit rather than depend on np.sum's internal order.
    p = coeffs * m
    total = p[..., 0] + p[..., 1]
    for i in range(2, 6):
        total = total + p[..., i]
    return total


def _round_half_up(x: np.ndarray) -> np.ndarray:
    return np.floor(x + 0.5)


def _to_u8(x: np.ndarray) -> np.ndarray:
    return np.clip(x, 0, 255).astype(np.uint8)


def relight_float(f, light) -> np.ndarray:
    """The canonical reference's output bytes for float64 coefficients before quantisation (a fitted
    `FloatPtm`, or one a transform made): ``clip(round(RGB * L / 255))``, or L per channel when
    ``f.rgb`` is None, round half up."""
    lum = evaluate_polynomial(f.coeffs, *light)
    return _to_u8(_round_half_up(f.rgb * lum[..., None] / 255.0 if f.rgb is not None else lum))


def relight(ptm: Ptm, light, profile: str = "canonical") -> Relighting:
    """Relight ``ptm`` under ``light``; see `PROFILES`.

    - ``canonical``: L from ``(raw - bias) * scale`` in float64, never clamped;
      LRGB output ``clip(round(RGB * L / 255), 0, 255)``, RGB PTMs
      ``clip(round(L_c), 0, 255)``; round is half up.
    - ``rtiviewer``: RTIViewer's default rendering byte for byte, in float32
      (see `ptm._rtiviewer`): int coefficients ``trunc((c - bias) * scale)``,
      the light clamped to the unit disk and normalised with its z, L summed
      from a5, then ``tobyte(RGB * (L / 255))`` (``tobyte(L_c)`` for RGB PTMs).
    - ``jpview``: the HP Java viewer's default view byte for byte (see
      `ptm._jpview`): int coefficients ``(int)((raw - bias) * scale)`` in
      float32, light terms ``Math.round(256 x)`` of the float32 u^2, v^2, uv,
      u, v (no clamp to the disk), L the int sum of ``(a_i t_i) >> 8`` and a5,
      colour ``(RGB (256 L)) >> 16`` clamped; RGB PTMs clamp L_c.
    """
    if profile not in PROFILES:
        raise PtmError(f"unknown profile {profile!r}; choose one of {', '.join(PROFILES)}", field="profile")
    lu, lv, per_texel = parse_light(ptm, light)
    h, w = ptm.height, ptm.width
    rows = max(1, BAND_TEXELS // w)
    if h <= rows:
        return _relight_whole(ptm, lu, lv, profile)
    # In bands of rows: the same operations on every texel (so the same bytes), with float64 temporaries
    # of one band, not of the whole PTM (a 2^27-texel PTM needed some 20 GB at once).
    image, lum = None, None
    for r0 in range(0, h, rows):
        r1 = min(h, r0 + rows)
        band = ptm.replace(coeffs=ptm.coeffs[r0:r1], rgb=None if ptm.rgb is None else ptm.rgb[r0:r1], palette=None)
        got = _relight_whole(band, lu[r0:r1] if per_texel else lu, lv[r0:r1] if per_texel else lv, profile)
        if image is None:
            image = np.empty((h,) + got.image.shape[1:], got.image.dtype)
            lum = np.empty((h,) + got.luminance.shape[1:], got.luminance.dtype)
        image[r0:r1], lum[r0:r1] = got.image, got.luminance
    return Relighting(image, lum)


#: Texels relit at once: float64 temporaries of a band stay near 150 MB.
BAND_TEXELS = 1 << 20


def _relight_whole(ptm: Ptm, lu, lv, profile: str) -> Relighting:
    if profile == "canonical":
        lum = evaluate_polynomial(ptm.dequantised(), lu, lv)
        if ptm.kind == "LRGB":
            return Relighting(_to_u8(_round_half_up(ptm.rgb * lum[..., None] / 255.0)), lum)
        return Relighting(_to_u8(_round_half_up(lum)), lum)
    if profile == "rtiviewer":
        return Relighting(*rtiviewer_relight(ptm, lu, lv))
    return Relighting(*jpview_relight(ptm, lu, lv))
