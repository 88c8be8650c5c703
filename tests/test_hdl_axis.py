"""The AXI4-Stream wrapper (hdl._axis), without and with register slices: every preset's golden set streams
through it under Icarus with gaps on TVALID, backpressure on TREADY and each frame's load requested while the
old frame's beats are in flight, each output beat and its TLAST in order; lint-clean under both linters;
mutants of its TLAST pipe, its TDATA packing, its slices and their frame gating fail."""

from __future__ import annotations

import pytest

import golden
import hdl
import ptm
import rtl_model
from hdl._lint import lint_slang, lint_verilator

pytestmark = [pytest.mark.rtl, pytest.mark.slow]


def _core(name: str) -> hdl.Design:
    return hdl.generate(rtl_model.preset(name), observe=False, flow_control=True)


@pytest.mark.parametrize("name", list(rtl_model.PRESETS))
def test_every_preset_streams_its_golden_set(tmp_path, name):
    design = _core(name)
    golden.generate(design.cfg, tmp_path / "set", seed=8, count=150)
    n = golden.read_manifest(tmp_path / "set")["vectors"]
    for slices in (False, True):
        said = hdl.run_axis_bench(design, tmp_path / "set", tmp_path / f"sim{slices}", slices=slices)
        assert f"PASS {n} beats through the AXI4-Stream wrapper" in said, (slices, said)
        wrapper = hdl.axis_wrapper(design, slices)
        assert lint_verilator(hdl.axis_top(design), wrapper, {design.top: design.sv}) == []
        assert lint_slang(hdl.axis_top(design), design.sv + "\n" + wrapper) == []


def _mutants(design) -> dict[str, tuple[bool, str, list[tuple[str, str]]]]:
    """name -> (slices, what the bench says, the text replacements that make it)."""
    lat = design.latency
    return {
        "tlast a stage early": (False, "TLAST", [(f"assign c_out = {{last_q[{lat - 1}],", f"assign c_out = {{last_q[{lat - 2}],")]),
        "output bytes swapped": (False, "MISMATCH beat", [("exp_out_2, exp_out_1, exp_out_0}", "exp_out_2, exp_out_0, exp_out_1}")]),
        "input fields swapped": (False, "MISMATCH beat", [(".in_coeff_0(c_in[7:0])", ".in_coeff_0(c_in[15:8])"),
                                                          (".in_coeff_1(c_in[15:8])", ".in_coeff_1(c_in[7:0])")]),
        "slice: the parked beat skipped": (True, "MISMATCH beat", [("out_data <= spare_valid ? spare : in_data;",
                                                                    "out_data <= in_data;")]),
        "slice: in_ready not from the spare": (True, "beats came out", [("assign in_ready = !spare_valid;",
                                                                         "assign in_ready = 1'b1;")]),
        "slice: the load not held for a parked beat": (True, "MISMATCH beat", [
            ("assign c_frame_load = frame_load && !c_in_valid;", "assign c_frame_load = frame_load;"),
            ("assign frame_ready = c_frame_ready && !c_in_valid;", "assign frame_ready = c_frame_ready;")]),
        "slice: beats taken during a load": (True, "accepted while a frame load is pending", [
            ("assign s_take = s_axis_tvalid && !frame_load;", "assign s_take = s_axis_tvalid;"),
            ("assign s_axis_tready = s_ready && !frame_load;", "assign s_axis_tready = s_ready;")]),
    }


@pytest.mark.parametrize("mutation", list(_mutants(hdl.generate(rtl_model.preset("vlsi"), observe=False,
                                                                 flow_control=True))))
def test_mutants_of_the_wrapper_fail(tmp_path, mutation):
    design = _core("vlsi")
    golden.generate(design.cfg, tmp_path / "set", seed=8, count=60)
    slices, says, edits = _mutants(design)[mutation]
    good = bad = hdl.axis_wrapper(design, slices)
    for old, new in edits:
        assert old in bad, old
        bad = bad.replace(old, new)
    said = hdl.run_axis_bench(design, tmp_path / "set", tmp_path / "sim", sv_text=bad)
    assert bad != good and "FAIL" in said and says in said and "PASS" not in said, said


def test_the_wrapper_refuses_a_design_it_cannot_stream():
    with pytest.raises(ptm.PtmError, match="observe=False, flow_control=True"):
        hdl.axis_wrapper(hdl.generate(rtl_model.preset("mmx")))
    table = hdl.generate(rtl_model.STAGES["specular"].preset("specular"), observe=False, flow_control=True)
    with pytest.raises(ptm.PtmError, match="has a table written per case"):
        hdl.axis_wrapper(table)


def test_a_stage_without_tables_streams_its_set(tmp_path):
    """The wrapper is generic over the core's ports: the normals datapath (40 stages, its files named by wire)."""
    cfg = rtl_model.STAGES["normals"].preset("normals")
    design = hdl.generate(cfg, observe=False, flow_control=True)
    golden.generate_stage_set("normals", cfg, tmp_path / "set", seed=3, count=80)
    n = golden.read_manifest(tmp_path / "set")["vectors"]
    for slices in (False, True):
        said = hdl.run_axis_bench(design, tmp_path / "set", tmp_path / f"sim{slices}", slices=slices)
        assert f"PASS {n} beats" in said, said
