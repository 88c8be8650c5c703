"""Worst-case error of a datapath against the canonical float64 reference.

Derived in docs/datapath.md ("Error bound"): the luminance error E_L is the
sum of the quantisation steps each wire's rounding can cost, propagated to
output LSBs through the colour stage. For frame-light datapaths the weight
errors are known exactly once the frame's weights are quantised.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

import ptm as ptm_mod
from ._config import DatapathConfig
from ._datapath import frame_constants, light_terms_f64
from ._formats import Overflow, Rounding

__all__ = ["ErrorBound", "error_bound"]

#: Stages whose overflow takes a texel outside the bound's domain (the
#: luminance clamp and the output saturation are inside it).
_PRE_LUMINANCE = ("weights", "light", "terms", "coeffs", "products", "acc", "lum16")


def _step(rounding: Rounding) -> float:
    """Largest error of one rounding, in units of the destination LSB."""
    return 0.5 if rounding in (Rounding.RND, Rounding.RND_CONV) else 1.0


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

    def in_domain(self, lum_ref: np.ndarray, events: dict) -> np.ndarray:
        """Mask of texels the bound covers, from the reference luminance ((H, W) or (H, W, 3)).

        A saturating luminance wire clamps harmlessly at 0; a wrapping one
        must not come within E_L of either end.
        """
        if any(events.get(name, 0) for name in _PRE_LUMINANCE):
            return np.zeros(lum_ref.shape[:2], dtype=bool)
        # The reference's own float64 rounding (~1e-13) must not push a texel
        # at exactly the wire's maximum (L(0, 0) = 255 in fitted PTMs) out.
        noise = 1e-9 * max(1.0, self.lum_max)
        if self.lum_wraps:
            ok = (lum_ref >= self.lum_error + noise) & (lum_ref <= self.lum_max - self.lum_error - noise)
        else:
            ok = lum_ref <= self.lum_max + noise
        return ok if ok.ndim == 2 else ok.all(axis=-1)


def _span(b: int) -> int:
    """Largest |c - b| over c in 0..255."""
    return max(abs(b), abs(255 - b))


def _lum_error_frame(cfg: DatapathConfig, p: ptm_mod.Ptm, lu: float, lv: float) -> dict:
    fc = frame_constants(cfg, p.scale, p.bias, lu, lv)
    f = fc.shift
    m = light_terms_f64(lu, lv)
    parts = {"weights": sum(_span(int(p.bias[i])) * abs(fc.weights[i] - float(p.scale[i]) * m[i] * 2.0**f)
                            for i in range(6)) / 2.0**f}
    if cfg.arch == "mmx":
        parts["lum_round"] = 0.0 if f == 0 else _step(cfg.lum_round)
    elif cfg.arch == "mmx16":
        parts["pmulhw_floor"] = 6 * 2.0 ** -(f - 9)
        parts["lum_round"] = 0.0 if f == 9 else _step(cfg.lum_round)
    else:
        drop = cfg.weight_bits + 8 - cfg.product_width
        unit = 2.0 ** (drop - f)
        parts["products"] = 6 * _step(cfg.product_round) * unit if drop else 0.0
        parts["bias_constant"] = 0.5 * unit if drop else 0.0
        shift = f - drop - cfg.lum_frac_bits
        parts["lum_round"] = _step(cfg.lum_round) * 2.0**-cfg.lum_frac_bits if shift > 0 else 0.0
    return parts


def _lum_error_texel(cfg: DatapathConfig, p: ptm_mod.Ptm, lu, lv) -> dict:
    lf, tf, sf, cf, pf = cfg.light_fmt, cfg.term_fmt, cfg.scale_fmt, cfg.coef_fmt, cfg.product_fmt
    lu_max = float(np.max(np.abs(lu)))
    lv_max = float(np.max(np.abs(lv)))
    dl = 0.5 * 2.0**-lf.frac_bits  # RND at the edge
    et1 = _step(cfg.term_round) * 2.0**-tf.frac_bits if tf.frac_bits < lf.frac_bits else 0.0
    et2 = _step(cfg.term_round) * 2.0**-tf.frac_bits if tf.frac_bits < 2 * lf.frac_bits else 0.0
    dm = [dl * (2 * lu_max + dl) + et2, dl * (2 * lv_max + dl) + et2, dl * (lu_max + lv_max + dl) + et2,
          dl + et1, dl + et1, 0.0]
    m_max = [lu_max**2, lv_max**2, lu_max * lv_max, lu_max, lv_max, 1.0]
    scale_q = np.floor(p.scale * 2.0**sf.frac_bits + 0.5) * 2.0**-sf.frac_bits
    ec = _step(cfg.coef_round) * 2.0**-cf.frac_bits if cf.frac_bits < sf.frac_bits else 0.0
    ep = _step(cfg.product_round) * 2.0**-pf.frac_bits if pf.frac_bits < cf.frac_bits + tf.frac_bits else 0.0
    coef_part = term_part = 0.0
    for i in range(6):
        span = _span(int(p.bias[i]))
        da = span * abs(float(scale_q[i]) - float(p.scale[i])) + ec
        a_max = span * abs(float(p.scale[i]))
        coef_part += m_max[i] * da
        term_part += (a_max + da) * dm[i]
    shift = pf.frac_bits - cfg.lum_frac_bits
    return {"coefficients": coef_part, "terms": term_part, "products": 6 * ep,
            "lum_round": _step(cfg.lum_round) * 2.0**-cfg.lum_frac_bits if shift > 0 else 0.0}


def error_bound(cfg: DatapathConfig, p: ptm_mod.Ptm, light) -> ErrorBound:
    """The worst-case |output - canonical reference| of ``cfg`` on ``p`` under ``light``."""
    lu, lv, per_texel = ptm_mod.parse_light(p, light)
    if cfg.texel_light:
        parts = _lum_error_texel(cfg, p, lu, lv)
    else:
        parts = _lum_error_frame(cfg, p, lu, lv)
    e_l = float(sum(parts.values()))
    lum_max = cfg.lum_fmt.real(cfg.lum_fmt.max_raw).item()
    lf = 0 if cfg.arch in ("mmx", "mmx16") else cfg.lum_frac_bits
    if p.kind == "LRGB":
        r_max = int(p.rgb.max())
        norm = 0.0 if cfg.color_norm == "div255" else r_max * lum_max / (255 * 256)
        quant = _step(cfg.color_round)
        total = e_l * r_max / 255 + norm + quant + 0.5
    else:
        quant = _step(cfg.color_round) if lf > 0 else 0.0
        total = e_l + quant + 0.5
    wraps = cfg.arch not in ("mmx", "mmx16") and cfg.lum_overflow is Overflow.WRAP
    return ErrorBound(int(math.floor(total + 1e-9)), e_l, lum_max, dict(parts, total_lsb=total), wraps)
