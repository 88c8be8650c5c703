"""What the RTL builders share: module names, texel inputs and frame registers from the wire table."""

from __future__ import annotations

from rtl_model import PRESETS, Format, preset, wire_table

from .._emit import Pipeline

__all__ = ["U8", "module_name", "wires", "coefficient_inputs", "frame_registers", "doc_header", "narrowed_stage"]

U8 = Format.u(8)


def module_name(cfg) -> str:
    """``ptm_<arch>`` for an architecture's preset; any other config adds the first 8 hex digits of its
    config hash, so two configs' RTL can sit in one design (every module name starts with the top's)."""
    base = "ptm_" + cfg.arch.replace("-", "_")
    if cfg.arch in PRESETS and preset(cfg.arch).config_hash() == cfg.config_hash():
        return base
    return f"{base}_{cfg.config_hash()[:8]}"


def wires(cfg) -> dict:
    return {w.stage: w for w in wire_table(cfg)}


def doc_header(cfg, summary: str) -> str:
    return (f"{summary}\nConfig {cfg.name} (arch {cfg.arch}, config hash {cfg.config_hash()}): "
            + ", ".join(f"{k}={v}" for k, v in cfg.as_dict().items() if k not in ("name", "arch"))
            + "\nSee docs/datapath.md (the wires) and docs/hdl.md (ports, pipeline, frame loading).")


def coefficient_inputs(pipe: Pipeline) -> None:
    pipe.input("coeff", U8, 6, port="in_coeff")
    pipe.input("rgb", U8, 3, port="in_rgb")


def frame_registers(pipe: Pipeline, cfg) -> None:
    """Every frame register of the wire table, as the golden files name it (frame_<stage>[_<lane>])."""
    for w in wire_table(cfg):
        if w.when == "frame":
            pipe.frame(w.stage, w.bits, w.signed, w.lanes, text=w.text)


def narrowed_stage(pipe: Pipeline, name: str, fmt, lanes: int, exact: Format, inner, narrow: str, cut: bool,
                   text: str = "") -> None:
    """Stage ``name`` = ``narrow``(inner) per lane, ``inner(ref)`` the exact values (products, sums) of
    format ``exact``; with ``cut`` the exact values are a register stage of their own (``<name>_exact``,
    no port) and the narrowing (rounding, saturation) the next: the multiplier's output meets a register."""
    if not cut:
        pipe.stage(name, fmt, lanes, lambda r: [f"{narrow}({e})" for e in inner(r)], text=text)
        return
    pipe.stage(f"{name}_exact", exact, lanes, inner, observe=False)
    pipe.stage(name, fmt, lanes, lambda r: [f"{narrow}({r(f'{name}_exact', i)})" for i in range(lanes)], text=text)
