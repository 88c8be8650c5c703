"""The byte mip's C model (hdl/cmodel/stage_mip.c, docs/cmodel.md "The stages") equals its golden sets
in every rounding mode, and a mutant does not."""

from __future__ import annotations

import pytest

import golden
import rtl_model
from hdl._cmodel_stage import StageCModel, stage_c_source
from rtl_model.stage import stage_of


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    return StageCModel("mip", tmp_path_factory.mktemp("cmodel_mip"))


@pytest.mark.parametrize("rounding", list(rtl_model.Rounding))
def test_every_rounding_mode_equals_its_set(model, tmp_path, rounding):
    cfg = stage_of("mip").preset("mip").replace(rounding=rounding)
    manifest = golden.generate_stage_set("mip", cfg, tmp_path / "set", seed=3, count=200)
    assert manifest["vectors"] > 1021  # every sum 0..1020, so every tie, and the random blocks
    assert model.check_set(tmp_path / "set") == {}


def test_a_mutant_fails(tmp_path):
    text = stage_c_source("mip").read_text()
    fragment = "case 2: up = r >= 2; break;"
    assert fragment in text
    mutant = StageCModel("mip", tmp_path / "lib", source=text.replace(fragment, "case 2: up = r > 2; break;"))
    golden.generate_stage_set("mip", stage_of("mip").preset("mip"), tmp_path / "set", count=10)
    assert set(mutant.check_set(tmp_path / "set")) == {"out"}  # RND's ties, and only the rounded wire


def test_hdl_test_c_model_verdict(tmp_path):
    """`ptmsim hdl test --datapath mip --golden DIR --c-model`'s line for a stage: PASS on the set, FAIL
    naming the file and count when one file's value is altered."""
    from golden import decode_hex
    from ptmsim.commands.hdl import _stage_c_model_verdict

    cfg = stage_of("mip").preset("mip")
    manifest = golden.generate_stage_set("mip", cfg, tmp_path / "set", count=10)
    said = _stage_c_model_verdict(cfg, tmp_path / "set", tmp_path / "lib")
    assert said == f"PASS {2 * manifest['vectors']} values of {manifest['vectors']} vectors equal the set's 2 computed files"
    out = tmp_path / "set" / "out.hex"
    lines = out.read_text().splitlines()
    i = [k for k, line in enumerate(lines) if not line.startswith("//")][5]  # vector 5's line
    assert int(decode_hex(out.read_bytes(), 8, False)[5]) == int(lines[i], 16)
    lines[i] = f"{(int(lines[i], 16) + 1) % 256:02x}"
    out.write_text("\n".join(lines) + "\n")
    said = _stage_c_model_verdict(cfg, tmp_path / "set", tmp_path / "lib")
    assert said == f"FAIL out: 1 of {manifest['vectors']} vectors differ"


def test_generate_writes_the_stage_model_beside_the_design(tmp_path):
    """`ptmsim hdl generate --datapath mip-trn --c-model`: the stage's C file and its params header beside
    the design, which a C program compiles and calls (the TRN preset's mean of 1, 2, 3, 4 is 2, RND's 3)."""
    import shutil
    import subprocess

    from ptmsim.cli import main

    assert main(["hdl", "generate", "--datapath", "mip-trn", "--c-model", "-o", str(tmp_path / "d")]) == 0
    header = (tmp_path / "d" / "stage_mip_params.h").read_text()
    assert "#define PTM_STAGE_PARAMS { 0 }" in header  # TRN's index
    assert "#define PTM_STAGE_INPUTS 4" in header and "#define PTM_STAGE_OUTPUTS 2" in header
    # the DPI-C wrapper beside it, and the bench importing it (tests/test_hdl_cmodel_dpi.py runs them)
    assert "int ptm_mip_texel(" in (tmp_path / "d" / "stage_mip_dpi.c").read_text()
    assert 'import "DPI-C" function int ptm_mip_texel(' in (tmp_path / "d" / "tb_ptm_mip_trn.sv").read_text()
    (tmp_path / "d" / "main.c").write_text(
        '#include <stdint.h>\n#include <stdio.h>\n#include "stage_mip_params.h"\n'
        "int ptm_mip_wires(const int64_t *, const int64_t *, const int64_t *, int64_t *);\n"
        "int main(void) { int64_t p[] = PTM_STAGE_PARAMS, in[] = {1, 2, 3, 4}, out[2];\n"
        '  int n = ptm_mip_wires(p, in, 0, out); printf("%d %lld %lld\\n", n, (long long)out[0], (long long)out[1]); return 0; }\n')
    compiler = shutil.which("gcc") or shutil.which("cc")
    subprocess.run([compiler, "-std=c99", "-Wall", "-Werror", "-o", str(tmp_path / "m"), str(tmp_path / "d" / "main.c"),
                    str(tmp_path / "d" / "stage_mip.c")], check=True, capture_output=True)
    assert subprocess.run([str(tmp_path / "m")], capture_output=True, text=True).stdout == "2 10 2\n"
