"""One RTL builder per datapath stage that has one (rtl_model.STAGES), reading the stage's wire table;
each registers itself in the one registry (`hdl._registry.BUILDERS`) as its module is imported. A stage
without one says why in its ``no_rtl``."""

from __future__ import annotations

from . import gain, lookup, mip, normals, specular  # noqa: F401  (each registers its builder)

__all__: list[str] = []
