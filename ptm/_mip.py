"""Mip-maps of a PTM (the seed: "PTMs are linear in polynomial coefficients so mip-mapping PTMs is
accurate"): every level down to 1x1 by a 2x2 box filter, two ways (docs/mipmaps.md).

- ``float``: the dequantised coefficients (and the colour) averaged in float64, then quantised
  with the level's own scale and bias (`quantise`);
- ``bytes``: the hardware way, the four coefficient bytes (and colour bytes) summed (u10) and
  rounded to a byte, scale and bias kept: ``(s + r) >> 2`` with r = 2 (RND, ties up) or 0 (TRN).

An odd side is averaged as if its last row or column were repeated: level sizes are
ceil(n / 2), and the edge texel of an odd side averages itself with its one neighbour (a 2x2
block of the replicated image), so every level is a box filter of the one above.
"""

from __future__ import annotations

import numpy as np

from ._container import Ptm
from ._errors import PtmError
from ._fit import FloatPtm, quantise

__all__ = ["MIP_METHODS", "mip_level", "mip_levels", "box_sum", "box_mean"]

MIP_METHODS = ("float", "bytes")


def _pad_even(a: np.ndarray) -> np.ndarray:
    """``a`` (H, W, ...) with its last row / column repeated where H / W is odd."""
    h, w = a.shape[:2]
    if h % 2:
        a = np.concatenate([a, a[-1:]], axis=0)
    if w % 2:
        a = np.concatenate([a, a[:, -1:]], axis=1)
    return a


def box_sum(a: np.ndarray) -> np.ndarray:
    """The sum of each 2x2 block (odd sides replicated) in int64 or float64, (ceil(H/2), ceil(W/2), ...)."""
    a = _pad_even(a)
    a = a.astype(np.int64) if a.dtype.kind in "ui" else a.astype(np.float64)
    return a[0::2, 0::2] + a[1::2, 0::2] + a[0::2, 1::2] + a[1::2, 1::2]


def box_mean(a: np.ndarray) -> np.ndarray:
    return box_sum(np.asarray(a, dtype=np.float64)) / 4.0


def _bytes_of_sum(s: np.ndarray, rounding: str) -> np.ndarray:
    """A sum of four bytes (0..1020, u10) to a byte: (s + 2) >> 2 rounds half up, s >> 2 floors."""
    if rounding not in ("RND", "TRN"):
        raise PtmError(f"mip rounding must be RND or TRN, got {rounding!r}", field="rounding")
    return ((s + (2 if rounding == "RND" else 0)) >> 2).astype(np.uint8)


def mip_level(p: Ptm, method: str = "float", rounding: str = "RND") -> Ptm:
    """The next level of ``p`` (half its size, rounded up)."""
    if method not in MIP_METHODS:
        raise PtmError(f"mip method must be one of {', '.join(MIP_METHODS)}, got {method!r}", field="method")
    if method == "bytes":
        coeffs = _bytes_of_sum(box_sum(p.coeffs), rounding)
        rgb = None if p.rgb is None else _bytes_of_sum(box_sum(p.rgb), rounding)
        return Ptm(coeffs, rgb, p.scale.copy(), p.bias.copy())
    a = box_mean(p.dequantised())
    rgb = None if p.rgb is None else box_mean(p.rgb)
    return quantise(FloatPtm(a, rgb))


def mip_levels(p: Ptm, method: str = "float", rounding: str = "RND", progress=None) -> list[Ptm]:
    """Every level from ``p`` itself (level 0) down to 1x1. ``float``: each level the box filter of
    the float level above (never of a quantised one), quantised on its own; ``bytes``: each level
    from the bytes of the level above, as hardware would build it."""
    if method not in MIP_METHODS:
        raise PtmError(f"mip method must be one of {', '.join(MIP_METHODS)}, got {method!r}", field="method")
    levels = [p]
    a, rgb = p.dequantised(), None if p.rgb is None else p.rgb.astype(np.float64)
    total = (max(p.width, p.height) - 1).bit_length()  # halvings, rounding up, down to 1
    while levels[-1].width > 1 or levels[-1].height > 1:
        if method == "bytes":
            levels.append(mip_level(levels[-1], "bytes", rounding))
        else:
            a = box_mean(a)
            rgb = None if rgb is None else box_mean(rgb)
            levels.append(quantise(FloatPtm(a, rgb)))
        if progress:
            progress("mip levels", len(levels) - 1, total)
    return levels
