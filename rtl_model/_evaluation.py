"""What an evaluation produces, and the per-frame and per-PTM registers it runs on."""

from __future__ import annotations

import dataclasses

import numpy as np

from ._formats import Format

__all__ = ["FrameConstants", "TexelRegisters", "Evaluation"]


@dataclasses.dataclass(frozen=True)
class FrameConstants:
    """Per-frame registers of a frame-light datapath (docs/datapath.md, "Frame constants").

    ``shift`` F; ``weights`` W_i (raw, fraction F); ``bias_constant`` K (with any
    folded rounding offset; for vlsi in product units); ``weight_saturations``
    the weights clamped to their width; ``round_offset`` mmx16's rounding
    constant added before PSRAW (0 elsewhere); ``weight_errors`` the exact
    ``W_i 2^-F - scale_i m_i`` as float64 (the bound's input);
    ``shift_qualified`` False when no shift in the architecture's range met its
    rule and the lowest was taken; ``bias`` the PTM's biases (mmx16 subtracts
    them per texel from two bias registers).
    """

    shift: int
    weights: tuple[int, ...]
    bias_constant: int
    weight_saturations: int
    weight_format: Format
    round_offset: int = 0
    weight_errors: tuple[float, ...] = ()
    shift_qualified: bool = True
    bias: tuple[int, ...] = ()

    def register(self, stage: str):
        """A frame register by its wire's name: ``weight_shift``, ``weights``, ``bias_constant``, ``round_offset``,
        ``bias``."""
        return {"weight_shift": self.shift, "weights": self.weights, "bias_constant": self.bias_constant,
                "round_offset": self.round_offset, "bias": self.bias}[stage]


@dataclasses.dataclass(frozen=True, eq=False)
class TexelRegisters:
    """Per-PTM registers and the quantised per-texel light of a texel-light datapath.

    ``scale`` the scale register (raw, ``scale_fmt``); ``bias`` the biases;
    ``lu``, ``lv`` the light at the datapath's edge (raw, ``light_fmt``, (H, W));
    ``light_saturations`` how many of those values saturated.
    """

    scale: tuple[int, ...]
    bias: tuple[int, ...]
    lu: np.ndarray
    lv: np.ndarray
    light_saturations: int


@dataclasses.dataclass
class Evaluation:
    """One evaluation: the image; every stage's raw integers (with a trace); each
    wire's concrete format for this frame; overflow events per stage; the frame
    constants (frame-light datapaths) or registers (texel-light)."""

    image: np.ndarray | None
    stages: dict[str, np.ndarray]
    formats: dict[str, Format]
    events: dict[str, int]
    frame: FrameConstants | None = None
    registers: TexelRegisters | None = None

    def record(self, name: str, value, events: int = 0, keep: bool = True) -> None:
        """Count ``events`` for stage ``name`` and, with ``keep``, trace its value.

        A traced value must fit its wire's format: a value outside it would be a
        model that disagrees with its own wire table, so it stops here."""
        self.events[name] = self.events.get(name, 0) + int(events)
        if keep:
            fmt = self.formats[name]
            value = np.asarray(value)
            if not fmt.contains(value):
                raise AssertionError(f"stage {name}: values {int(value.min())}..{int(value.max())} are outside its "
                                     f"wire {fmt} ({fmt.min_raw}..{fmt.max_raw})")
            self.stages[name] = value
