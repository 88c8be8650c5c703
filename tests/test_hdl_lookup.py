"""The palette lookups' RTL (hdl.stage.lookup): a two-phase design per lookup preset, lint-clean, its ports
the palette set's files, every entry, table entry and texel of both forms passing its two-phase bench in
Icarus (and with the assertions on Verilator), and the bench failing on plausible mutants."""

from __future__ import annotations

import json

import numpy as np
import pytest

import golden
import hdl
import ptm
import rtl_model
from rtl_model import lookup
from ptmsim.cli import main
from tests.helpers import random_ptm

pytestmark = pytest.mark.rtl

PRESETS = list(lookup.LOOKUP_PRESETS)


@pytest.fixture(scope="module")
def sets(tmp_path_factory):
    """One palette set per preset (seed 5, 160 texels per frame and form: every entry's first texel among them)."""
    out = {}
    for name in PRESETS:
        d = tmp_path_factory.mktemp(name.replace("-", "_")) / "set"
        golden.generate_stage_set("lookup", lookup.LOOKUP.preset(name), d, seed=5, count=160)
        out[name] = d
    return out


def _run(design, set_dir, work, sv=None, simulator=None) -> str:
    return hdl.run_plain_bench(design, set_dir, work, sv_text=sv, simulator=simulator)


def _manifest(d) -> dict:
    return json.loads((d / "manifest.json").read_text())


@pytest.mark.parametrize("name", PRESETS)
def test_every_lookup_preset_passes_both_forms_of_its_set(sets, tmp_path, name):
    design = hdl.generate(lookup.LOOKUP.preset(name))
    assert design.top == "ptm_" + name.replace("-", "_")
    assert design.entry_latency == hdl.generate(lookup.LOOKUP.preset(name).base).latency
    assert hdl.lint(design) == [] and hdl.lint(hdl.generate(lookup.LOOKUP.preset(name), observe=False)) == []
    out = _run(design, sets[name], tmp_path)
    m = _manifest(sets[name])
    k = sum(f["entries"] for f in m["forms"].values()) * len(m["lights"])
    assert f"PASS {m['vectors']} vectors (texels; {k} entries)" in out and f"{k} table checks" in out, out[-2000:]


@pytest.mark.parametrize("name", ["mmx-lut", "vlsi-lut"])
def test_the_ports_are_the_sets_files(sets, name):
    """Every file of both forms is read or checked by a port (or is a table's content, checked through the
    hierarchy), at the port's width; every port with a file finds it in at least one form."""
    cfg = lookup.LOOKUP.preset(name)
    design = hdl.generate(cfg)
    files = _manifest(sets[name])["files"]
    stems = {f.split(".", 1)[1][:-4]: meta for f, meta in files.items()}
    ports = {p.file: p for p in design.ports if p.file}
    tables = {"entry_lum_table"} | {f"entry_out_table_{c}" for c in range(3)}
    assert set(stems) - tables == set(ports)
    for stem, p in ports.items():
        assert (p.bits, p.signed) == (stems[stem]["bits"], stems[stem]["signed"]), p.name
    roles = {p.role for p in design.ports}
    assert roles == {"frame", "ptm", "entry_input", "entry_expected", "input", "expected"}
    # the integration design keeps the texels' result alone
    slim = hdl.generate(cfg, observe=False)
    assert {p.name for p in slim.ports if p.role in ("expected", "entry_expected")} == {f"exp_out_{c}" for c in range(3)}


#: One change each, in the top's joining of the units or in a unit: plausible bugs the two-phase bench must catch.
MUTANTS = {
    "the luminance written with the address of the entry after it": (".table_lum_table_addr(entry_addr_d7)",
                                                                      ".table_lum_table_addr(entry_addr_d6)"),
    "the output bytes written a stage early": (".table_out_table_we(entry_out_valid)",
                                               ".table_out_table_we(entry_stage_valid[8])"),
    "the output bytes in the wrong order": (".table_out_table_data({entry_out_2, entry_out_1, entry_out_0})",
                                            ".table_out_table_data({entry_out_0, entry_out_1, entry_out_2})"),
    "the form's choice reversed": ("= r_ptm_colour_in_table ? ", "= !r_ptm_colour_in_table ? "),
    "the entry unit's out_valid a stage early": ("assign out_valid = valid_q[9];", "assign out_valid = valid_q[8];"),
}


@pytest.mark.parametrize("what", list(MUTANTS))
def test_the_bench_catches_a_mutant(sets, tmp_path, what):
    design = hdl.generate(lookup.LOOKUP.preset("mmx-lut"))
    assert (design.entry_latency, design.latency) == (10, 5)
    old, new = MUTANTS[what]
    assert old in design.sv, old
    out = _run(design, sets["mmx-lut"], tmp_path, sv=design.sv.replace(old, new))
    assert "PASS" not in out and "MISMATCH" in out, out[-1500:]


