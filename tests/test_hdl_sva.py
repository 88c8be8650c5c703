"""The designs' SystemVerilog assertions (+define+PTMSIM_SVA, Verilator --assert): silent while the plain
testbench keeps the frame protocol, on both forms; each fires, by name, on a mutant that breaks what it
states (a frame register loaded without frame_ready, a texel let in during a load, a result dropped under
backpressure)."""

from __future__ import annotations

import pytest

import golden
import hdl
import ptm
import rtl_model

pytestmark = [pytest.mark.rtl, pytest.mark.slow]


@pytest.fixture(scope="module")
def vlsi_set(tmp_path_factory):
    d = tmp_path_factory.mktemp("sva") / "set"
    golden.generate(rtl_model.preset("vlsi"), d, seed=8, count=60)
    return d


def test_the_assertions_hold_on_the_golden_set(tmp_path, vlsi_set):
    """The flow-control form, whose assertions the handshake exercises (the form without it asserts what its
    `$error` check already stops on, under Icarus in every bench run; its block is linted below)."""
    design = hdl.generate(rtl_model.preset("vlsi"), flow_control=True)
    assert "`ifdef PTMSIM_SVA" in design.sv and "assert property" in design.sv
    n = golden.read_manifest(vlsi_set)["vectors"]
    assert f"PASS {n} vectors" in hdl.run_plain_bench(design, vlsi_set, tmp_path, sva=True)


@pytest.mark.parametrize("old, new, fires", [
    ("if (frame_load && frame_ready) begin", "if (frame_load) begin", "a_frame_stable"),
    ("assign in_ready = advance && !frame_load;", "assign in_ready = advance;", "a_frame_load_blocks_texels"),
    ("assign advance = !valid_q[4] || out_ready;", "assign advance = 1'b1;", "a_result_held"),
])
def test_each_assertion_fires_on_its_mutant(tmp_path, vlsi_set, old, new, fires):
    design = hdl.generate(rtl_model.preset("vlsi"), flow_control=True)
    assert old in design.sv
    with pytest.raises(ptm.PtmError, match=f"Assertion failed in .*{fires}"):
        hdl.run_plain_bench(design, vlsi_set, tmp_path, sv_text=design.sv.replace(old, new), sva=True)


def test_icarus_is_refused_with_the_assertions(tmp_path, vlsi_set):
    with pytest.raises(ptm.PtmError, match="run on Verilator") as e:
        hdl.run_plain_bench(hdl.generate(rtl_model.preset("vlsi")), vlsi_set, tmp_path, simulator="icarus", sva=True)
    assert e.value.field == "simulator"


@pytest.mark.parametrize("fc", [False, True])
@pytest.mark.parametrize("name", list(rtl_model.PRESETS) + ["specular", "normals"])
def test_the_assertions_are_lint_clean(name, fc):
    from hdl._lint import lint_slang, lint_verilator

    stage = rtl_model.stage_of(name)
    design = hdl.generate(rtl_model.preset(name) if stage is None else stage.preset(name), flow_control=fc)
    text = "`define PTMSIM_SVA\n" + design.sv  # the block as Verilator --assert compiles it
    assert lint_verilator(design.top, text) == [] and lint_slang(design.top, text) == []
