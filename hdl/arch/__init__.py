"""One RTL builder per architecture, reading the architecture's wire table (rtl_model.arch); each
registers itself in the one registry (`hdl._registry.BUILDERS`) as its module is imported."""

from __future__ import annotations

from . import mmx, mmx16, vlsi, vlsi_texel  # noqa: F401  (each registers its builders)
from .._registry import BUILDERS, builder

__all__ = ["BUILDERS", "builder"]
