"""The entry points: evaluate a PTM on a datapath, by its architecture's stage model or fast path."""

from __future__ import annotations

import numpy as np

import ptm as ptm_mod
from ._errors import ConfigError
from ._evaluation import Evaluation, FrameConstants
from .arch import FrameArchitecture, architecture

__all__ = ["frame_constants", "prepare", "run", "evaluate"]


def frame_constants(cfg, scale, bias, lu: float, lv: float) -> FrameConstants:
    """Weights, shift and bias constant of a frame-light datapath for one frame (refusals raised here)."""
    arch = architecture(cfg)
    if not isinstance(arch, FrameArchitecture):
        raise ConfigError(f"{cfg.name} takes its light per texel; it has no frame constants")
    return arch.frame_constants(cfg, scale, bias, float(lu), float(lv))


def prepare(cfg, p: ptm_mod.Ptm, light):
    """The frame constants (frame-light) or registers (texel-light) ``cfg`` runs ``p`` on under
    ``light``; raises ConfigError where any engine would refuse."""
    lu, lv, per_texel = ptm_mod.parse_light(p, light)
    return architecture(cfg).prepare(cfg, p.scale, p.bias, lu, lv, per_texel, (p.height, p.width))


def run(p: ptm_mod.Ptm, light, cfg, trace: bool = False, fast: bool = True) -> Evaluation:
    """Evaluate ``p`` under ``light`` on datapath ``cfg``; see `Evaluation`.

    Without ``trace``, architectures with a fast path take it (bit-exact with the
    stage model, events included); ``fast=False`` forces the stage model (for
    testing the two against each other)."""
    arch = architecture(cfg)
    consts = prepare(cfg, p, light)
    frame = consts if isinstance(consts, FrameConstants) else None
    ev = Evaluation(image=None, stages={}, formats=arch.formats(cfg, frame.shift if frame else None), events={},
                    frame=frame, registers=None if frame else consts)
    if frame is not None:
        ev.events["weights"] = frame.weight_saturations
    if fast and not trace:
        result = arch.fast(cfg, p.coeffs, p.rgb, consts)
        if result is not None:
            image, events = result
            for k, v in events.items():
                ev.events[k] = ev.events.get(k, 0) + v
            if frame is None:
                ev.events["light"] = consts.light_saturations
            ev.image = image
            return ev
    c = p.coeffs.astype(np.int64)
    rgb = None if p.rgb is None else p.rgb.astype(np.int64)
    out = arch.stages(cfg, c, rgb, consts, ev, trace)
    ev.image = out.astype(np.uint8)
    return ev


def evaluate(p: ptm_mod.Ptm, light, cfg, trace: bool = False):
    """The uint8 (H, W, 3) image; with ``trace=True``, ``(image, Evaluation)``."""
    ev = run(p, light, cfg, trace)
    return (ev.image, ev) if trace else ev.image
