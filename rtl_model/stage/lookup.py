"""The palette lookup datapaths (docs/palettes.md, "The lookup datapaths").

Under a frame light, a palettised PTM's luminance depends only on a texel's table entry, so a
frame-light datapath (its base: mmx, mmx-wide, mmx16 or vlsi) runs its luminance stages once per
entry per frame, K evaluations filling a K-entry luminance RAM (``lum_table``), and each texel
only reads its entry's luminance by its 8-bit index (``lum_lookup``) and runs the base's colour
stage with its own colour (`PTM_FORMAT_PTM_LUT`). With the colour in the table
(`PTM_FORMAT_PTM_C_LUT`) the colour stage runs per entry too (``out_table``) and a texel is one
read of three bytes.

An RGB PTM's texel has no colour stage (each channel's luminance is its output byte), so every
stage runs per table polynomial and a texel only reads: with the colour per texel, one table of
K polynomials and three indices per texel (``out_table`` one byte per entry); with the colour in
the table, K entries of three polynomials and one index (``out_table`` three bytes per entry).

The image is the base datapath's on the expanded PTM, bit for bit (tested against the stage
model and the scalar oracle). Events differ in what they count: a luminance stage's overflow is
counted once per table entry (it happens once per entry in this hardware), the colour stage's
once per texel as in the base; C_LUT counts everything per entry.
"""

from __future__ import annotations

import dataclasses

import numpy as np

import ptm as ptm_mod
from .._config import PRESETS, DatapathConfig, apply_settings
from .._errors import ConfigError
from .._evaluation import Evaluation
from .._fast import map_chunks
from .._formats import Format
from .._wires import Wire, wire
from ..arch import FrameArchitecture, architecture
from ._base import Stage, StageConfig, StageResult

__all__ = ["LookupConfig", "LOOKUP_PRESETS", "LOOKUP", "LookupStage", "lookup_wires", "run_lookup", "oracle_texel",
           "entry_wire_names", "split_events"]

U8 = Format.u(8)
_CHUNK = 1 << 18  # texels per chunk of the per-texel half (the frame-light fast paths' size)


@dataclasses.dataclass(frozen=True)
class LookupConfig(StageConfig):
    """``base``: the frame-light datapath whose luminance fills the table and whose colour stage runs
    per texel; ``name`` defaults to the base's name with ``-lut``."""

    base: DatapathConfig
    name: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.base, DatapathConfig):
            raise ConfigError(f"base must be a DatapathConfig, got {type(self.base).__name__}", field="base")
        if not isinstance(architecture(self.base), FrameArchitecture):
            raise ConfigError(f"{self.base.name}: a palette lookup needs a frame-light datapath (the light constant "
                              "over the frame, so an entry's luminance is the same for every texel using it); "
                              f"{self.base.arch} takes its light per texel", field="base")
        if not self.name:
            object.__setattr__(self, "name", f"{self.base.name}-lut")


#: One lookup preset per frame-light preset: ``mmx-lut``, ``mmx-wide-lut``, ``mmx16-lut``, ``vlsi-lut``.
LOOKUP_PRESETS: dict[str, LookupConfig] = {
    f"{name}-lut": LookupConfig(cfg) for name, cfg in PRESETS.items() if isinstance(architecture(cfg), FrameArchitecture)}


def entry_wire_names(cfg: LookupConfig, colour_in_table: bool, rgb: bool = False) -> list[str]:
    """The base's per-texel wires that run once per table entry: up to and including the luminance
    wire (LUT), or all of them (C_LUT, where the base's ``out`` is called ``entry_out`` so that ``out``
    stays the texel's output). An RGB PTM's (``rgb``): all but the colour stage's, in both forms."""
    arch = architecture(cfg.base)
    texel = [w.stage for w in arch.wires(cfg.base) if w.when == "texel" and not (rgb and w.lrgb_only)]
    return texel if colour_in_table or rgb else texel[: texel.index(arch.lum_stage) + 1]


def _entry_name(stage: str) -> str:
    return "entry_out" if stage == "out" else stage


