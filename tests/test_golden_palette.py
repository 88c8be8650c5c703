"""Golden sets of the palette lookup datapaths: generated, checked, damage found; the kernel re-evaluates."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import golden
import kernels
import ptm
from golden._hexfile import decode_hex
from ptmsim.cli import main
from rtl_model import lookup as L


@pytest.fixture(scope="module")
def golden_set(tmp_path_factory):
    d = tmp_path_factory.mktemp("pal") / "set"
    assert main(["golden", "generate", "--datapath", "vlsi-lut", "--count", "300", "--out", str(d)]) == 0
    return d


def test_a_set_checks_and_regenerates(golden_set, capsys):
    assert main(["golden", "check", str(golden_set)]) == 0
    assert "OK" in capsys.readouterr().out
    m = json.loads((golden_set / "manifest.json").read_text())
    assert m["kind"] == "palette" and set(m["forms"]) == {"lut", "clut"} and len(m["lights"]) == 8
    # every entry the index uses appears among the texels
    q = golden._palette._inputs(0, None)[False]
    used = np.unique(q.palette.index)
    idx = decode_hex((golden_set / "lut.texel_index.hex").read_bytes(), 8, False)
    assert set(used) <= set(idx.tolist())


def test_the_files_are_the_model(golden_set):
    m = json.loads((golden_set / "manifest.json").read_text())
    q = golden._palette._inputs(0, None)[False]
    cfg = L.LOOKUP.preset("vlsi-lut")
    texels = np.array(m["forms"]["lut"]["texels"])
    t = texels.size
    lum = decode_hex((golden_set / "lut.texel_lum_lookup.hex").read_bytes(), 13, False)
    out0 = decode_hex((golden_set / "lut.texel_out_0.hex").read_bytes(), 8, False)
    for j, light in enumerate(m["lights"]):
        ev = L.run_lookup(q, tuple(light), cfg)
        img = ev.out.reshape(-1, 3)[texels]
        assert np.array_equal(out0[j * t:(j + 1) * t], img[:, 0])
        assert np.array_equal(lum[j * t:(j + 1) * t], ev.registers["entries"]["lum_table"][q.palette.index.reshape(-1)[texels]])


def test_damage_is_found(golden_set, tmp_path, capsys):
    import shutil

    d = tmp_path / "copy"
    shutil.copytree(golden_set, d)
    f = d / "clut.texel_out_1.hex"
    f.write_bytes(f.read_bytes().replace(b"\n0", b"\n1", 1))
    (d / "stray.hex").write_text("00\n")
    assert main(["golden", "check", str(d)]) == 1
    err = capsys.readouterr().out
    assert "changed file (sha256 differs): clut.texel_out_1.hex" in err and "extra file" in err


def test_the_kernel_check_finds_a_wrong_kernel(golden_set, monkeypatch):
    real = kernels.PaletteSession.run

    def wrong(self, light, cfg):
        r = real(self, light, cfg)
        image = r.out.copy()
        image[0, 0, 2] ^= 1
        return dataclasses.replace(r, out=image)

    monkeypatch.setattr(kernels.PaletteSession, "run", wrong)
    m = golden.read_manifest(golden_set)
    texels = m["forms"]["lut"]["texels"]
    assert 0 in texels  # texel 0 is the first of its entry's texels: always among them
    problems = golden.check(golden_set)
    assert problems and all("out_2 differs in frame" in p for p in problems)


def test_a_set_from_a_ptm_needs_that_ptm(tmp_path, fitted, capsys):
    q = ptm.palettise(fitted["LRGB"], 40, colour_in_table=True)
    f = tmp_path / "c.ptm"
    ptm.write_ptm(q, f, "PTM_C_LUT")
    d = tmp_path / "set"
    assert main(["golden", "generate", "--datapath", "mmx-lut", "--count", "50", "--ptm", str(f), "--out", str(d)]) == 0
    m = golden.read_manifest(d)
    assert m["forms"]["clut"]["entries"] == q.palette.entries and m["forms"]["clut"]["ptm_sha256"] == golden.palette_digest(
        ptm.read_ptm(f))
    assert main(["golden", "check", str(d), "--ptm", str(f)]) == 0
    assert main(["golden", "check", str(d)]) == 1
    assert "give it with --ptm" in capsys.readouterr().out
    other = tmp_path / "o.ptm"
    ptm.write_ptm(ptm.palettise(fitted["LRGB"], 12), other, "PTM_LUT")
    assert main(["golden", "check", str(d), "--ptm", str(other)]) == 1
    assert "not the PTM the set was made from" in capsys.readouterr().out


def test_an_rgb_ptms_set(tmp_path, fitted, capsys):
    """An RGB PTM's palette: both forms, no colour files, the channels' indices as three lanes; the files
    are the model's per-polynomial tables read by each texel's indices; the set checks (kernel included)."""
    q = ptm.palettise(fitted["RGB"], 24)
    f = tmp_path / "rgb.ptm"
    ptm.write_ptm(q, f, "PTM_LUT")
    d = tmp_path / "set"
    assert main(["golden", "generate", "--datapath", "mmx-wide-lut", "--count", "60", "--ptm", str(f),
                 "--out", str(d)]) == 0
    m = golden.read_manifest(d)
    assert {v["ptm_kind"] for v in m["forms"].values()} == {"RGB"}
    names = set(m["files"])
    assert not any("rgb" in n or "colour" in n for n in names)
    assert {"lut.texel_index_0.hex", "lut.texel_index_2.hex", "clut.texel_index.hex", "clut.table_17.hex"} <= names
    cfg = L.LOOKUP.preset("mmx-wide-lut")
    texels = np.array(m["forms"]["lut"]["texels"])
    t, k = texels.size, m["forms"]["lut"]["entries"]
    out_table = decode_hex((d / "lut.entry_out_table.hex").read_bytes(), 8, False)
    index_b = decode_hex((d / "lut.texel_index_2.hex").read_bytes(), 8, False)
    out_b = decode_hex((d / "lut.texel_out_2.hex").read_bytes(), 8, False)
    for j, light in enumerate(m["lights"]):
        table_j = out_table[j * k:(j + 1) * k]
        assert np.array_equal(out_b[j * t:(j + 1) * t], table_j[index_b[j * t:(j + 1) * t]])  # B reads its entry
        img = L.run_lookup(q, tuple(light), cfg).out.reshape(-1, 3)[texels]
        assert np.array_equal(out_b[j * t:(j + 1) * t], img[:, 2])
    assert main(["golden", "check", str(d), "--ptm", str(f)]) == 0
    assert "OK" in capsys.readouterr().out
