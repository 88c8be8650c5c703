"""`golden check` cannot be fooled: an intact set passes; every tampering (files, manifest fields, values
with their hashes updated, relabelled roles, an extra file anywhere) fails with the file or field named."""

from __future__ import annotations

import hashlib
import json
import shutil

import numpy as np
import pytest

import golden
import ptm
import rtl_model
from ptmsim.cli import main
from tests.helpers import random_ptm


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    d = tmp_path_factory.mktemp("pristine") / "set"
    golden.generate(rtl_model.preset("mmx16"), d, seed=11, count=300)
    return d


@pytest.fixture()
def gset(pristine, tmp_path):
    d = tmp_path / "set"
    shutil.copytree(pristine, d)
    return d


def _manifest(d):
    return json.loads((d / "manifest.json").read_text())


def _write_manifest(d, m):
    (d / "manifest.json").write_text(json.dumps(m, indent=2, sort_keys=True) + "\n")


def _edit_hex(d, name, line_no, new_line):
    """Change one data line of a hex file and update its sha256 in the manifest, as a careful forger would."""
    lines = (d / name).read_bytes().decode().splitlines(keepends=True)
    first = next(i for i, ln in enumerate(lines) if not ln.startswith("//"))
    lines[first + line_no if line_no >= 0 else 0] = new_line
    data = "".join(lines).encode()
    (d / name).write_bytes(data)
    m = _manifest(d)
    m["files"][name]["sha256"] = hashlib.sha256(data).hexdigest()
    _write_manifest(d, m)


def test_an_intact_set_passes(gset, capsys):
    assert golden.check_golden(gset) == []
    assert main(["golden", "check", str(gset)]) == 0
    assert "regenerates byte for byte" in capsys.readouterr().out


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


def _set_field(key, value):
    def tamper(d):
        m = _manifest(d)
        m[key] = value
        _write_manifest(d, m)
    return tamper


def _file_meta(name, key, value):
    def tamper(d):
        m = _manifest(d)
        m["files"][name][key] = value
        _write_manifest(d, m)
    return tamper


def _subdir_file(d):
    (d / "sub").mkdir()
    (d / "sub" / "extra.hex").write_text("00\n")


#: The tamperings that passed the old checker, each with the name the refusal must carry.
TAMPERINGS = {
    "a file added in a subdirectory": (_subdir_file, "sub/extra.hex"),
    "the seed": (_set_field("seed", 12), "'seed'"),
    "the command": (_set_field("command", "ptmsim golden generate --datapath mmx16 --seed 11"), "'command'"),
    "the tool": (_set_field("tool", "ptmsim 9.9"), "'tool'"),
    "a wire's bits": (_file_meta("exp_lum8.hex", "bits", 9), "'exp_lum8.hex'"),
    "a file's role": (_file_meta("exp_acc.hex", "role", "input"), "'exp_acc.hex'"),
    "frame_weights_2 with its hash": (lambda d: _edit_hex(d, "frame_weights_2.hex", 0, "0001\n"),
                                      "frame_weights_2.hex"),
    "frame_round_offset with its hash": (lambda d: _edit_hex(d, "frame_round_offset.hex", 3, "0001\n"),
                                         "frame_round_offset.hex"),
    "frame_weight_shift with its hash": (lambda d: _edit_hex(d, "frame_weight_shift.hex", 0, "01\n"),
                                         "frame_weight_shift.hex"),
    "a header comment with its hash": (lambda d: _edit_hex(d, "exp_terms_0.hex", -1, "// vectors of ours\n"),
                                       "exp_terms_0.hex"),
    "an expected value with its hash": (lambda d: _edit_hex(d, "exp_lum16.hex", 5, "7fff\n"), "exp_lum16.hex"),
}


