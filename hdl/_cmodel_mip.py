"""The byte mip datapath's C model parameters (hdl/cmodel/stage_mip.c): its one field, the rounding."""

from __future__ import annotations

import rtl_model

__all__ = ["c_params"]


def c_params(cfg) -> list[int]:
    """[rounding as rtl_model.Rounding's index]."""
    return [list(rtl_model.Rounding).index(cfg.rounding)]
