"""Timing on FPGA parts: nextpnr's report parsed (a real one, tests/data), the constraint files, and a
real place and route of mmx on the ECP5 (YoWASP's Yosys and nextpnr, test dependencies)."""

from __future__ import annotations

import gzip
import json
import subprocess
import sys

import pytest

import hdl
import ptm
import rtl_model
from tests.helpers import REPO

REPORT = REPO / "tests" / "data" / "nextpnr_report_vlsi_ecp5.json.gz"


def test_a_real_report_is_read():
    """vlsi on the LFE5U-85F at 100 MHz (nextpnr-ecp5 0.11.1, YoWASP Yosys): the critical path runs from
    the weight-shift frame register through the colour stage, as the RTL review said."""
    facts = hdl._timing.parse_report(json.loads(gzip.decompress(REPORT.read_bytes())))
    assert facts["fmax_mhz"] == pytest.approx(35.596, abs=1e-3) and facts["target_mhz"] == 100
    assert facts["utilisation"]["MULT18X18D"] == (15, 156) and facts["utilisation"]["TRELLIS_IO"] == (235, 365)
    assert facts["critical_from"].startswith("u_lum.r_frame_weight_shift") and facts["from_frame_register"]
    assert "s_lum" in facts["critical_to"] and facts["logic_levels"] > 40
    assert facts["critical_ns"] == pytest.approx(28.093, abs=1e-3)  # 1000 / 35.6 MHz


@pytest.mark.parametrize("doc, why", [({}, "fmax"), ({"fmax": {}, "utilization": {}}, "no clock"),
                                      ({"fmax": {"clk": {"achieved": 1}}, "utilization": {}}, "constraint")])
def test_a_malformed_report_is_a_clear_error(doc, why):
    with pytest.raises(ptm.PtmError, match=f"nextpnr's report is not as expected.*{why}"):
        hdl._timing.parse_report(doc)


def test_generate_writes_the_parts_constraint_file(tmp_path):
    d = hdl.generate(rtl_model.preset("vlsi"), observe=False)
    files = hdl.write_design(d, tmp_path / "ecp5", part="ecp5-85k", mhz=75)
    lpf = [f for f in files if f.suffix == ".lpf"]
    assert lpf and 'FREQUENCY PORT "clk" 75 MHz;' in lpf[0].read_text()
    files = hdl.write_design(d, tmp_path / "ice40", part="ice40-hx8k")
    assert any(f.suffix == ".pcf" for f in files)


def test_port_bits_are_read_from_the_top_modules_header():
    assert hdl._timing.port_bits(hdl.generate(rtl_model.preset("vlsi"), observe=False)) == 235  # nextpnr's TRELLIS_IO


def test_a_design_with_more_ports_than_pins_is_refused():
    d = hdl.generate(rtl_model.preset("mmx16"), observe=False)
    with pytest.raises(ptm.PtmError, match="324 port bits, more than the 197 pins.*choose ecp5-85k"):
        hdl.fpga_timing(d, "ecp5-25k")
    with pytest.raises(ptm.PtmError, match="unknown FPGA part"):
        hdl.fpga_timing(d, "xc7a35t")


@pytest.mark.slow
def test_mmx_places_and_routes_on_the_ecp5(tmp_path, monkeypatch):
    monkeypatch.setenv("PTMSIM_CACHE", str(tmp_path / "cache"))
    d = hdl.generate(rtl_model.preset("mmx"), observe=False)
    t = hdl.fpga_timing(d, "ecp5-85k", 100)
    assert 20 < t.fmax_mhz < 1000 and t.target_mhz == 100 and t.logic_levels > 0
    assert t.utilisation["TRELLIS_IO"][0] == hdl._timing.port_bits(d)  # every port bit a pin
    assert t.utilisation["MULT18X18D"][0] > 0 and t.critical_from and t.critical_to
    assert hdl.fpga_timing(d, "ecp5-85k", 100) == t  # the second call from the cache
    r = subprocess.run([sys.executable, "-m", "ptmsim", "hdl", "timing", "--datapath", "mmx", "--json"],
                       capture_output=True, text=True, cwd=REPO, env={**__import__("os").environ,
                                                                       "PTMSIM_CACHE": str(tmp_path / "cache"),
                                                                       "PYTHONPATH": str(REPO)})
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["fmax_mhz"] == t.fmax_mhz
    # the report's hardware-throughput section on the same design (its place and route from the cache)
    from reports._hardware_report import SEED_MPIXELS, hardware_section, render_hardware

    h = hardware_section("ecp5-85k", tmp_path, {"figures": [{"engine": "opencl mmx", "size": 256, "mpixels_per_s": 9e9},
                                                           {"engine": "opencl mmx", "size": 1024, "mpixels_per_s": 500.0},
                                                           {"engine": "opencl vlsi", "size": 4096, "mpixels_per_s": 1.0}]},
                         names=["mmx"])
    (row,) = h["rows"]
    assert hdl.cut_points(rtl_model.preset("mmx")) == ()  # so the search tries the uncut design alone
    assert (row["fmax_mhz"], row["cuts"], row["met"], row["wrapped"]) == (t.fmax_mhz, 0, t.fmax_mhz >= 100, False)
    assert row["mtexels_per_s"] == t.fmax_mhz and row["vs_seed"] == t.fmax_mhz / SEED_MPIXELS == t.fmax_mhz / 6.5
    assert row["vs_kernel"] == t.fmax_mhz / 500.0  # the kernel's figure at the largest size timed
    assert row["gate_equivalents"] == hdl.synthesise(d)["gate_equivalents"] > 0
    assert (tmp_path / h["plot"]).stat().st_size > 0
    text = "\n".join(render_hardware(h))
    assert f"| mmx | 0 | {d.latency} | {t.fmax_mhz:.1f}" in text and f"![throughput against area]({h['plot']})" in text


