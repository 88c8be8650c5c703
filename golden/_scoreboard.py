"""A golden model for testbench scoreboards: one transaction in, every stage out.

Pure Python integers (rtl_model's scalar oracle, which imports nothing beyond the
standard library), so a cocotb scoreboard can call it per transaction.
"""

from __future__ import annotations

from rtl_model import _scalar
from rtl_model._config import DatapathConfig

__all__ = ["expected_stages"]


def expected_stages(cfg: DatapathConfig, coeffs, rgb, scale, bias, light) -> dict[str, int]:
    """Every stage of one LRGB texel, named as the golden files name them
    (``exp_acc``, ``exp_out_0``, ``frame_weights_3``, ...)."""
    o = _scalar.texel_stages(cfg, coeffs, rgb, scale, bias, light)
    out: dict[str, int] = {}
    for name, v in o["channels"][0].items():
        _put(out, f"exp_{name}", v)
    for name in ("color_product", "color_shifted", "out"):
        if name in o:
            _put(out, f"exp_{name}", o[name])
    if "frame" in o:
        _put(out, "frame_weights", o["frame"]["weights"])
        if cfg.arch != "mmx16":
            out["frame_bias_constant"] = o["frame"]["bias_constant"]
        out["frame_shift"] = o["frame"]["shift"]
    else:
        _put(out, "exp_terms", o["terms"])
        _put(out, "in_light", o["light"])
        _put(out, "ptm_scale", o["scale"])
    return out


def _put(out: dict, stem: str, v) -> None:
    if isinstance(v, list):
        for i, x in enumerate(v):
            out[f"{stem}_{i}"] = int(x)
    else:
        out[stem] = int(v)
