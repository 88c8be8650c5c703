"""One RTL builder per architecture, reading the architecture's wire table (rtl_model.arch)."""

from __future__ import annotations

from rtl_model import ConfigError

from .mmx import build_mmx, build_mmx_wide
from .mmx16 import build_mmx16
from .vlsi import build_vlsi
from .vlsi_texel import build_vlsi_texel

__all__ = ["BUILDERS", "builder"]

#: The builder of each architecture, by rtl_model.arch name.
BUILDERS = {"mmx": build_mmx, "mmx-wide": build_mmx_wide, "mmx16": build_mmx16, "vlsi": build_vlsi,
            "vlsi-texel": build_vlsi_texel}


def builder(cfg):
    try:
        return BUILDERS[cfg.arch]
    except KeyError:
        raise ConfigError(f"no RTL builder for arch {cfg.arch!r}") from None
