"""One module per datapath architecture, behind the `Architecture` interface (`_base`).

Each module holds its architecture's fixed config fields, wire table, frame
constants (or per-PTM registers) with their rules and refusals, stages, fast
path, error bound, and what the kernel and golden rooms need from it. The
registry below is the only list of architectures: presets, the config's
validation, the kernels' build and the golden generator all read it. Adding a
datapath is adding a module here (and its kernel header in kernels/).
"""

from __future__ import annotations

from .._errors import ConfigError
from ._base import Architecture, FrameArchitecture, OutputError
from .mmx import MMX
from .mmx16 import MMX16
from .mmx_wide import MMX_WIDE
from .vlsi import VLSI
from .vlsi_texel import VLSI_TEXEL

__all__ = ["ARCHITECTURES", "Architecture", "FrameArchitecture", "OutputError", "architecture"]

#: Every architecture by name, in the order presets are listed.
ARCHITECTURES: dict[str, Architecture] = {a.name: a for a in (MMX, MMX_WIDE, MMX16, VLSI, VLSI_TEXEL)}


def architecture(cfg_or_name) -> Architecture:
    """The architecture of a config (or by name)."""
    name = getattr(cfg_or_name, "arch", cfg_or_name)
    try:
        return ARCHITECTURES[name]
    except KeyError:
        raise ConfigError(f"arch {name!r} is not one of {', '.join(ARCHITECTURES)}") from None