@pytest.mark.slow  # a Verilator build (some 20 s): make test runs it, the quick loop leaves it out
def test_the_assertions_hold_on_verilator(sets, tmp_path):
    """The units' frame-protocol assertions and the top's (an entry and a texel never in flight together),
    on Verilator --assert; the same bench built by Verilator passes."""
    design = hdl.generate(lookup.LOOKUP.preset("vlsi-lut"))
    assert "a_entry_texel_apart" in design.sv and "a_table_lum_table_we_idle" in design.sv
    out = hdl.run_plain_bench(design, sets["vlsi-lut"], tmp_path, sva=True)
    assert f"PASS {_manifest(sets['vlsi-lut'])['vectors']} vectors" in out, out[-1500:]


def test_what_the_lookup_rtl_refuses(sets, tmp_path):
    cfg = lookup.LOOKUP.preset("mmx-lut")
    with pytest.raises(rtl_model.ConfigError, match="no --flow-control design yet"):
        hdl.generate(cfg, flow_control=True)
    design = hdl.generate(cfg)
    with pytest.raises(ptm.PtmError, match="two phases"):
        hdl.run_cocotb(design, random=10)
    # an RGB PTM's palettes: the set is refused by name, not run into mismatches
    p = random_ptm(np.random.default_rng(2), 12, 16, kind="RGB")
    d = tmp_path / "rgb"
    golden.generate_stage_set("lookup", cfg, d, seed=1, count=20, p=ptm.palettise(p, 16, seed=1))
    with pytest.raises(ptm.PtmError, match="LRGB palettes only"):
        _run(design, d, tmp_path / "sim")


def test_hdl_test_runs_the_two_phase_bench(sets, capsys):
    code = main(["hdl", "test", "--datapath", "vlsi-lut", "--random", "40", "--seed", "3", "--golden",
                 str(sets["vlsi-lut"])])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "random palette set (seed 3, 40 texels per frame and form): PASS" in out
    assert "golden_files: PASS" in out and out.rstrip().endswith("PASS")
    assert main(["hdl", "test", "--datapath", "vlsi-lut", "--random", "0"]) != 0
    err = capsys.readouterr().err
    assert "nothing to run" in err and "Traceback" not in err


def test_the_sets_texels_read_every_entry(sets):
    """The set's texels use every entry (so every table word written is also read through the texel path)."""
    m = _manifest(sets["mmx-lut"])
    for prefix, form in m["forms"].items():
        idx = golden.decode_hex((sets["mmx-lut"] / f"{prefix}.texel_index.hex").read_bytes(), 8, False)
        assert set(np.unique(idx).tolist()) == set(range(form["entries"]))


@pytest.mark.parametrize("name,k", [("vlsi-lut", 3), ("mmx16-lut", 2)])
def test_a_lookup_takes_its_bases_pipeline_cuts(sets, tmp_path, name, k):
    """The base's cuts split the base's stages in both units (the texel unit replays the cut colour stages)."""
    cfg = lookup.LOOKUP.preset(name)
    assert hdl.cut_points(cfg) == hdl.cut_points(cfg.base)
    design = hdl.generate(cfg, cuts=k)
    assert design.top == f"ptm_{name.replace('-', '_')}_c{k}" and f"module {design.top}__texel (" in design.sv
    assert design.entry_latency == hdl.generate(cfg.base, cuts=k).latency and hdl.lint(design) == []
    out = _run(design, sets[name], tmp_path)
    assert f"PASS {_manifest(sets[name])['vectors']} vectors" in out, out[-1500:]


def test_an_entry_beside_a_texel_in_the_same_cycle_is_reported(tmp_path):
    """Both pipelines empty, in_entry_valid and in_valid high in one cycle: the texel would read a word still on
    its way; the design's simulation check (the same rule as its SVA) says so."""

    design = hdl.generate(lookup.LOOKUP.preset("vlsi-lut"), observe=False)
    ports = [p for p in design.ports if p.direction == "input"]
    tb = ["`timescale 1ns / 1ps", "module tb;", "    logic clk = 0, rst_n = 0, frame_load = 0, in_entry_valid = 0, in_valid = 0;",
          "    logic entry_out_valid, out_valid;", f"    logic [{design.entry_latency - 1}:0] entry_stage_valid;",
          f"    logic [{design.latency - 1}:0] stage_valid;",
          *(f"    logic [{p.bits - 1}:0] {p.name} = '0;" for p in ports),
          *(f"    logic [{p.bits - 1}:0] {p.name};" for p in design.ports if p.direction == "output"),
          f"    {design.top} dut (.*);", "    always #5 clk = ~clk;",
          "    initial begin", "        @(posedge clk); rst_n = 1; @(posedge clk); #1;",
          "        in_entry_valid = 1; in_valid = 1; @(posedge clk); #1; in_entry_valid = 0; in_valid = 0;",
          "        repeat (8) @(posedge clk);", "        $display(\"DONE\"); $finish;", "    end", "endmodule"]
    (tmp_path / "tb.sv").write_text("\n".join(tb) + "\n")
    (tmp_path / "d.sv").write_text(design.sv)
    said = hdl.simulate([tmp_path / "d.sv", tmp_path / "tb.sv"], "tb", tmp_path / "sim", stderr=True, keep_going=True)
    assert "an entry and a texel in flight together" in said and "DONE" in said, said[-1500:]