def lookup_wires(cfg: LookupConfig, colour_in_table: bool, rgb: bool = False) -> list[Wire]:
    """The wire table: the base's frame registers; the palette (a per-PTM register file); the base's
    luminance wires, now per entry (``when="entry"``); the tables they fill; then per texel the
    index, the looked-up value and (LUT) the base's colour wires. ``rgb``: an RGB PTM's palette, whose
    entry wires run per table polynomial (three per entry in the C_LUT form)."""
    arch = architecture(cfg.base)
    base = arch.wires(cfg.base)
    entry = set(entry_wire_names(cfg, colour_in_table, rgb))
    lum = next(w for w in base if w.stage == arch.lum_stage)
    out = [w for w in base if w.when == "frame"]
    if rgb:
        out.append(wire("table", "ptm", U8, rounding="-", lanes=18 if colour_in_table else 6,
                        note="K entries x R, G, B's a0..a5" if colour_in_table else "K polynomials a0..a5"))
        per_entry = 3 if colour_in_table else 1  # an entry of three polynomials: R's lanes, then G's, then B's
        base = [arch.rgb_out_wire(cfg.base) if w.stage == "out" else w for w in base]  # not the colour stage's
        out += [dataclasses.replace(w, stage=_entry_name(w.stage), when="entry", lanes=per_entry * w.lanes,
                                    note=(w.note + " (R's lanes, then G's, B's)").strip() if colour_in_table
                                    else w.note)
                for w in base if w.stage in entry]
        out += [wire("out_table", "frame", U8, rounding="-", lanes=3 if colour_in_table else 1,
                     note="K entries x R, G, B: the entries' output bytes" if colour_in_table
                     else "K entries: each polynomial's output byte"),
                wire("index", "texel", U8, rounding="-", lanes=1 if colour_in_table else 3,
                     note="(0..K-1)" if colour_in_table else "(0..K-1) per channel R, G, B"),
                wire("out", "texel", U8, overflow="cannot", lanes=3,
                     rounding="read out_table[index]" if colour_in_table else "read out_table[index_c] per channel")]
        return out
    out.append(wire("table", "ptm", U8, rounding="-", note="K entries x a0..a5 (the palette, per PTM)", lanes=6))
    if colour_in_table:
        out.append(wire("table_colour", "ptm", U8, rounding="-", note="K entries x R, G, B", lanes=3))
    out += [dataclasses.replace(w, stage=_entry_name(w.stage), when="entry") for w in base if w.stage in entry]
    if colour_in_table:
        out += [wire("out_table", "frame", U8, rounding="-", note="K entries x R, G, B: the entries' output bytes",
                     lanes=3),
                wire("index", "texel", U8, rounding="-", note="(0..K-1)"),
                wire("out", "texel", U8, rounding="read out_table[index]", overflow="cannot", lanes=3)]
        return out
    out.append(dataclasses.replace(lum, stage="lum_table", when="frame", rounding="-", overflow="-",
                                   note=(lum.note + " K entries: the luminance RAM").strip()))
    out.append(wire("index", "texel", U8, rounding="-", note="(0..K-1)"))
    out.append(dataclasses.replace(lum, stage="lum_lookup", rounding="read lum_table[index]", overflow="cannot"))
    out += [w for w in base if w.when == "texel" and w.stage not in entry]  # the colour stage
    return out


def _palette(p: ptm_mod.Ptm) -> ptm_mod.Palette:
    if p.palette is None:
        raise ConfigError("a lookup datapath evaluates a palettised PTM (ptmsim palettise, or a PTM_LUT / "
                          "PTM_C_LUT file); this PTM has no palette", field="palette")
    return p.palette


