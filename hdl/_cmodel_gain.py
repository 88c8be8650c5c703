"""The diffuse-gain stage's C model's parameters (hdl/cmodel/stage_gain.c, written from docs/reflectance.md,
"Fixed point: the diffuse-gain stage"): ``c_params(cfg)`` gives the ints its header comment lists, in order:
the scale registers' width sb and fraction sf (``normals.scale_fmt``), the quotients' fraction F
(``normals.quot_frac``), ``gain_frac``, ``term_frac``, ``term_round``, ``out_bits``, ``out_frac``,
``out_round`` (rounding modes numbered as ``list(Rounding).index``). The normals config's other fields
(``div_round``, ``sqrt``...) change only the quotients the stage is given, not its arithmetic."""

from __future__ import annotations

import ptm
from rtl_model import Rounding

__all__ = ["c_params"]

_MODES = list(Rounding)


def c_params(cfg) -> list[int]:
    n = cfg.normals
    if n.channels != 1:
        raise ptm.PtmError(f"normals: the gain stage's C model takes an LRGB PTM's normals (channels 1), "
                           f"not channels {n.channels}")
    if n.scale_fmt.signed:
        raise ptm.PtmError("normals: the gain stage's C model takes unsigned scale registers (scale_fmt)")
    return [int(n.scale_fmt.bits), int(n.scale_fmt.frac_bits), int(n.quot_frac), int(cfg.gain_frac),
            int(cfg.term_frac), _MODES.index(cfg.term_round), int(cfg.out_bits), int(cfg.out_frac),
            _MODES.index(cfg.out_round)]
