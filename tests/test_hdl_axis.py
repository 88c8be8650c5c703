"""The AXI4-Stream wrapper (hdl._axis): every preset's golden set streams through it under Icarus with gaps on
TVALID and backpressure on TREADY, each output beat and its TLAST in order; lint-clean under both linters;
mutants of its TLAST pipe and its TDATA packing fail."""

from __future__ import annotations

import pytest

import golden
import hdl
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
    said = hdl.run_axis_bench(design, tmp_path / "set", tmp_path / "sim")
    assert f"PASS {n} beats through the AXI4-Stream wrapper" in said, said
    wrapper = hdl.axis_wrapper(design)
    assert lint_verilator(hdl.axis_top(design), wrapper, {design.top: design.sv}) == []
    assert lint_slang(hdl.axis_top(design), design.sv + "\n" + wrapper) == []


@pytest.mark.parametrize("mutation, says", [
    ("tlast a stage early", "TLAST"),
    ("output bytes swapped", "MISMATCH beat"),
    ("input fields swapped", "MISMATCH beat"),
])
def test_mutants_of_the_wrapper_fail(tmp_path, mutation, says):
    design = _core("vlsi")
    golden.generate(design.cfg, tmp_path / "set", seed=8, count=60)
    good = hdl.axis_wrapper(design)
    lat = design.latency
    bad = {"tlast a stage early": good.replace(f"assign m_axis_tlast = last_q[{lat - 1}];",
                                               f"assign m_axis_tlast = last_q[{lat - 2}];"),
           "output bytes swapped": good.replace("{exp_out_2, exp_out_1, exp_out_0}", "{exp_out_2, exp_out_0, exp_out_1}"),
           "input fields swapped": good.replace(".in_coeff_0(s_axis_tdata[7:0])", ".in_coeff_0(s_axis_tdata[15:8])")
                                       .replace(".in_coeff_1(s_axis_tdata[15:8])", ".in_coeff_1(s_axis_tdata[7:0])")}[mutation]
    assert bad != good
    said = hdl.run_axis_bench(design, tmp_path / "set", tmp_path / "sim", sv_text=bad)
    assert "FAIL" in said and says in said and "PASS" not in said, said


def test_the_wrapper_refuses_a_design_it_cannot_stream():
    with pytest.raises(ValueError, match="observe=False, flow_control=True"):
        hdl.axis_wrapper(hdl.generate(rtl_model.preset("mmx")))
