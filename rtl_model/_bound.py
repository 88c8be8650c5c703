"""Worst-case error of a datapath against the canonical float64 reference.

Derived in docs/datapath.md ("Error bound"): the luminance error E_L is the
sum of the quantisation steps each wire's rounding can cost (each
architecture's `lum_error`), propagated to output LSBs through its colour
stage (`output_error`). For frame-light datapaths the weight errors are known
exactly once the frame's weights are quantised.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

import ptm as ptm_mod
from ._run import prepare
from .arch import architecture

__all__ = ["ErrorBound", "error_bound"]


@dataclasses.dataclass(frozen=True)
class ErrorBound:
    """``lsb``: the bound on |output - canonical| in output LSBs, valid on the
    domain: reference luminance at most ``lum_max`` (the largest L the wire
    holds) and no overflow before the luminance wire. ``lum_error`` is E_L in
    luminance units; ``parts`` its terms, by source."""

    lsb: int
    lum_error: float
    lum_max: float
    parts: dict
    lum_wraps: bool = False
    pre_luminance: tuple[str, ...] = ()

    def in_domain(self, lum_ref: np.ndarray, events: dict) -> np.ndarray:
        """Mask of texels the bound covers, from the reference luminance ((H, W) or (H, W, 3)).

        Every texel whose reference L exceeds the wire is outside, even where its
        output would saturate at 255 either way (docs/datapath.md says why). A
        saturating luminance wire clamps harmlessly at 0; a wrapping one must not
        come within E_L of either end. An overflow before the luminance wire takes
        the whole frame out.
        """
        if any(events.get(name, 0) for name in self.pre_luminance):
            return np.zeros(lum_ref.shape[:2], dtype=bool)
        # The reference's own float64 rounding (~1e-13) must not push a texel
        # at exactly the wire's maximum (L(0, 0) = 255 in fitted PTMs) out.
        noise = 1e-9 * max(1.0, self.lum_max)
        if self.lum_wraps:
            ok = (lum_ref >= self.lum_error + noise) & (lum_ref <= self.lum_max - self.lum_error - noise)
        else:
            ok = lum_ref <= self.lum_max + noise
        return ok if ok.ndim == 2 else ok.all(axis=-1)


def error_bound(cfg, p: ptm_mod.Ptm, light) -> ErrorBound:
    """The worst-case |output - canonical reference| of ``cfg`` on ``p`` under ``light``."""
    arch = architecture(cfg)
    lu, lv, _ = ptm_mod.parse_light(p, light)
    consts = prepare(cfg, p, light)
    parts = arch.lum_error(cfg, p, consts, lu, lv)
    e_l = float(sum(parts.values()))
    lrgb = p.kind == "LRGB"
    r_max = int(p.rgb.max()) if lrgb else 0
    o = arch.output_error(cfg, lrgb, r_max)
    if lrgb:
        total = e_l * r_max / 255 + o.norm + o.quant + 0.5
    else:
        total = e_l + o.quant + 0.5
    # Outputs and references are bytes, so no error exceeds 255 LSB: the bound never says more.
    lsb = 255 if not math.isfinite(total) else min(255, int(math.floor(total + 1e-9)))
    return ErrorBound(lsb, e_l, o.lum_max, dict(parts, total_lsb=total), o.wraps, arch.pre_luminance)
