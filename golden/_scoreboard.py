"""A golden model for testbench scoreboards: one transaction in, every stage out.

Pure Python integers (rtl_model's scalar oracle, which imports nothing beyond the
standard library), so a cocotb scoreboard can call it per transaction.
"""

from __future__ import annotations

from rtl_model import _scalar
from rtl_model._config import DatapathConfig
from rtl_model._wires import wire_table

__all__ = ["expected_stages"]


def expected_stages(cfg: DatapathConfig, coeffs, rgb, scale, bias, light) -> dict[str, int]:
    """Every stage of one LRGB texel, named as the golden files name them
    (``exp_acc``, ``exp_out_0``, ``frame_weights_3``, ...)."""
    o = _scalar.texel_stages(cfg, coeffs, rgb, scale, bias, light)
    out: dict[str, int] = {}
    for name, v in o["channels"][0].items():
        _put(out, f"exp_{name}", v)
    for name, v in o.items():  # the colour stages, one value per channel
        if name not in ("frame", "channels", "light", "terms", "scale"):
            _put(out, f"exp_{name}", v)
    if "frame" in o:
        frame_wires = {w.stage for w in wire_table(cfg) if w.when == "frame"}
        fr = o["frame"]
        for stage, value in (("weight_shift", fr["shift"]), ("weights", fr["weights"]),
                             ("bias_constant", fr["bias_constant"]), ("round_offset", fr["round_offset"]),
                             ("bias", [int(b) for b in bias])):
            if stage in frame_wires:
                _put(out, f"frame_{stage}", value)
    else:
        _put(out, "exp_terms", o["terms"])
        _put(out, "in_light", o["light"])
        _put(out, "ptm_scale", o["scale"])
        _put(out, "ptm_bias", [int(b) for b in bias])
    return out


def _put(out: dict, stem: str, v) -> None:
    if isinstance(v, list):
        for i, x in enumerate(v):
            out[f"{stem}_{i}"] = int(x)
    else:
        out[stem] = int(v)
