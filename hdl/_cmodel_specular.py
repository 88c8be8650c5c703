"""The specular unit's C model parameters (hdl/cmodel/stage_specular.c, docs/reflectance.md, "Fixed
point: the specular unit"): the fields that set its wires' formats and roundings, as integers.

Of the nested normals config only ``quot_frac`` (F: u0, v0 are s(F + 2).F, z is u(F + 1).F) reaches
the unit; the normals datapath's other fields change the golden set's values, not the unit's wires.
"""

from __future__ import annotations

import ptm
import rtl_model

__all__ = ["c_params"]

_POWERS = ("table", "squaring")


def c_params(cfg) -> list[int]:
    """[F, FH, D, dot_round, power (0 table, 1 squaring), k, P, pow_round, FK], roundings as
    rtl_model.Rounding's index."""
    modes = list(rtl_model.Rounding)
    if cfg.power not in _POWERS:
        raise ptm.PtmError(f"the specular C model has no power {cfg.power!r} (it has {', '.join(_POWERS)})",
                           field="power")
    if cfg.normals.channels != 1:
        raise ptm.PtmError("the specular C model takes an LRGB PTM's normals (channels 1)", field="normals")
    return [cfg.normals.quot_frac, cfg.half_frac, cfg.dot_frac, modes.index(cfg.dot_round),
            _POWERS.index(cfg.power), cfg.table_bits, cfg.pow_frac, modes.index(cfg.pow_round), cfg.coef_frac]
