"""`golden check`: intact sets pass; changed, missing, extra files and wrong values are named."""

from __future__ import annotations

import hashlib
import json

import pytest

import golden
import rtl_model
from ptmsim.cli import main


@pytest.fixture()
def gset(tmp_path):
    d = tmp_path / "set"
    golden.generate(rtl_model.preset("mmx16"), d, seed=11, count=500)
    return d


def test_intact_set_passes_with_both_engines(gset, capsys):
    assert golden.check_golden(gset) == []
    assert main(["golden", "check", str(gset)]) == 0
    assert "OK" in capsys.readouterr().out


def test_changed_missing_and_extra_files_are_named(gset, capsys):
    (gset / "exp_acc.hex").write_bytes((gset / "exp_acc.hex").read_bytes() + b"0000\n")
    (gset / "in_rgb_1.hex").unlink()
    (gset / "notes.txt").write_text("x")
    problems = golden.check_golden(gset)
    assert "changed file (sha256 differs): exp_acc.hex" in problems
    assert "missing file: in_rgb_1.hex" in problems
    assert "extra file not in the manifest: notes.txt" in problems
    assert main(["golden", "check", str(gset)]) == 1
    assert "FAIL" in capsys.readouterr().out


def test_a_wrong_value_is_reported_by_vector_and_stage(gset):
    """A value changed consistently (file and its hash) is caught by re-evaluation."""
    name = "exp_lum16.hex"
    lines = (gset / name).read_bytes().decode().splitlines(keepends=True)
    first = next(i for i, ln in enumerate(lines) if not ln.startswith("//"))
    lines[first + 5] = "7fff\n"
    data = "".join(lines).encode()
    (gset / name).write_bytes(data)
    m = json.loads((gset / "manifest.json").read_text())
    m["files"][name]["sha256"] = hashlib.sha256(data).hexdigest()
    (gset / "manifest.json").write_text(json.dumps(m))
    problems = golden.check_golden(gset, use_kernel=False)
    assert problems and "vector 5: stage lum16" in problems[0]


def test_cli_generate_prints_rate_and_regenerates_identically(tmp_path, capsys):
    args = ["golden", "generate", "--datapath", "vlsi", "--set", "acc_bits=27", "--seed", "2", "--count", "200"]
    assert main(args + ["--out", str(tmp_path / "a"), "--npz"]) == 0
    out = capsys.readouterr().out
    assert "vectors/s" in out and "corner" in out
    assert main(args + ["--out", str(tmp_path / "b"), "--npz"]) == 0
    for f in (tmp_path / "a").iterdir():
        assert f.read_bytes() == (tmp_path / "b" / f.name).read_bytes(), f.name
    assert "--out" not in (tmp_path / "a" / "exp_lum.hex").read_text().splitlines()[1]
