"""The byte mip-map datapath (docs/mipmaps.md, "The byte way as a datapath"): four coefficient
(or colour) bytes of a 2x2 block summed exactly into a u10 wire, then the mean rounded to a byte
by any rounding mode. Its own config, stage model, scalar oracle and wire table; `ptm.mip_levels`'
``bytes`` method is this datapath with RND or TRN (tested equal)."""

from __future__ import annotations

import dataclasses
from fractions import Fraction

import numpy as np

from ._formats import ConfigError, Format, Overflow, Rounding, requantise
from ._wires import Wire, wire

__all__ = ["MipConfig", "MIP_PRESETS", "mip_preset", "mip_wires", "run_mip", "oracle_quad", "apply_mip_settings"]

SUM = Format(10, 2, False)  # the sum of four bytes read as their mean: u10 with two fraction bits
U8 = Format.u(8)


@dataclasses.dataclass(frozen=True)
class MipConfig:
    """``rounding``: how the mean of four bytes (a multiple of 1/4) becomes a byte."""

    name: str = "mip"
    rounding: Rounding = Rounding.RND

    def __post_init__(self) -> None:
        if not isinstance(self.rounding, Rounding):
            raise ConfigError(f"{self.name}: rounding {self.rounding!r} is not a rounding mode", field="rounding")

    def replace(self, **changes) -> "MipConfig":
        return dataclasses.replace(self, **changes)


MIP_PRESETS = {"mip": MipConfig(), "mip-trn": MipConfig(name="mip-trn", rounding=Rounding.TRN)}


def mip_preset(name: str) -> MipConfig:
    try:
        return MIP_PRESETS[name]
    except KeyError:
        raise ConfigError(f"unknown mip datapath {name!r}; choose one of {', '.join(MIP_PRESETS)}",
                          field="datapath") from None


def apply_mip_settings(cfg: MipConfig, settings: list[str]) -> MipConfig:
    """``--set rounding=MODE`` applied to a mip config."""
    from ._config import setting_changes

    changes = setting_changes(settings, ["rounding"], lambda k, v: Rounding.parse(v),
                              "the mip datapath, which has one field")
    if changes:
        changes["name"] = cfg.name + "+" + ",".join(settings)
    return dataclasses.replace(cfg, **changes)


def mip_wires(cfg: MipConfig) -> list[Wire]:
    return [
        wire("in", "texel", U8, rounding="exact", note="the 2x2 block's bytes", lanes=4),
        wire("sum", "texel", SUM, rounding="exact", note="b0 + b1 + b2 + b3 (0..1020), read with 2 fraction bits"),
        wire("out", "texel", U8, rounding=cfg.rounding.name, overflow="SAT (cannot: the mean is at most 255)"),
    ]


def run_mip(cfg: MipConfig, quads: np.ndarray) -> dict[str, np.ndarray]:
    """Every wire for blocks ``quads`` (k, 4) uint8: ``in`` (k, 4), ``sum`` (k,), ``out`` (k,)."""
    q = np.asarray(quads)
    if q.dtype != np.uint8 or q.ndim != 2 or q.shape[1] != 4:
        raise ConfigError(f"quads must be uint8 (k, 4), got {q.dtype} {q.shape}", field="quads")
    s = q.astype(np.int64).sum(axis=1)
    out, n = requantise(s, SUM, U8, cfg.rounding, Overflow.SAT)
    assert n == 0  # the mean of four bytes is a byte
    return {"in": q.astype(np.int64), "sum": s, "out": out}


def oracle_quad(cfg: MipConfig, b: list[int]) -> tuple[int, int]:
    """(sum, out) of one block, from the document with an exact rational mean."""
    from .normals import _round_fraction

    s = sum(int(x) for x in b)
    return s, _round_fraction(Fraction(s, 4), cfg.rounding)
