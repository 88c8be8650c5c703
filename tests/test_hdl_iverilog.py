"""The golden files load in a real simulator: Icarus Verilog runs hdl/'s mmx accumulate and
output stages against every vector of a generated set."""

from __future__ import annotations

import json
import shutil
import subprocess

import pytest

import golden
import rtl_model
from tests.helpers import REPO


def _simulate(d, tmp_path) -> str:
    iverilog = shutil.which("iverilog")
    if iverilog is None:
        # `make test` installs it (Debian's iverilog); a missing simulator is a failure, not a skip.
        pytest.fail("iverilog is not installed: run `make test`, which installs it, or apt-get install iverilog")
    n = json.loads((d / "manifest.json").read_text())["vectors"]
    exe = tmp_path / "tb.vvp"
    subprocess.run([iverilog, "-g2012", "-o", str(exe), f"-Ptb_ptm_mmx.N={n}", str(REPO / "hdl" / "ptm_mmx.sv"),
                    str(REPO / "hdl" / "tb_ptm_mmx.sv")], check=True, capture_output=True, text=True)
    r = subprocess.run(["vvp", "-n", str(exe)], cwd=d, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_every_vector_passes_in_icarus(tmp_path):
    d = tmp_path / "set"
    golden.generate(rtl_model.preset("mmx"), d, seed=9, count=4000)
    out = _simulate(d, tmp_path)
    n = json.loads((d / "manifest.json").read_text())["vectors"]
    assert f"PASS {n} vectors" in out, out
    assert "WARNING" not in out


def test_the_testbench_catches_a_wrong_expected_value(tmp_path):
    d = tmp_path / "set"
    golden.generate(rtl_model.preset("mmx"), d, seed=9, count=200)
    lines = (d / "exp_out_1.hex").read_text().splitlines(keepends=True)
    i = next(k for k, ln in enumerate(lines) if not ln.startswith("//")) + 3
    lines[i] = f"{(int(lines[i], 16) + 1) & 0xFF:02x}\n"
    (d / "exp_out_1.hex").write_text("".join(lines))
    out = _simulate(d, tmp_path)
    assert "FAIL 1 of" in out and "MISMATCH vector 3" in out