def run_lookup(p: ptm_mod.Ptm, light, cfg: LookupConfig, trace: bool = False, fast: bool = True) -> StageResult:
    """Evaluate palettised ``p`` under a frame light: ``out`` uint8 (H, W, 3); ``registers`` {"frame": the
    base's frame constants, "formats": each wire's concrete format this frame, "entries": the per-entry
    wires, (K, ...) each, with ``lum_table`` (LUT) or ``out_table`` (C_LUT)}; ``stages`` the per-texel
    wires (traced: ``index``, ``lum_lookup`` and the colour wires, or ``out``); ``events`` the per-entry
    overflows (``weights``: the frame's saturated weights), then the per-texel ones (LUT's colour stage):
    `split_events` tells them apart by the wire table. Without ``trace`` the per-texel colour stage runs
    by the base's fast colour stage (bit-exact with the stage model, events included, tested);
    ``fast=False`` forces the stage model."""
    pal = _palette(p)
    lu, lv, per_texel = ptm_mod.parse_light(p, light)
    if per_texel:
        raise ConfigError(f"{cfg.name} is a frame-light datapath: give one (lu, lv)", field="light")
    base, arch = cfg.base, architecture(cfg.base)
    fc = arch.frame_constants(base, p.scale, p.bias, float(lu), float(lv))
    formats = arch.formats(base, fc.shift)
    if pal.kind == "RGB":
        return _run_rgb(cfg, pal, fc, formats, trace)
    in_table = pal.colour_in_table
    names = entry_wire_names(cfg, in_table)
    # The K entries through the base's stages (an LUT's entries meet a zero colour: only their
    # luminance wires are kept, and only those wires' events).
    colour = pal.colour if in_table else np.zeros((pal.entries, 3), np.uint8)
    ev_e = Evaluation(image=None, stages={}, formats=dict(formats), events={}, frame=fc)
    out_entries = arch.stages(base, pal.table.astype(np.int64), colour.astype(np.int64), fc, ev_e, True)
    entry_stages = {_entry_name(k): ev_e.stages[k] for k in names}
    entry_events = {_entry_name(k): ev_e.events.get(k, 0) for k in names}
    entry_events["weights"] = fc.weight_saturations
    formats.update({w.stage: w.format(fc.shift) for w in lookup_wires(cfg, in_table) if w.stage not in formats})
    index = pal.index
    if in_table:
        out_table = out_entries.astype(np.uint8)
        entry_stages["out_table"] = out_table
        image = _read_out_table(out_table, index)
        stages = {"index": index.astype(np.int64), "out": image.astype(np.int64)} if trace else {}
        return _result(image, fc, formats, entry_stages, entry_events, stages, {})
    lum_table = entry_stages[arch.lum_stage]
    entry_stages["lum_table"] = lum_table
    if fast and not trace:
        image, counted = _fast_colour(cfg, arch, lum_table, index, p.rgb)
        events = {w.stage: counted.get(w.stage, 0) for w in lookup_wires(cfg, False) if w.when == "texel"
                  and w.stage not in ("index", "lum_lookup")}
        return _result(image, fc, formats, entry_stages, entry_events, {}, events)
    ev_t = Evaluation(image=None, stages={}, formats=formats, events={}, frame=fc)
    ev_t.record("index", index.astype(np.int64), keep=trace)
    lum = lum_table[index]
    ev_t.record("lum_lookup", lum, keep=trace)
    out = arch.colour_stages(base, lum, p.rgb.astype(np.int64), fc, ev_t, trace)
    events = {k: v for k, v in ev_t.events.items() if k not in ("index", "lum_lookup")}
    return _result(out.astype(np.uint8), fc, formats, entry_stages, entry_events, ev_t.stages, events)


def _run_rgb(cfg: LookupConfig, pal, fc, formats, trace: bool) -> StageResult:
    """An RGB PTM's palette: the base's stages on each table polynomial (a one-channel RGB texel: the
    base's RGB output is each channel's luminance as a byte), then per texel only reads."""
    base, arch, in_table = cfg.base, architecture(cfg.base), pal.colour_in_table
    names = entry_wire_names(cfg, in_table, rgb=True)
    ev_e = Evaluation(image=None, stages={}, formats=dict(formats), events={}, frame=fc)
    polys = pal.polynomials.astype(np.int64)[:, None, :]  # (M, 1, 6): M one-channel texels
    out_poly = arch.stages(base, polys, None, fc, ev_e, True)[:, 0].astype(np.uint8)
    per_entry = (pal.entries, 3) if in_table else (pal.entries,)
    entry_stages = {_entry_name(k): ev_e.stages[k][:, 0].reshape(per_entry + ev_e.stages[k].shape[2:])
                    for k in names}
    entry_events = {_entry_name(k): ev_e.events.get(k, 0) for k in names}
    entry_events["weights"] = fc.weight_saturations
    out_table = out_poly.reshape(per_entry)
    entry_stages["out_table"] = out_table
    formats.update({w.stage: w.format(fc.shift) for w in lookup_wires(cfg, in_table, True) if w.stage not in formats})
    image = _read_out_table(out_table, pal.index) if in_table else np.take(out_table, pal.index)
    stages = {"index": pal.index.astype(np.int64), "out": image.astype(np.int64)} if trace else {}
    return _result(image, fc, formats, entry_stages, entry_events, stages, {})


def _result(image, fc, formats, entry_stages, entry_events, stages, events) -> StageResult:
    # the entry wires and the texel wires have distinct names (C_LUT's entry "out" is "entry_out")
    assert not entry_events.keys() & events.keys()
    return StageResult(image, {**entry_events, **events}, stages,
                       {"frame": fc, "formats": formats, "entries": entry_stages})


def split_events(cfg: LookupConfig, colour_in_table: bool, events: dict, rgb: bool = False) -> tuple[dict, dict]:
    """A lookup run's events as (counted once per table entry or frame, counted per texel), by each
    wire's ``when`` in the form's wire table (dict order kept)."""
    texel = {w.stage for w in lookup_wires(cfg, colour_in_table, rgb) if w.when == "texel"}
    return ({k: v for k, v in events.items() if k not in texel}, {k: v for k, v in events.items() if k in texel})


