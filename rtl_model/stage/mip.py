"""The byte mip-map datapath (docs/mipmaps.md, "The byte way as a datapath"): four coefficient
(or colour) bytes of a 2x2 block summed exactly into a u10 wire, then the mean rounded to a byte
by any rounding mode. Its own config, stage model, scalar oracle and wire table; `ptm.mip_levels`'
``bytes`` method is this datapath with RND or TRN (tested equal)."""

from __future__ import annotations

import dataclasses
from fractions import Fraction

import numpy as np

from .._formats import ConfigError, Format, Overflow, Rounding, requantise
from .._wires import Wire, wire
from ._base import Stage, StageConfig, StageResult, tie_residue
from ._oracle import round_fraction

__all__ = ["MipConfig", "MIP_PRESETS", "MIP", "MipStage", "mip_wires", "run_mip", "oracle_quad"]

SUM = Format(10, 2, False)  # the sum of four bytes read as their mean: u10 with two fraction bits
U8 = Format.u(8)


@dataclasses.dataclass(frozen=True)
class MipConfig(StageConfig):
    """``rounding``: how the mean of four bytes (a multiple of 1/4) becomes a byte."""

    name: str = "mip"
    rounding: Rounding = Rounding.RND

    def __post_init__(self) -> None:
        self.need(isinstance(self.rounding, Rounding), "rounding", f"rounding {self.rounding!r} is not a rounding mode")


MIP_PRESETS = {"mip": MipConfig(), "mip-trn": MipConfig(name="mip-trn", rounding=Rounding.TRN)}


def mip_wires(cfg: MipConfig) -> list[Wire]:
    return [
        wire("in", "texel", U8, rounding="exact", note="the 2x2 block's bytes", lanes=4),
        wire("sum", "texel", SUM, rounding="exact", note="b0 + b1 + b2 + b3 (0..1020), read with 2 fraction bits"),
        wire("out", "texel", U8, rounding=cfg.rounding.name, overflow="SAT (cannot: the mean is at most 255)"),
    ]


def run_mip(cfg: MipConfig, quads: np.ndarray, trace: bool = True) -> StageResult:
    """Blocks ``quads`` (k, 4) uint8: ``out`` (k,) int64, ``stages`` every wire: ``in`` (k, 4), ``sum`` (k,),
    ``out`` (k,) (the datapath is three wires: they are always kept)."""
    q = np.asarray(quads)
    if q.dtype != np.uint8 or q.ndim != 2 or q.shape[1] != 4:
        raise ConfigError(f"quads must be uint8 (k, 4), got {q.dtype} {q.shape}", field="quads")
    s = q.astype(np.int64).sum(axis=1)
    out, n = requantise(s, SUM, U8, cfg.rounding, Overflow.SAT)
    assert n == 0  # the mean of four bytes is a byte
    return StageResult(out, {}, {"in": q.astype(np.int64), "sum": s, "out": out})


def oracle_quad(cfg: MipConfig, b: list[int]) -> tuple[int, int]:
    """(sum, out) of one block, from the document with an exact rational mean."""
    s = sum(int(x) for x in b)
    return s, round_fraction(Fraction(s, 4), cfg.rounding)


class MipStage(Stage):
    """A 2x2 block of bytes to one: the byte way of building a mip level (scale and bias kept)."""

    name, title, config_type, presets = "mip", "byte mip datapath", MipConfig, MIP_PRESETS
    doc = ("docs/mipmaps.md", "The byte way as a datapath")
    no_kernel = "no kernel yet: a mip level is built once per PTM, not per frame (ptm.mip_levels runs it in numpy)"
    takes = ""  # it takes blocks of bytes, not a PTM (its RTL: hdl.stage.mip)
    wires, run, oracle = staticmethod(mip_wires), staticmethod(run_mip), staticmethod(oracle_quad)

    def thresholds(self, cfg, st):
        # the mean's two fraction bits: 1/2 is the tie (the only threshold: the mean cannot exceed 255)
        return {"out rounding tie, quarters from it": (tie_residue(st["sum"], 2), [-1, 0, 1])}


MIP = MipStage()
