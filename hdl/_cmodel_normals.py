"""The normals datapath's C model's parameters (hdl/cmodel/stage_normals.c, written from
docs/reflectance.md, "Fixed point: the normals datapath"): ``c_params(cfg)`` gives a
``NormalsConfig``'s fields as the integers the C file's header lists, in its order:
scale_fmt's bits and fraction bits, quot_frac, div_round (``rtl_model.Rounding``'s index),
sqrt (0 exact, 1 table), sqrt_round (Rounding's index), sqrt_table_bits, channels.

Every config ``NormalsConfig`` accepts is covered (the C file refuses, with -1, only what the
config itself refuses)."""

from __future__ import annotations

import ptm
from rtl_model import Rounding

__all__ = ["c_params"]

_SQRT = {"exact": 0, "table": 1}


def c_params(cfg) -> list[int]:
    """The C model's params for the normals config ``cfg`` (a PtmError naming the field it cannot take)."""
    rounding = list(Rounding)
    fmt = cfg.scale_fmt
    if fmt.signed:
        raise ptm.PtmError(f"scale_fmt {fmt}: the C model takes unsigned scale registers only", field="scale_fmt")
    if cfg.sqrt not in _SQRT:
        raise ptm.PtmError(f"sqrt {cfg.sqrt!r} is not one of {', '.join(_SQRT)}", field="sqrt")
    if cfg.channels not in (1, 3):
        raise ptm.PtmError(f"channels {cfg.channels!r}: the C model takes 1 or 3", field="channels")
    return [int(fmt.bits), int(fmt.frac_bits), int(cfg.quot_frac), rounding.index(cfg.div_round), _SQRT[cfg.sqrt],
            rounding.index(cfg.sqrt_round), int(cfg.sqrt_table_bits), int(cfg.channels)]
