"""Build options for the OpenCL kernels, derived from a DatapathConfig and nothing else."""

from __future__ import annotations

import numpy as np

import ptm
import rtl_model
from rtl_model import DatapathConfig, FrameConstants

__all__ = ["ARCH_CODE", "build_options", "frame_params", "texel_params", "FP_LEN", "EV_NAMES"]

ARCH_CODE = {"mmx": 0, "mmx16": 1, "vlsi": 2, "vlsi-texel": 3}
_ROUND = {"TRN": 0, "TRN_ZERO": 1, "RND": 2, "RND_CONV": 3}
_OVF = {"WRAP": 0, "SAT": 1}
#: Must match the fa/fb/fc layout and EV_* in ptm_datapath.h.
FP_LEN = 24
EV_NAMES = ("acc", "lum16", "lum8", "lum", "out", "terms", "coeffs", "products")


def build_options(cfg: DatapathConfig, rgb_ptm: bool) -> tuple[str, ...]:
    """``-D`` options selecting and sizing the datapath in ptm_datapath.h."""
    d = {"ARCH": ARCH_CODE[cfg.arch], "PTM_RGB": int(rgb_ptm)}
    if cfg.arch in ("vlsi", "vlsi-texel"):
        d.update(LUM_FRAC=cfg.lum_frac_bits, LUM_BITS=cfg.lum_fmt.bits, LUM_ROUND=_ROUND[cfg.lum_round.name],
                 LUM_OVF=_OVF[cfg.lum_overflow.name], ACC_BITS=cfg.acc_width, ACC_OVF=_OVF[cfg.acc_overflow.name],
                 COLOR_DIV255=int(cfg.color_norm == "div255"), COLOR_ROUND=_ROUND[cfg.color_round.name],
                 PRODUCT_ROUND=_ROUND[cfg.product_round.name],
                 COLOR_INT=int(cfg.color_product_fmt.bits + 1 <= 31))  # + 1: 2 * remainder in the /255 rounding
    if cfg.arch == "vlsi":
        d["PRODUCT_DROP"] = cfg.weight_bits + 8 - cfg.product_width
    if cfg.arch == "vlsi-texel":
        d.update(LIGHT_FRAC=cfg.light_fmt.frac_bits, TERM_FRAC=cfg.term_fmt.frac_bits, TERM_BITS=cfg.term_fmt.bits,
                 TERM_ROUND=_ROUND[cfg.term_round.name], SCALE_FRAC=cfg.scale_fmt.frac_bits,
                 COEF_FRAC=cfg.coef_fmt.frac_bits, COEF_BITS=cfg.coef_fmt.bits, COEF_ROUND=_ROUND[cfg.coef_round.name],
                 PROD_FRAC=cfg.product_fmt.frac_bits, PROD_BITS=cfg.product_fmt.bits)
    return tuple(f"-D{k}={v}" for k, v in sorted(d.items()))


def frame_params(cfg: DatapathConfig, p: ptm.Ptm, fc: FrameConstants) -> np.ndarray:
    """The frame constants, 24 int64 that become the kernel's fa, fb, fc long8 arguments."""
    fp = np.zeros(FP_LEN, dtype=np.int64)
    fp[0:6] = fc.weights
    fp[6] = fc.bias_constant
    fp[7] = fc.shift
    fp[8:14] = p.bias
    fp[14] = fc.round_offset
    return fp


def texel_params(cfg: DatapathConfig, p: ptm.Ptm) -> np.ndarray:
    """vlsi-texel's per-PTM registers: biases and the quantised scales."""
    fp = np.zeros(FP_LEN, dtype=np.int64)
    fp[8:14] = p.bias
    fp[16:22] = rtl_model.scale_register(cfg, p.scale)
    return fp
