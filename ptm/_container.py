"""The `Ptm` container: 8-bit coefficients, colour, scale and bias."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from ._errors import PtmError

if TYPE_CHECKING:
    from ._palette import Palette

__all__ = ["Ptm", "N_COEFFS", "TERM_NAMES"]

#: Coefficients per polynomial, in HP's order.
N_COEFFS = 6
#: The light term each coefficient multiplies: a0..a5.
TERM_NAMES = ("lu^2", "lv^2", "lu*lv", "lu", "lv", "1")


@dataclasses.dataclass(frozen=True, eq=False)
class Ptm:
    """A polynomial texture map, exactly as a `.ptm` file stores it.

    Fields (arrays are top-down: row 0 is the top of the image):

    - ``coeffs``: uint8, (H, W, 6) for a luminance PTM (LRGB), or (H, W, 3, 6)
      for an RGB PTM (one polynomial per colour channel, channel-major).
    - ``rgb``: uint8 (H, W, 3) for LRGB; ``None`` for RGB PTMs.
    - ``scale``: float64 (6,), finite. ``bias``: int64 (6,). Coefficient i
      dequantises to ``(coeffs[..., i] - bias[i]) * scale[i]``; one scale and
      bias line serves all colour channels of an RGB PTM.
    - ``format``/``version``: the file format name and version it was read as
      (``None`` for a PTM made in memory); informational, never used to
      interpret the arrays.
    - ``palette``: for a palettised PTM (`ptm.palettise`, or read from a
      `PTM_FORMAT_PTM_LUT` / `_C_LUT` file), its `Palette`: ``coeffs`` (and, with
      the colour in the table, ``rgb``) are then exactly what the palette gives,
      checked here; every engine reads the expanded arrays, the lookup datapaths
      the palette. ``None`` otherwise.
    """

    coeffs: np.ndarray
    rgb: np.ndarray | None
    scale: np.ndarray
    bias: np.ndarray
    format: str | None = None
    version: str | None = None
    palette: "Palette | None" = None

    def __post_init__(self) -> None:
        coeffs = self.coeffs
        if not isinstance(coeffs, np.ndarray) or coeffs.dtype != np.uint8:
            raise PtmError(f"must be a uint8 numpy array, got {_describe(coeffs)}", field="coeffs")
        if coeffs.ndim == 3 and coeffs.shape[2] == N_COEFFS:
            kind = "LRGB"
        elif coeffs.ndim == 4 and coeffs.shape[2:] == (3, N_COEFFS):
            kind = "RGB"
        else:
            raise PtmError(
                f"shape must be (H, W, 6) for LRGB or (H, W, 3, 6) for RGB, got {coeffs.shape}",
                field="coeffs",
            )
        h, w = coeffs.shape[:2]
        if h < 1 or w < 1:
            raise PtmError(f"image must be at least 1x1, got {w}x{h}", field="coeffs")
        rgb = self.rgb
        if kind == "LRGB":
            if not isinstance(rgb, np.ndarray) or rgb.dtype != np.uint8 or rgb.shape != (h, w, 3):
                raise PtmError(
                    f"an LRGB PTM needs uint8 rgb of shape {(h, w, 3)}, got {_describe(rgb)}",
                    field="rgb",
                )
        elif rgb is not None:
            raise PtmError("an RGB PTM carries its colour in the coefficients; rgb must be None", field="rgb")
        scale = np.asarray(self.scale, dtype=np.float64)
        if scale.shape != (N_COEFFS,):
            raise PtmError(f"needs 6 values, got shape {scale.shape}", field="scale")
        bad = np.flatnonzero(~np.isfinite(scale))
        if bad.size:
            raise PtmError(f"scale[{bad[0]}] = {scale[bad[0]]} is not finite", field="scale")
        bias_in = np.asarray(self.bias)
        if bias_in.shape != (N_COEFFS,):
            raise PtmError(f"needs 6 values, got shape {bias_in.shape}", field="bias")
        if bias_in.dtype.kind == "f":
            if not np.all(np.isfinite(bias_in)) or not np.all(bias_in == np.round(bias_in)):
                raise PtmError(f"must be integers, got {bias_in.tolist()}", field="bias")
        elif bias_in.dtype.kind not in "iu":
            raise PtmError(f"must be integers, got dtype {bias_in.dtype}", field="bias")
        bias = bias_in.astype(np.int64)
        if np.any(np.abs(bias) > 2**31 - 1):
            raise PtmError(f"values must fit in 32 bits, got {bias.tolist()}", field="bias")
        if self.palette is not None:
            self._check_palette(kind)
        scale.setflags(write=False)
        bias.setflags(write=False)
        object.__setattr__(self, "scale", scale)
        object.__setattr__(self, "bias", bias)

    def _check_palette(self, kind: str) -> None:
        from ._palette import Palette

        pal = self.palette
        if not isinstance(pal, Palette):
            raise PtmError(f"must be a Palette or None, got {type(pal).__name__}", field="palette")
        if pal.kind != kind:
            raise PtmError(f"this palette is an {pal.kind} PTM's and this PTM is {kind}", field="palette")
        if pal.index.shape[:2] != self.coeffs.shape[:2]:
            raise PtmError(f"index shape {pal.index.shape} is not the image's {self.coeffs.shape[:2]}",
                           field="palette index")
        where = pal.agrees_with(self.coeffs, self.rgb)
        if where is not None:
            what = "coefficients or colour" if pal.colour_in_table else "coefficients"
            raise PtmError(f"texel (row {where[0]}, column {where[1]}): its {what} are not its palette entry's",
                           field="palette")

    # -- derived views -------------------------------------------------------
    @property
    def kind(self) -> str:
        """``"LRGB"`` (luminance polynomial plus colour) or ``"RGB"``."""
        return "LRGB" if self.coeffs.ndim == 3 else "RGB"

    @property
    def height(self) -> int:
        return int(self.coeffs.shape[0])

    @property
    def width(self) -> int:
        return int(self.coeffs.shape[1])

    def dequantised(self) -> np.ndarray:
        """Float64 coefficients ``(raw - bias) * scale``, same shape as ``coeffs``."""
        return (self.coeffs.astype(np.float64) - self.bias) * self.scale

    def replace(self, **changes) -> "Ptm":
        """A copy with ``changes``; new coefficients or colour drop the palette unless one is given."""
        if self.palette is not None and "palette" not in changes and ({"coeffs", "rgb"} & changes.keys()):
            changes["palette"] = None
        return dataclasses.replace(self, **changes)

    def equal(self, other: "Ptm") -> bool:
        """Same arrays, scale and bias (format and version are not compared)."""
        return (
            self.kind == other.kind
            and np.array_equal(self.coeffs, other.coeffs)
            and (self.rgb is None) == (other.rgb is None)
            and (self.rgb is None or np.array_equal(self.rgb, other.rgb))
            and np.array_equal(self.scale, other.scale)
            and np.array_equal(self.bias, other.bias)
            and (self.palette is None) == (other.palette is None)
            and (self.palette is None or self.palette.equal(other.palette))
        )

    def __repr__(self) -> str:
        return (
            f"Ptm({self.kind} {self.width}x{self.height}, scale={self.scale.tolist()}, "
            f"bias={self.bias.tolist()}, format={self.format!r}, version={self.version!r}"
            + ("" if self.palette is None else f", palette of {self.palette.entries} entries")
            + ")"
        )


def _describe(x) -> str:
    if isinstance(x, np.ndarray):
        return f"{x.dtype} array of shape {x.shape}"
    return type(x).__name__
