"""What the stages' RTL builders share: the module name, the doc header, and the stage's registers and
texel inputs read from its wire table (rtl_model.STAGES). A stage's golden set names its files by wire
(``<wire>[_<lane>].hex``), so a stage pipeline reads its files by wire (`Pipeline` ``wire_files``)."""

from __future__ import annotations

from .._emit import Pipeline, as_signed

__all__ = ["stage_module_name", "stage_pipeline", "registers", "sx"]


def stage_module_name(cfg) -> str:
    """``ptm_<preset>`` for a stage's preset (``ptm_mip_trn``); any other config ``ptm_<stage>_<hash8>``, as
    the evaluators' (every module name starts with the top's, so two configs sit in one design)."""
    stage = cfg.stage
    for name, p in stage.presets.items():
        if p.config_hash() == cfg.config_hash():
            return "ptm_" + name.replace("-", "_")
    return f"ptm_{stage.name}_{cfg.config_hash()[:8]}"


def stage_pipeline(cfg, summary: str) -> Pipeline:
    stage = cfg.stage
    doc, section = stage.doc
    header = (f"{summary}\nConfig {cfg.name} ({stage.title}, config hash {cfg.config_hash()}): "
              + ", ".join(f"{k}={v}" for k, v in cfg.as_dict().items() if k != "name")
              + f"\nSee {doc} (\"{section}\": the wires) and docs/hdl.md (ports, pipeline, frame loading).")
    return Pipeline(stage_module_name(cfg), header, wire_files=True)


def registers(pipe: Pipeline, cfg, names: list[str], files: dict[str, str] | None = None) -> None:
    """The per-PTM (``ptm_<wire>``) and frame (``frame_<wire>``) registers ``names`` of the wire table,
    loaded with frame_load while no texel is in flight; ``files``: a register's golden-file stem where the
    set does not name it by its wire (the normals set's ``reg_scale``)."""
    w = {x.stage: x for x in cfg.stage.wires(cfg)}
    for name in names:
        x = w[name]
        assert x.when in ("ptm", "frame"), (name, x.when)
        pipe.frame(name, x.bits, x.signed, x.lanes, port=f"{x.when}_{name}", text=str(x.format()), role=x.when,
                   file=(files or {}).get(name))


def sx(x: str, fmt, bits: int) -> str:
    """x (of format ``fmt``) as a signed value of ``bits`` bits: an unsigned one zero-extended by a bit
    first; no cast where it has that width already (strict tools warn of a cast that changes nothing)."""
    y = as_signed(x, fmt.signed)
    return y if fmt.bits + (not fmt.signed) == bits else f"{bits}'({y})"
