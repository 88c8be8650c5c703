"""The one registry of RTL builders: each registers under the name of the architecture (rtl_model.arch)
or stage (rtl_model.STAGES) whose wire table it reads. A stage with no builder says why in its
``no_rtl``; tests/test_registry.py holds the two lists to each other."""

from __future__ import annotations

from typing import Callable

import rtl_model
from rtl_model import ConfigError

__all__ = ["BUILDERS", "CUT_POINTS", "builds", "builder", "cut_points"]

#: Every builder by architecture or stage name: ``builder(cfg) -> Pipeline`` (``builder(cfg, cuts=k)`` where
#: it has cut points).
BUILDERS: dict[str, Callable] = {}

#: A builder's cut points, in the order ``cuts=k`` takes them (the first k): each splits one stage's logic
#: into two register stages, its value unchanged (docs/hdl.md, "Pipeline cuts"); a tuple, or a function of
#: the config giving one.
CUT_POINTS: dict[str, object] = {}


def builds(name: str, cuts=()):
    """Register the decorated function as the RTL builder of architecture or stage ``name``; ``cuts``: the
    stages it can split, first the one whose logic is the deepest (or a function of the config giving them)."""
    if name not in rtl_model.ARCHITECTURES and name not in rtl_model.STAGES:
        raise ValueError(f"no architecture or stage {name!r} to build RTL for")

    def register(fn: Callable) -> Callable:
        if name in BUILDERS:
            raise ValueError(f"{name!r} has a builder already: {BUILDERS[name].__name__}")
        BUILDERS[name] = fn
        CUT_POINTS[name] = cuts if callable(cuts) else tuple(cuts)
        return fn

    return register


def cut_points(cfg) -> tuple[str, ...]:
    """The stages ``cfg``'s builder can split, in the order ``cuts`` takes them."""
    points = CUT_POINTS.get(getattr(cfg, "arch", None) or cfg.stage.name, ())
    return tuple(points(cfg)) if callable(points) else points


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
