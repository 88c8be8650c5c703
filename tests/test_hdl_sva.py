"""The designs' SystemVerilog assertions (+define+PTMSIM_SVA, Verilator --assert): silent while the plain
testbench keeps the frame protocol; each fires, by name, on a mutant that breaks what it states (a frame
register loaded without frame_ready, a texel let in during a load, a result dropped under backpressure);
the block lint-clean."""

from __future__ import annotations

import pytest

import golden
import hdl
import ptm
import rtl_model
from hdl._plain import build_plain_bench, run_built_bench

pytestmark = [pytest.mark.rtl, pytest.mark.slow]

#: Each mutation, its plusarg, and the assertion it must fire: one build holds all three (a Verilator build
#: took 15-19 s here; the runs take milliseconds), each switched on at run time by its plusarg.
MUTANTS = [
    ("if (frame_load && frame_ready) begin", 'if (frame_load && (frame_ready || $test$plusargs("m_load"))) begin',
     "m_load", "a_frame_stable"),
    ("assign in_ready = advance && !frame_load;", 'assign in_ready = advance && (!frame_load || $test$plusargs("m_ready"));',
     "m_ready", "a_frame_load_blocks_texels"),
    ("assign advance = !valid_q[4] || out_ready;", 'assign advance = !valid_q[4] || out_ready || $test$plusargs("m_hold");',
     "m_hold", "a_result_held"),
]


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    """vlsi's flow-control design with the three switchable mutations, built once with its assertions."""
    d = tmp_path_factory.mktemp("sva")
    golden.generate(rtl_model.preset("vlsi"), d / "set", seed=8, count=60)
    design = hdl.generate(rtl_model.preset("vlsi"), flow_control=True)
    text = design.sv
    for old, new, _, _ in MUTANTS:
        assert old in text, old
        text = text.replace(old, new)
    return design, d / "set", build_plain_bench(design, d / "set", d / "sim", sv_text=text, sva=True)


def test_the_assertions_hold_on_the_golden_set(bench):
    """No plusarg: the design as generated (the flow-control form, whose assertions the handshake exercises;
    the other form asserts what its $error check already stops on in every Icarus run, and is linted below)."""
    design, set_dir, command = bench
    assert "`ifdef PTMSIM_SVA" in design.sv and "assert property" in design.sv
    assert f"PASS {golden.read_manifest(set_dir)['vectors']} vectors" in run_built_bench(command, set_dir)


@pytest.mark.parametrize("plusarg, fires", [(m[2], m[3]) for m in MUTANTS])
def test_each_assertion_fires_on_its_mutant(bench, plusarg, fires):
    _, set_dir, command = bench
    with pytest.raises(ptm.PtmError, match=f"Assertion failed in .*{fires}"):
        run_built_bench(command, set_dir, [f"+{plusarg}"])


def test_icarus_is_refused_with_the_assertions(tmp_path, bench):
    with pytest.raises(ptm.PtmError, match="run on Verilator") as e:
        hdl.run_plain_bench(hdl.generate(rtl_model.preset("vlsi")), bench[1], tmp_path, simulator="icarus", sva=True)
    assert e.value.field == "simulator"


@pytest.mark.parametrize("fc", [False, True])
@pytest.mark.parametrize("name", list(rtl_model.PRESETS) + ["specular", "normals"])
def test_the_assertions_are_lint_clean(name, fc):
    from hdl._lint import lint_slang, lint_verilator

    stage = rtl_model.stage_of(name)
    design = hdl.generate(rtl_model.preset(name) if stage is None else stage.preset(name), flow_control=fc)
    text = "`define PTMSIM_SVA\n" + design.sv  # the block as Verilator --assert compiles it
    assert lint_verilator(design.top, text) == [] and lint_slang(design.top, text) == []