@pytest.mark.parametrize("cfg", [rtl_model.gain.GAIN.preset(), rtl_model.preset("mmx16"),
                                 rtl_model.normals.NORMALS.preset("normals-table")], ids=lambda c: c.name)
@pytest.mark.parametrize("fc", [False, True])
def test_the_pin_wrapper_is_lint_clean_and_leaves_two_data_pins(cfg, fc):
    """Every data port of the design behind a flip-flop of the wrapper: the shift chain covers the input
    bits, the fold every output bit (valid flags included), and both linters pass the two together."""
    from hdl._lint import lint_slang, lint_verilator

    d = hdl.generate(cfg, observe=False, flow_control=fc)
    top, sv = hdl._timing.pin_wrapper(d)
    assert top == d.top + "_pins"
    assert lint_verilator(d.top, d.sv + sv) == [] and lint_slang(d.top, d.sv + sv) == []
    controls = 5 if fc else 4  # clk, rst_n, in_valid, frame_load (, out_ready)
    wrapped = hdl.Design(d.cfg, top, sv, (), d.latency)
    assert hdl._timing.port_bits(wrapped) == controls + 2
    data_in = sum(p.bits for p in d.ports if p.direction == "input")
    data_out = sum(p.bits for p in d.ports if p.direction == "output") + d.latency + 1 + (2 if fc else 0)
    assert f"logic [{data_in - 1}:0] chain;" in sv and f"logic [{data_out - 1}:0] outs, outs_q;" in sv


def test_a_design_past_the_pins_is_pointed_to_the_wrapper():
    d = hdl.generate(rtl_model.gain.GAIN.preset(), observe=False)
    with pytest.raises(ptm.PtmError, match=r"416 port bits, more than the 365 pins.*--pin-wrapper"):
        hdl.fpga_timing(d, "ecp5-85k")


@pytest.mark.slow
def test_a_wrapped_stage_places_and_routes(tmp_path, monkeypatch):
    """The byte mip inside the pin wrapper on the smaller ECP5: six pins, every flip-flop of the design and
    the wrapper placed, and the figure differs from the unwrapped one's cache entry."""
    monkeypatch.setenv("PTMSIM_CACHE", str(tmp_path / "cache"))
    d = hdl.generate(rtl_model.mip.MIP.preset(), observe=False)
    t = hdl.fpga_timing(d, "ecp5-25k", 100, wrap=True)
    assert t.wrapped and 20 < t.fmax_mhz < 1000 and t.utilisation["TRELLIS_IO"][0] == 6
    assert t.utilisation["TRELLIS_FF"][0] >= 32 + 10 + 8 + 2  # the chain's 32 and the design's registers
    assert not hdl.fpga_timing(d, "ecp5-25k", 100).wrapped


@pytest.mark.parametrize("cfg", [rtl_model.preset("mmx"), rtl_model.preset("vlsi"), rtl_model.specular.SPECULAR.preset(),
                                 rtl_model.normals.NORMALS.preset("normals-table")], ids=lambda c: c.name)
def test_the_sdc_gives_each_frame_path_its_stages_cycles(cfg, tmp_path):
    """Every multicycle path of the SDC runs from a frame register (or table) that the stage's own logic
    reads to that stage's registers, with as many cycles as the stage is registered after its texel entered
    (the port map's latency), hold one fewer; a stage of cycle 1 keeps the default; generate writes it."""
    import re

    d = hdl.generate(cfg)
    text = hdl.sdc(d, 125)
    assert "create_clock -name clk -period 8.000 [get_ports clk]" in text
    setups = re.findall(r"set_multicycle_path -setup (\d+) -from \[get_cells \{([^}]*)\}\] -to \[get_cells \{([^}]*)\}\]", text)
    holds = re.findall(r"set_multicycle_path -hold (\d+) ", text)
    assert setups and [int(h) for h in holds] == [int(k) - 1 for k, _, _ in setups]
    latency = {p.stage: p.latency for p in d.ports if p.role == "expected"}
    pipe = hdl.builder(cfg)(cfg)  # an unobserved stage (a chain step, 255 KS) has no port: its register's cycle
    latency |= {name: pipe.signals[name].cycle for name in pipe.stage_order if name not in latency}
    for k, src, dst in setups:
        regs = {n for n in src.split() if "\\" not in n and not n.endswith("*")}
        stages = {n for n in dst.split() if "\\" not in n and not n.endswith("*")}
        stage = next(s for s in latency if {f"s_{s}"} == stages or all(re.fullmatch(rf"s_{s}_\d+", x) for x in stages))
        assert latency[stage] == int(k) >= 2
        body = d.sv[d.sv.index(f"module {d.top}__{stage} ("):] if f"module {d.top}__{stage} (" in d.sv else d.sv
        assert all(r in body for r in regs) and all(r.startswith(("r_frame_", "r_ptm_", "t_")) for r in regs)
    files = hdl.write_design(d, tmp_path / "out", part="ecp5-85k", mhz=125)
    assert (tmp_path / "out" / f"{d.top}.sdc").read_text() == text and len(files) == 5