@pytest.mark.parametrize("what", list(TAMPERINGS))
def test_every_tampering_fails_naming_the_file_or_field(gset, capsys, what):
    tamper, named = TAMPERINGS[what]
    tamper(gset)
    assert main(["golden", "check", str(gset), "--no-opencl"]) == 1, what
    out = capsys.readouterr().out
    assert "FAIL" in out and named in out, out[:2000]


@pytest.mark.parametrize("edit", ["vectors", "no files", "no config", "files a list"])
def test_an_edited_manifest_is_refused_with_its_field(gset, capsys, edit):
    m = _manifest(gset)
    if edit == "vectors":
        m["vectors"] += 1
    elif edit == "no files":
        del m["files"]
    elif edit == "no config":
        del m["config"]
    else:
        m["files"] = list(m["files"])
    _write_manifest(gset, m)
    code = main(["golden", "check", str(gset), "--no-opencl"])
    cap = capsys.readouterr()
    assert code == 1 and "Traceback" not in cap.err
    text = cap.out + cap.err
    assert ("'vectors'" in text) or ("'files'" in text) or ("config" in text), text


def test_the_same_ptm_by_two_paths_gives_the_same_set(tmp_path, capsys):
    p = random_ptm(np.random.default_rng(3), 6, 6).replace(scale=np.full(6, 1.5))
    for where in ("a", "b/c"):
        (tmp_path / where).mkdir(parents=True)
        ptm.write_ptm(p, tmp_path / where / "tablet.ptm", "LRGB")
    for k, where in enumerate(("a", "b/c")):
        assert main(["golden", "generate", "--datapath", "vlsi", "--count", "100", "--ptm",
                     str(tmp_path / where / "tablet.ptm"), "--out", str(tmp_path / f"set{k}")]) == 0
    capsys.readouterr()
    a, b = tmp_path / "set0", tmp_path / "set1"
    assert sorted(f.name for f in a.iterdir()) == sorted(f.name for f in b.iterdir())
    for f in a.iterdir():
        assert f.read_bytes() == (b / f.name).read_bytes(), f.name
    assert str(tmp_path) not in (a / "exp_out_0.hex").read_text()
    m = _manifest(a)
    assert m["ptm"] == {"name": "tablet.ptm", "sha256": golden.ptm_digest(ptm.read_ptm(tmp_path / "a" / "tablet.ptm")),
                        "synthetic": False}
    # checking needs the PTM itself, recognised by content
    assert main(["golden", "check", str(a), "--no-opencl"]) == 1
    assert "give it with --ptm" in capsys.readouterr().out
    assert main(["golden", "check", str(a), "--no-opencl", "--ptm", str(tmp_path / "b/c/tablet.ptm")]) == 0
    other = tmp_path / "other.ptm"
    ptm.write_ptm(p.replace(scale=np.full(6, 1.25)), other, "LRGB")
    assert main(["golden", "check", str(a), "--no-opencl", "--ptm", str(other)]) == 1
    assert "is not the PTM the set was made from" in capsys.readouterr().out


def test_check_json(gset, capsys):
    assert main(["golden", "check", str(gset), "--no-opencl", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["ok"] and doc["problems"] == [] and doc["vectors"] == _manifest(gset)["vectors"]


def test_cli_generate_prints_rate_and_regenerates_identically(tmp_path, capsys):
    args = ["golden", "generate", "--datapath", "vlsi", "--set", "acc_bits=27", "--seed", "2", "--count", "200"]
    assert main(args + ["--out", str(tmp_path / "a"), "--npz"]) == 0
    out = capsys.readouterr().out
    assert "vectors/s" in out and "corner" in out
    assert main(args + ["--out", str(tmp_path / "b"), "--npz"]) == 0
    for f in (tmp_path / "a").iterdir():
        assert f.read_bytes() == (tmp_path / "b" / f.name).read_bytes(), f.name
    assert "--out" not in (tmp_path / "a" / "exp_lum.hex").read_text().splitlines()[1]
    assert main(["golden", "check", str(tmp_path / "a"), "--no-opencl"]) == 0  # the npz regenerates too