def _read_out_table(out_table: np.ndarray, index: np.ndarray) -> np.ndarray:
    """``out_table[index]`` (H, W, 3), each entry's three bytes read as one uint32 (a fourth byte of
    padding), in chunks on every core: 3-4x faster than fancy indexing on a length-3 axis."""
    words = np.zeros((out_table.shape[0], 4), np.uint8)
    words[:, :3] = out_table
    words = words.view("<u4").reshape(-1)
    n = index.size
    idx = index.reshape(-1)
    out = np.empty((n, 3), np.uint8)

    def chunk(s: int, e: int) -> dict:
        out[s:e] = np.take(words, idx[s:e]).view(np.uint8).reshape(-1, 4)[:, :3]
        return {}

    map_chunks(n, chunk, _CHUNK)
    return out.reshape(index.shape + (3,))


def _fast_colour(cfg, arch, lum_table, index, rgb) -> tuple[np.ndarray, dict[str, int]]:
    """The per-texel half by the base's fast colour stage, in chunks on every core: each texel's
    luminance read from the table, then `fast_colour_stages` (tested against `colour_stages`)."""
    n = index.size
    idx, rgb_flat = index.reshape(-1), rgb.reshape(-1, 3)
    out = np.empty((n, 3), np.uint8)

    def chunk(s: int, e: int) -> dict:
        return arch.fast_colour_stages(cfg.base, np.take(lum_table, idx[s:e]), rgb_flat[s:e], out[s:e])

    return out.reshape(rgb.shape), map_chunks(n, chunk, _CHUNK)


def oracle_texel(cfg: LookupConfig, p: ptm_mod.Ptm, y: int, x: int, light) -> dict:
    """Texel (y, x) from the document's naive scalar oracle (rtl_model._scalar, no code shared with
    the stage models): its entry's luminance evaluated alone, then the colour stage with the texel's
    colour (LUT) or the entry's (C_LUT); {"index", "out", and the scalar oracle's stages}."""
    from .._scalar import texel_stages

    pal = _palette(p)
    if pal.kind == "RGB":  # each channel's polynomial from its entry, evaluated alone
        ix = pal.index[y, x]
        polys = ([pal.table[int(ix), c] for c in range(3)] if pal.colour_in_table
                 else [pal.table[int(ix[c])] for c in range(3)])
        st = texel_stages(cfg.base, [[int(v) for v in q] for q in polys], None, p.scale, p.bias, light)
        st["index"] = int(ix) if pal.colour_in_table else [int(v) for v in ix]
        return st
    e = int(pal.index[y, x])
    colour = pal.colour[e] if pal.colour_in_table else p.rgb[y, x]
    st = texel_stages(cfg.base, [int(v) for v in pal.table[e]], [int(v) for v in colour], p.scale, p.bias, light)
    st["index"] = e
    return st


class LookupStage(Stage):
    """A frame-light datapath (its base) on a palettised PTM: the luminance stages once per table entry
    per frame, one lookup and the colour stage per texel (or, colour in the table, one read)."""

    name, title, config_type, presets = "lookup", "palette lookup datapath", LookupConfig, LOOKUP_PRESETS
    doc = ("docs/palettes.md", "The lookup datapaths")
    kernel, takes = "ptm_palette.cl", "palette"
    oracle = staticmethod(oracle_texel)

    def preset(self, name: str | None = None):
        return super().preset(name or "mmx-lut")

    def settable(self) -> list[str]:
        return [f.name for f in dataclasses.fields(DatapathConfig) if f.name != "arch"]

    def apply_settings(self, cfg: LookupConfig, settings: list[str]) -> LookupConfig:
        """``--set field=value`` applied to the base datapath (the lookup adds no fields of its own)."""
        if not settings:
            return cfg
        return LookupConfig(apply_settings(cfg.base, settings), name=cfg.name + "+" + ",".join(settings))

    def config_dict(self, cfg: LookupConfig) -> dict:
        """The base datapath's config (a manifest's ``datapath`` names the lookup)."""
        return cfg.base.as_dict()

    def config_from_dict(self, d: dict, name: str = "") -> LookupConfig:
        return LookupConfig(DatapathConfig.from_dict(d), name=name)

    def wires(self, cfg: LookupConfig, colour_in_table: bool = False, rgb: bool = False) -> list[Wire]:
        return lookup_wires(cfg, colour_in_table, rgb)

    def bits(self, cfg: LookupConfig) -> int:
        return sum(w.bits * w.lanes for w in lookup_wires(cfg, False) if w.when == "texel")

    def run(self, cfg: LookupConfig, p, light, trace: bool = False) -> StageResult:
        return run_lookup(p, light, cfg, trace)

    def run_ptm(self, cfg: LookupConfig, p, light) -> StageResult:
        return run_lookup(p, light, cfg)


LOOKUP = LookupStage()
