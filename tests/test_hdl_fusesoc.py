"""The FuseSoC core file `ptmsim hdl generate --fusesoc` writes: FuseSoC (PyPI's, with edalize) reads it, lints
the design through it (and fails a design the lint refuses), and builds its plain testbench on Icarus, which
then passes the golden set."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import hdl
import rtl_model
from rtl_model import lookup
from hdl._fusesoc import core_file, core_name
from hdl._tools import verilator_lint
from ptmsim.cli import main

pytestmark = pytest.mark.rtl


def _fusesoc(root: Path, *args: str) -> subprocess.CompletedProcess:
    """FuseSoC on the cores in ``root``; edalize runs ``verilator`` from PATH, or ``$VERILATOR_ROOT/bin``:
    PyPI's wheel, where no Verilator is on PATH (hdl._tools.verilator_lint finds it)."""
    env = {**os.environ, **verilator_lint()[1]}
    return subprocess.run([sys.executable, "-m", "fusesoc.main", "--cores-root", str(root), *args], cwd=root,
                          capture_output=True, text=True, timeout=600, env=env)


def test_the_core_names_every_file_written_in_its_fileset(tmp_path, capsys):
    assert main(["hdl", "generate", "--datapath", "vlsi", "--part", "ecp5-25k", "--fusesoc", "--axis",
                 "-o", str(tmp_path / "rtl")]) == 0
    capsys.readouterr()
    design = hdl.generate(rtl_model.preset("vlsi"), observe=False, flow_control=True)
    text = (tmp_path / "rtl" / f"{design.top}.core").read_text()
    written = sorted(p.name for p in (tmp_path / "rtl").iterdir() if p.suffix in (".sv", ".lpf", ".sdc"))
    named = sorted(line.split(":")[0].strip(" -") for line in text.splitlines() if "file_type" in line)
    # every file but the AXI4-Stream wrapper's testbench (its own bench, not the plain one the sim target runs)
    assert named == [n for n in written if n != f"tb_{hdl.axis_top(design)}.sv"]
    assert text.startswith("CAPI=2:\n") and f"name: {core_name(design)}" in text
    assert f"toplevel: {design.top}\n" in text and f"toplevel: tb_{design.top}\n" in text
    rtl_files = text.split("  rtl:")[1].split("  tb:")[0]
    assert rtl_files.index(f"{design.top}.sv") < rtl_files.index(f"{hdl.axis_top(design)}.sv")  # the core first


def test_a_two_phase_design_and_a_c_model_bench_have_no_icarus_sim_target():
    two_phase = hdl.generate(lookup.LOOKUP.preset("mmx-lut"))
    _, text = core_file(two_phase, [f"{two_phase.top}.sv", f"tb_{two_phase.top}.sv"])
    assert "  sim:" not in text and "  lint:" in text
    mmx = hdl.generate(rtl_model.preset("mmx"))
    _, text = core_file(mmx, [f"{mmx.top}.sv", f"tb_{mmx.top}.sv", "ptm_model.c", "ptm_model.h"])
    assert "  sim:" not in text and "ptm_model.h: {file_type: cSource, is_include_file: true}" in text


@pytest.mark.slow
def test_fusesoc_reads_the_core_and_lints_the_design_through_it(tmp_path):
    out = tmp_path / "rtl"
    design = hdl.generate(rtl_model.preset("mmx16"))
    hdl.write_design(design, out, fusesoc=True)
    info = _fusesoc(out, "core-info", core_name(design))
    assert info.returncode == 0 and "sim" in info.stdout and "lint" in info.stdout, info.stdout + info.stderr
    lint = _fusesoc(out, "run", "--target", "lint", core_name(design))
    assert lint.returncode == 0, (lint.stdout + lint.stderr)[-2000:]
    bad = out / f"{design.top}.sv"  # the check can fail: a design Verilator's lint refuses fails the target
    bad.write_text(design.sv.replace("endmodule", "wire lint_bait;\nendmodule", 1))
    lint = _fusesoc(out, "run", "--target", "lint", core_name(design))
    assert lint.returncode != 0 and "lint_bait" in lint.stdout + lint.stderr


@pytest.mark.slow
def test_the_sim_target_builds_a_bench_that_passes_the_set(golden_sets, tmp_path):
    if shutil.which("iverilog") is None:
        pytest.skip("the core's sim target runs Icarus, which is not installed (make tools installs it with root)")
    out = tmp_path / "rtl"
    design = hdl.generate(rtl_model.preset("mmx16"))
    hdl.write_design(design, out, fusesoc=True)
    n = json.loads((golden_sets["mmx16"] / "manifest.json").read_text())["vectors"]
    build = _fusesoc(out, "run", "--target", "sim", "--build", core_name(design), f"--N={n}")
    assert build.returncode == 0, (build.stdout + build.stderr)[-2000:]
    name = core_name(design).replace(":", "_")
    compiled = out / "build" / name / "sim-icarus" / name  # edalize's Icarus build: a vvp script
    said = hdl._sim.run([shutil.which("vvp"), "-n", str(compiled)], golden_sets["mmx16"])
    assert f"PASS {n} vectors" in said and "MISMATCH" not in said, said[-1500:]
