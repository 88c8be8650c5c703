"""Functional coverage of the cocotb boards (cocotb-coverage): which rounding ties and saturation
thresholds the checked transactions reached.

The bins are the datapath's own thresholds (`Architecture.thresholds`, the points the golden sets'
threshold cases aim at: a rounding tie and one LSB either side, a saturation limit and its
neighbours), sampled on the expected value of every stage of every transaction a board compared,
one frame's transactions at a time (a wire whose binary point moves with the frame takes that
frame's format). A board samples what it drove, so a bin it never hit is stimulus the design was
not checked on. A stage's design takes its stage's thresholds (`Stage.thresholds`: the normals' quotient
rounding and saturation and the disk's edge, the gain stage's term and output rounding and saturation,
the specular unit's N.H rounding and clamps and its output's, the byte mip's tie), sampled the same way
on the wires its observation ports carry.
"""

from __future__ import annotations

import types

import numpy as np

import rtl_model
from rtl_model.stage import StageConfig

__all__ = ["Coverage"]


class Coverage:
    """The thresholds of ``cfg`` as cocotb-coverage cover points named ``<board>.<threshold>``; `sample`
    one checked transaction, `flush` at the end of each frame (and of the board), `result` the hits."""

    def __init__(self, cfg, port_map: dict, board: str):
        from cocotb_coverage.coverage import coverage_db

        self.cfg = cfg
        self.arch = rtl_model.architecture(cfg) if isinstance(cfg, rtl_model.DatapathConfig) else None
        self.stage = cfg.stage if isinstance(cfg, StageConfig) else None
        self.board = board
        self.db = coverage_db
        self.ports = [(p["name"], p["stage"], p["lane"]) for p in port_map["ports"] if p["role"] == "expected"]
        self.lanes: dict[str, int] = {}
        for _, stage, lane in self.ports:
            self.lanes[stage] = max(self.lanes.get(stage, 0), lane + 1)
        self.points: dict[str, object] = {}  # threshold name -> its sampling function
        self.bins: dict[str, list[int]] = {}
        self.unobserved: set[str] = set()
        self.pending: list[dict] = []
        self.shift: int | None = None

    def sample(self, frame: dict, expected: dict) -> None:
        """One transaction the board compared: its frame registers and every expected stage value."""
        shift = frame.get("frame_weight_shift")
        # a new frame's format, or (a stage's, whose formats are the config's) a batch's worth held
        if self.pending and (shift != self.shift or (self.stage is not None and len(self.pending) >= 4096)):
            self.flush()
        self.shift = shift
        self.pending.append(expected)

    def flush(self) -> None:
        """Sample the pending transactions (one frame's) into the cover points."""
        if not self.pending or (self.arch is None and self.stage is None):
            self.pending = []
            return
        if self.stage is not None:
            self._sample(self._stage_thresholds())
            self.pending = []
            return
        k = len(self.pending)
        stages = {}
        for stage, lanes in self.lanes.items():
            cols = [[t[name] for t in self.pending] for name, s, _ in self.ports if s == stage]
            a = np.array(cols, dtype=np.int64).T  # (k, lanes)
            stages[stage] = a.reshape(1, k) if lanes == 1 else a.reshape(1, k, lanes)
        ev = types.SimpleNamespace(stages=stages, formats=self.arch.formats(self.cfg, self.shift),
                                   frame=types.SimpleNamespace(shift=self.shift))
        try:
            thresholds = self.arch.thresholds(self.cfg, ev)
        except KeyError as e:  # a stage the design does not observe: its thresholds cannot be sampled
            self.unobserved.add(str(e.args[0]))
            thresholds = {}
        self._sample(thresholds)
        self.pending = []

    def _stage_thresholds(self) -> dict:
        """A stage design's pending transactions as its traced wires ((k,) or (k, lanes)), into its thresholds."""
        st = {}
        for stage, lanes in self.lanes.items():
            cols = [[t[name] for t in self.pending] for name, s, _ in self.ports if s == stage]
            a = np.array(cols, dtype=np.int64).T  # (k, lanes)
            st[stage] = a[:, 0] if lanes == 1 else a
        try:
            return self.stage.thresholds(self.cfg, st)
        except KeyError as e:  # a wire the design does not observe
            self.unobserved.add(str(e.args[0]))
            return {}

    def _sample(self, thresholds: dict) -> None:
        for name, (values, points) in thresholds.items():
            fn = self._point(name, [int(p) for p in points])
            for v in np.asarray(values).reshape(-1):
                fn(int(v))

    def _point(self, name: str, points: list[int]):
        if name not in self.points:
            from cocotb_coverage.coverage import CoverPoint

            key = f"{self.board}.{name.replace('.', ',')}"  # a dot would start a level of the hierarchy
            self.points[name] = CoverPoint(key, xf=lambda v: v, bins=points,
                                           bins_labels=[str(p) for p in points])(lambda v: None)
            self.bins[name] = points
        return self.points[name]

    def result(self) -> dict:
        """{threshold: {point: hits}}, and the thresholds no observation port allowed to sample."""
        self.flush()
        out = {}
        for name in self.points:
            item = self.db[f"{self.board}.{name.replace('.', ',')}"]
            hits = item.detailed_coverage
            out[name] = {str(p): int(hits.get(str(p), 0)) for p in self.bins[name]}
        return {"bins": out, "unobserved": sorted(self.unobserved)}
