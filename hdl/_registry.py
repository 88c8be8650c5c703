"""The one registry of RTL builders: each registers under the name of the architecture (rtl_model.arch)
or stage (rtl_model.STAGES) whose wire table it reads. A stage with no builder says why in its
``no_rtl``; tests/test_registry.py holds the two lists to each other."""

from __future__ import annotations

from typing import Callable

import rtl_model
from rtl_model import ConfigError

__all__ = ["BUILDERS", "builds", "builder"]

#: Every builder by architecture or stage name: ``builder(cfg) -> Pipeline``.
BUILDERS: dict[str, Callable] = {}


def builds(name: str):
    """Register the decorated function as the RTL builder of architecture or stage ``name``."""
    if name not in rtl_model.ARCHITECTURES and name not in rtl_model.STAGES:
        raise ValueError(f"no architecture or stage {name!r} to build RTL for")

    def register(fn: Callable) -> Callable:
        if name in BUILDERS:
            raise ValueError(f"{name!r} has a builder already: {BUILDERS[name].__name__}")
        BUILDERS[name] = fn
        return fn

    return register


def builder(cfg) -> Callable:
    """The builder of a config: by its architecture (evaluation datapaths) or its stage."""
    name = getattr(cfg, "arch", None)
    if name is None:
        stage = cfg.stage if isinstance(cfg, rtl_model.StageConfig) else None
        name = stage.name if stage is not None else type(cfg).__name__
        if stage is not None and name not in BUILDERS:
            raise ConfigError(f"the {stage.title} has no RTL builder: {stage.no_rtl}")
    try:
        return BUILDERS[name]
    except KeyError:
        raise ConfigError(f"no RTL builder for {name!r}") from None
