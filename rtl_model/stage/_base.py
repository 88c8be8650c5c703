"""The protocol of a datapath stage that is not a six-term evaluator (docs/extending.md).

A stage is one object holding everything about one datapath: its config dataclass (a
`StageConfig`) and presets, its wire table (the one place its widths are written), its model run
returning a `StageResult`, its scalar oracle, and where its kernel, RTL and document section are.
What every stage shares is here, once: preset lookup, ``--set`` parsing (nested configs included),
the manifest form of a config, the per-texel bit count, the wire-table check of a traced run.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from typing import Callable

import numpy as np

from .._config import field_types, setting_changes, show_value
from .._errors import ConfigError
from .._exact import dyadic, round_dyadic
from .._float import FloatFormat, FloatRounding, float_format
from .._formats import Format, Overflow, Rounding
from .._wires import Wire

__all__ = ["Stage", "StageBench", "StageConfig", "StageResult", "scale_bias_registers", "tie_residue"]

#: Every stage by its config type (filled as stages are made): nested configs find their stage here.
_BY_CONFIG: dict[type, "Stage"] = {}


class StageConfig:
    """The base of a stage's frozen config dataclass: ``replace`` and the checks its validation uses
    (each refusal names the config and the field)."""

    name: str

    def replace(self, **changes):
        return dataclasses.replace(self, **changes)

    @property
    def stage(self) -> "Stage":
        """The stage this config type belongs to (registered as the stage is made)."""
        return _BY_CONFIG[type(self)]

    def as_dict(self) -> dict:
        """Every field as a golden manifest records it (`Stage.config_dict`)."""
        return self.stage.config_dict(self)

    def config_hash(self) -> str:
        """sha256 (first 16 hex digits) of the fields that shape the arithmetic (not the name), as
        `DatapathConfig.config_hash`: RTL module names, synthesis caches and sweep rows key on it."""
        d = self.as_dict()
        d.pop("name")
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]

    def need(self, ok: bool, field: str, msg: str) -> None:
        if not ok:
            raise ConfigError(f"{self.name}: {msg}", field=field)

    def need_int(self, field: str, lo: int, hi: int) -> None:
        v = getattr(self, field)
        self.need(isinstance(v, int) and not isinstance(v, bool) and lo <= v <= hi, field,
                  f"{field} {v!r} is outside {lo}..{hi}")


@dataclasses.dataclass(frozen=True, eq=False)
class StageResult:
    """One run of a stage, whichever engine ran it.

    ``out``: the stage's output per texel (bytes or words, raw integers); ``events``: saturations
    and other counts by wire (how often each is counted, per texel or per entry, is its wire's
    ``when``); ``stages``: every wire's raw values when traced; ``registers``: the per-PTM, frame
    or entry registers the run used; ``valid``: bool per texel for a stage that flags the texels
    it computes (None elsewhere); ``carry``: wires a later stage takes (the normals' quotients)."""

    out: np.ndarray
    events: dict
    stages: dict = dataclasses.field(default_factory=dict)
    registers: dict = dataclasses.field(default_factory=dict)
    valid: np.ndarray | None = None
    carry: dict = dataclasses.field(default_factory=dict)


@dataclasses.dataclass(frozen=True)
class StageBench:
    """What the benchmark times of a stage's model: ``frame(i)`` runs the i-th frame of the default preset
    (``label``: "numpy model LABEL"; ``bytes``: what a frame moves per texel, at the wires' bytes)."""

    label: str
    bytes: int
    frame: Callable[[int], object]


def scale_bias_registers(cfg_name: str, scale_fmt: Format, scale, bias, count: int
                         ) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """The per-PTM registers of the first ``count`` coefficients: S_i = RND(scale_i 2^frac) exactly
    (refused if it does not fit ``scale_fmt``) and b_i (refused outside 0..255: c - b is s9)."""
    b = tuple(int(x) for x in list(bias)[:count])
    bad = [i for i, x in enumerate(b) if not 0 <= x <= 255]
    if bad:
        raise ConfigError(f"{cfg_name} centres c - b in s9 and needs every bias in 0..255; bias[{bad[0]}] = "
                          f"{b[bad[0]]}", field="bias")
    raw = []
    for i, s in enumerate(list(scale)[:count]):
        r = round_dyadic(dyadic(float(s)), scale_fmt.frac_bits, Rounding.RND)
        if not scale_fmt.min_raw <= r <= scale_fmt.max_raw:
            raise ConfigError(f"{cfg_name}: scale[{i}] = {float(s):g} does not fit scale_fmt {scale_fmt} "
                              f"({scale_fmt.real(scale_fmt.min_raw):g}..{scale_fmt.real(scale_fmt.max_raw):g})",
                              field="scale")
        raw.append(r)
    return tuple(raw), b


class Stage:
    """One datapath stage. Subclasses set the class attributes and implement `wires`, `run` and
    `run_ptm`; `oracle` is the stage's naive scalar oracle (no code shared with `run`)."""

    #: The registry key and the default preset's name ("unknown NAME datapath" in a refusal).
    name: str = ""
    #: What it is called in messages and golden-file headers ("normals datapath").
    title: str = ""
    config_type: type = StageConfig
    presets: dict = {}
    #: The design document and its section heading that the model is the executable form of.
    doc: tuple[str, str] = ("", "")
    #: Its OpenCL source in kernels/ (kernels registers a session for it), or None with ``no_kernel`` saying why.
    kernel: str | None = None
    no_kernel: str = ""
    #: Why it has no RTL builder yet (empty: hdl registers one).
    no_rtl: str = ""
    #: What `run_ptm` takes: "LRGB" (an LRGB PTM), "config" (the kind its config says: the normals'
    #: channels), "palette" (a palettised PTM) or "" (not a PTM).
    takes: str = "LRGB"
    oracle: Callable = staticmethod(lambda *a: None)

    def __init__(self) -> None:
        _BY_CONFIG[self.config_type] = self

    # -- config ------------------------------------------------------------------
    def preset(self, name: str | None = None):
        """A preset by name (the stage's own name when None)."""
        try:
            return self.presets[name or self.name]
        except KeyError:
            raise ConfigError(f"unknown {self.name} datapath {name!r}; choose one of "
                              f"{', '.join(self.presets)}", field="datapath") from None

    def configure(self, name: str | None, settings: list[str]):
        """A preset with ``--set field=value`` strings applied (validated as a whole)."""
        return self.apply_settings(self.preset(name), settings)

    def settable(self) -> list[str]:
        """The fields ``--set`` may change."""
        return [f.name for f in dataclasses.fields(self.config_type) if f.name != "name"]

    def apply_settings(self, cfg, settings: list[str]):
        """``field=value`` on the config's own fields; ``FIELD.SUB=value`` on a nested stage config
        (the gain stage's ``normals.quot_frac=10``)."""
        hints = field_types(self.config_type)
        nested = [k for k in self.settable() if _BY_CONFIG.get(hints[k]) is not None]
        own = [s for s in settings if not any(s.startswith(k + ".") for k in nested)]
        what = f"the {self.title}" + (f" ({', '.join(f'{k}.FIELD sets its {k} datapath' for k in nested)})"
                                      if nested else "")
        changes = setting_changes(own, [k for k in self.settable() if k not in nested],
                                  lambda k, v: _parse_value(hints[k], k, v), what)
        for k in nested:
            prefix = k + "."
            theirs = [s[len(prefix):] for s in settings if s.startswith(prefix)]
            if theirs:
                changes[k] = _BY_CONFIG[hints[k]].apply_settings(getattr(cfg, k), theirs)
        if changes:
            changes["name"] = cfg.name + "+" + ",".join(settings)
        return dataclasses.replace(cfg, **changes)

    def config_dict(self, cfg) -> dict:
        """The config as a golden manifest records it (every field; formats and modes by name)."""
        return {f.name: _show(getattr(cfg, f.name)) for f in dataclasses.fields(cfg)}

    def config_from_dict(self, d: dict):
        """The config a manifest's ``config`` object records; ConfigError, KeyError, TypeError or
        ValueError if it cannot be one."""
        hints = field_types(self.config_type)
        fields = {f.name: _read(hints[f.name], d[f.name]) for f in dataclasses.fields(self.config_type)}
        return self.config_type(**fields)

    # -- wires -------------------------------------------------------------------
    def wires(self, cfg) -> list[Wire]:
        """Every register and wire of the document's table, in order."""
        raise NotImplementedError

    def formats(self, cfg) -> dict[str, Format]:
        return {w.stage: w.format() for w in self.wires(cfg)}

    def bits(self, cfg) -> int:
        """The per-texel wires' bits x lanes, inputs (``in_*``) excluded: the cost a precision study trades
        against error (a ROM or table is counted apart)."""
        return sum(w.bits * w.lanes for w in self.wires(cfg) if w.when == "texel" and not w.stage.startswith("in_"))

    def check_wires(self, cfg, stages: dict) -> None:
        """A traced run's every wire on its format: a model that disagrees with its own table stops here."""
        fmts = self.formats(cfg)
        for name, v in stages.items():
            assert fmts[name].contains(np.asarray(v)), name

    def thresholds(self, cfg, st: dict) -> dict[str, tuple[np.ndarray, list[int]]]:
        """For each rounding step and saturation threshold of the stage: a value computed from ``st`` (traced
        wires of some transactions, each (k,) or (k, lanes)) and the points on and either side of the
        threshold, as `Architecture.thresholds` gives the evaluation datapaths': the cocotb boards'
        coverage bins (hdl._coverage). A KeyError names a wire ``st`` lacks (the design does not observe it)."""
        return {}

    # -- runs --------------------------------------------------------------------
    def run(self, cfg, *inputs, trace: bool = False) -> StageResult:
        """The model on the stage's own inputs (as a testbench drives it)."""
        raise NotImplementedError

    def run_ptm(self, cfg, p, **frame) -> StageResult:
        """The model on a whole PTM (and the frame's parameters), as the command line runs it."""
        raise NotImplementedError

    def bench(self, p, light: Callable[[int], tuple], limit: int, cache: dict) -> StageBench | None:
        """The benchmark's frames on the random LRGB PTM ``p`` (``light(i)``: frame i's light; ``limit``: the
        largest side a slow model is timed at; ``cache``: inputs shared between stages, e.g. the normals'
        quotients), or None where the benchmark does not time this stage."""
        return None


def tie_residue(x: np.ndarray, s: int) -> np.ndarray:
    """How far ``x``'s ``s`` dropped bits sit from the rounding tie (half their LSB), in units of the lowest
    bit: 0 at the tie, -1 and 1 either side (the bins a rounding step's coverage counts). ``s`` >= 1."""
    x = np.asarray(x, dtype=np.int64)
    return (x & ((1 << s) - 1)) - (1 << (s - 1))


def _show(v):
    """A field as a manifest holds it: a nested stage config as its dict, the rest as `DatapathConfig.as_dict`
    shows a field (formats and modes by name)."""
    if isinstance(v, StageConfig):
        return _BY_CONFIG[type(v)].config_dict(v)
    return show_value(v)


def _read(hint, v):
    if hint is Rounding:
        return Rounding[v]
    if hint is Overflow:
        return Overflow[v]
    if hint is Format:
        return Format.parse(v)
    if hint is FloatFormat:
        return float_format(v)
    if hint is FloatRounding:
        return FloatRounding[v]
    if hint in _BY_CONFIG:
        return _BY_CONFIG[hint].config_from_dict(v)
    if hint is int:
        return int(v)
    return str(v)


def _parse_value(hint, key: str, text: str):
    """A ``--set`` value by the field's type: a rounding mode, a format, text, or an integer."""
    try:
        if hint is Rounding:
            return Rounding.parse(text)
        if hint is Overflow:
            return Overflow.parse(text)
        if hint is Format:
            return Format.parse(text)
        if hint is FloatFormat:
            return float_format(text)
    except ConfigError as e:  # the value's own complaint, under the field's name
        raise ConfigError(f"--set {key}={text!r}: {e.detail}", field=key) from None
    if hint is FloatRounding:
        try:
            return FloatRounding[text.strip().upper()]
        except KeyError:
            raise ConfigError(f"--set {key}={text!r}: a float rounding direction is one of "
                              f"{', '.join(m.name for m in FloatRounding)}", field=key) from None
    if hint is str:
        return text
    try:
        return int(text)
    except ValueError:
        raise ConfigError(f"--set {key}={text!r}: not an integer", field=key) from None
