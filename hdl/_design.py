"""A generated datapath: its SystemVerilog, ports and latency, written beside a port map."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import ptm
import rtl_model

from ._emit import Port
from ._registry import cut_points
from .arch import builder

__all__ = ["Design", "generate", "write_design"]


@dataclasses.dataclass(frozen=True)
class Design:
    """``sv``: the top module's SystemVerilog; ``ports``: every port with its role, stage, lane and
    latency (the cycle after input at which an exp_* port holds its texel's value)."""

    cfg: rtl_model.DatapathConfig | rtl_model.StageConfig
    top: str
    sv: str
    ports: tuple[Port, ...]
    latency: int
    flow_control: bool = False
    tables: tuple = ()  # the RAMs written per frame (`hdl._emit.Table`), where the datapath has one
    frame_reads: tuple = ()  # (stage, cycle, frame registers and tables read): `Pipeline.frame_reads`
    # a two-phase design's first phase (the palette lookups: K entries per frame through the base's stages
    # fill the tables, then texels): its pipeline's latency; 0 for a one-phase design
    entry_latency: int = 0

    def port_map(self) -> dict:
        pm = {"top": self.top, "latency": self.latency, "datapath": self.cfg.name, "config": self.cfg.as_dict(),
              "config_hash": self.cfg.config_hash(),
              "ports": [dataclasses.asdict(p) for p in self.ports]}
        if self.flow_control:
            pm["flow_control"] = True
        if self.entry_latency:
            pm["entry_latency"] = self.entry_latency
        if self.tables:
            pm["tables"] = [dataclasses.asdict(t) | {"we": t.we, "addr": t.addr, "data": t.data} for t in self.tables]
        return pm


def generate(cfg: rtl_model.DatapathConfig | rtl_model.StageConfig, observe: bool = True, flow_control: bool = False,
             cuts: int = 0) -> Design:
    """The RTL of ``cfg`` (any valid config of any architecture). ``observe=False``: the top keeps the
    last stage's ports only (``exp_out_*``, the result), not every stage's, for integration; the
    testbenches then compare the result alone. ``flow_control``: ready/valid with backpressure
    (``out_ready``, ``in_ready``) and a frame load held until the pipeline drains (``frame_ready``);
    the top's name gains ``_fc``, since its ports differ. ``cuts``: split the first ``cuts`` of the
    builder's cut points (`hdl.cut_points`: its deepest stages, each into two register stages, every
    wire's value unchanged; docs/hdl.md, "Pipeline cuts"); the top's name gains ``_c<cuts>``."""
    points = cut_points(cfg)
    if not isinstance(cuts, int) or isinstance(cuts, bool) or not 0 <= cuts <= len(points):
        raise rtl_model.ConfigError(f"{cfg.name}: --pipeline-cuts {cuts!r} is outside 0..{len(points)}"
                                    + (f" (its cut points, in order: {', '.join(points)})" if points else
                                       " (its builder has no cut points)"), field="cuts")
    pipe = builder(cfg)(cfg, cuts=points[:cuts]) if cuts else builder(cfg)(cfg)
    if cuts:
        pipe.top += f"_c{cuts}"
    if not observe:
        pipe.outputs_only()
    if flow_control:
        why = getattr(pipe, "no_flow_control", "")
        if why:
            raise rtl_model.ConfigError(f"{cfg.name}: no --flow-control design yet ({why})", field="flow_control")
        pipe.flow_control = True
        pipe.top += "_fc"
    return Design(cfg, pipe.top, pipe.emit(), tuple(pipe.ports), pipe.latency, flow_control, tuple(pipe.tables),
                  tuple(pipe.frame_reads()), getattr(pipe, "entry_latency", 0))


def write_design(design: Design, out, force: bool = False, part: str | None = None, mhz: float = 100.0,
                 axis: bool = False, axis_slices: bool = False, c_model: bool = False,
                 fusesoc: bool = False) -> list[Path]:
    """``<top>.sv``, ``<top>.json`` (the port map) and ``tb_<top>.sv`` (the plain SystemVerilog
    testbench that reads a golden set), written atomically into the directory ``out``; with ``part``
    (`hdl.PARTS`) also its constraint file for a ``mhz`` clock (`hdl.constraints`) and an SDC with the
    frame registers' multicycle paths (`hdl.sdc`), for the tools that read one; with ``axis`` also the
    AXI4-Stream wrapper and its testbench (`hdl.axis_wrapper`: ``design`` is then the integration core;
    ``axis_slices``: with a register slice on each stream); with ``c_model`` the C reference model (its
    sources, ``ptm_config.h`` for the config, and the DPI-C wrapper), the testbench then taking its
    expected values from it (docs/cmodel.md; a stage's: its C file, ``stage_<name>_params.h`` and its
    DPI-C wrapper ``stage_<name>_dpi.c``); with ``fusesoc`` a FuseSoC core file ``<top>.core`` naming
    them all (`hdl._fusesoc.core_file`)."""
    from ._axis import axis_testbench, axis_top, axis_wrapper
    from ._tb_lookup import lookup_testbench
    from ._tb_sv import testbench
    from ._timing import constraints, sdc

    stage_model = c_model and isinstance(design.cfg, rtl_model.StageConfig)
    files = {f"{design.top}.sv": design.sv, f"{design.top}.json": json.dumps(design.port_map(), indent=1) + "\n",
             f"tb_{design.top}.sv": lookup_testbench(design) if design.entry_latency else testbench(design, c_model)}
    if stage_model:
        from ._cmodel_stage import stage_c_files

        files.update(stage_c_files(design.cfg))
    elif c_model:
        from ._cmodel import C_SOURCES, c_config_header

        files["ptm_config.h"] = c_config_header(design.cfg)
        files.update({name: path.read_text() for name, path in C_SOURCES.items()})
    if axis:
        files[f"{axis_top(design)}.sv"] = axis_wrapper(design, axis_slices)
        files[f"tb_{axis_top(design)}.sv"] = axis_testbench(design)
    if part is not None:
        name, text = constraints(design, part, mhz)
        files[name] = text
        files[f"{design.top}.sdc"] = sdc(design, mhz)
    if fusesoc:
        from ._fusesoc import core_file

        name, text = core_file(design, list(files))
        files[name] = text
    with ptm.atomic_directory(out, "hdl", force) as tmp:
        for name, text in files.items():
            (tmp / name).write_text(text)
    return [Path(out) / name for name in files]
