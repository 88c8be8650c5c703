"""RTL for the byte mip datapath (docs/mipmaps.md, "The byte way as a datapath"): a 2x2 block's four
bytes summed exactly into u10 (read as u8.2, their mean), then rounded to a byte. Two register stages."""

from __future__ import annotations

from rtl_model import Overflow, mip

from .._emit import requantise
from .._registry import builds
from ._common import stage_pipeline

__all__ = ["build_mip"]


@builds("mip")
def build_mip(cfg: mip.MipConfig):
    w = cfg.stage.formats(cfg)
    pipe = stage_pipeline(cfg, "mip: four bytes of a 2x2 block to their mean, a byte (ptm.mip_levels' byte way).")
    pipe.input("in", w["in"], 4, port="in_byte", stage="in")
    s = w["sum"]
    pipe.stage("sum", s, 1, lambda r: " + ".join(f"{s.bits}'({r('in', i)})" for i in range(4)), text=str(s))
    out = w["out"]
    # the mean of four bytes is at most 255: SAT cannot fire (docs/mipmaps.md); kept as the wire table says
    rq = requantise(pipe, s, out, cfg.rounding, Overflow.SAT)
    pipe.stage("out", out, 1, lambda r: f"{rq}({r('sum')})")
    return pipe
