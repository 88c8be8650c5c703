"""Golden vector sets: cases, files, manifest, determinism, atomic writes, scoreboard."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

import golden
import ptm
import rtl_model
from golden._hexfile import decode_hex, encode_hex
from rtl_model import _scalar
from tests.helpers import random_ptm


def _digests(d):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(d.iterdir())}


@pytest.fixture
def sets(golden_sets):
    return golden_sets


@pytest.mark.parametrize("name", list(rtl_model.PRESETS))
def test_manifest_and_files(sets, name):
    d = sets[name]
    m = json.loads((d / "manifest.json").read_text())
    assert m["tool"].startswith("ptmsim") and m["seed"] == 7 and m["config"]["arch"] == rtl_model.preset(name).arch
    assert [c["kind"] for c in m["cases"]] == ["corner", "threshold", "random", "ptm"]
    assert sum(c["count"] for c in m["cases"]) == m["vectors"] == sum(m["counts"].values())
    assert m["cases"][0]["first"] == 0
    for a, b in zip(m["cases"], m["cases"][1:]):
        assert b["first"] == a["first"] + a["count"]
    names = {p.name for p in d.iterdir()} - {"manifest.json", ptm.OUTPUT_MARKER}
    assert names == set(m["files"])
    for fname, meta in m["files"].items():
        data = (d / fname).read_bytes()
        if not fname.endswith(".hex"):
            continue
        lines = data.decode().splitlines()
        header = [ln for ln in lines if ln.startswith("//")]
        words = [ln for ln in lines if not ln.startswith("//")]
        assert len(words) == m["vectors"], fname
        assert {len(w) for w in words} == {-(-meta["bits"] // 4)}, fname  # fixed width
        assert any("seed 7" in h and m["config_hash"] in h for h in header) and any("command:" in h for h in header)
        v = decode_hex(data, meta["bits"], meta["signed"])
        lo, hi = (-(1 << (meta["bits"] - 1)), (1 << (meta["bits"] - 1)) - 1) if meta["signed"] else (0, (1 << meta["bits"]) - 1)
        assert v.min() >= lo and v.max() <= hi
    roles = {meta["role"] for meta in m["files"].values()}
    assert {"input", "expected", "source"} <= roles


def _hex_values(d, m, fname):
    meta = m["files"][fname]
    return decode_hex((d / fname).read_bytes(), meta["bits"], meta["signed"])


@pytest.mark.parametrize("name", list(rtl_model.PRESETS))
def test_expected_outputs_are_the_scalar_oracles_on_the_input_files(sets, name):
    """Not the generator against itself: every vector's inputs are read back from the hex files and
    the light and scale of its group from source.npz, evaluated by the exact rational oracle
    (rtl_model._scalar, which shares no code with the model), and compared with exp_out_*.
    (The hex light of vlsi-texel is the quantised one; the oracle quantises source.npz's float light
    itself, so the input file is checked against it too.)"""
    d, cfg = sets[name], rtl_model.preset(name)
    m = json.loads((d / "manifest.json").read_text())
    coeffs = np.stack([_hex_values(d, m, f"in_coeff_{i}.hex") for i in range(6)], axis=1)
    rgb = np.stack([_hex_values(d, m, f"in_rgb_{c}.hex") for c in range(3)], axis=1)
    out = np.stack([_hex_values(d, m, f"exp_out_{c}.hex") for c in range(3)], axis=1)
    src = np.load(d / "source.npz")
    if cfg.texel_light:
        light_in = np.stack([_hex_values(d, m, f"in_light_{k}.hex") for k in range(2)], axis=1)
    starts = list(src["group_starts"]) + [m["vectors"]]
    rows = 0
    per_texel = cfg.texel_light  # vlsi-texel's light is a per-vector input: source.npz keeps it per row
    assert len(src["lu"]) == (m["vectors"] if per_texel else len(src["group_starts"]))
    for g in range(len(src["group_starts"])):
        for row in range(starts[g], starts[g + 1]):
            i = row if per_texel else g
            light = (float(src["lu"][i]), float(src["lv"][i]))
            o = _scalar.texel_stages(cfg, coeffs[row].tolist(), rgb[row].tolist(), src["scale"][g].tolist(),
                                     src["bias"][g].tolist(), light)
            assert o["out"] == out[row].tolist(), (name, row)
            if per_texel:
                assert o["light"] == light_in[row].tolist(), (name, row)
            rows += 1
    assert rows == m["vectors"]


def test_directed_corners_and_thresholds_are_there(sets):
    d = sets["mmx"]
    m = json.loads((d / "manifest.json").read_text())
    coeffs = np.stack([decode_hex((d / f"in_coeff_{i}.hex").read_bytes(), 8, False) for i in range(6)], axis=1)
    corner = slice(0, m["counts"]["corner"])
    assert (coeffs[corner] == 0).all(axis=1).any() and (coeffs[corner] == 255).all(axis=1).any()
    lum16 = decode_hex((d / "exp_lum16.hex").read_bytes(), 16, True)
    for value in (-1, 0, 255, 256):  # one LSB either side of the clamp to 0..255
        assert (lum16 == value).any(), value
    assert m["thresholds_found"]["lum8 clamp at 255, L > 255 (PACKUSWB): 256"] > 0


def test_same_seed_same_bytes_other_seed_differs(tmp_path):
    cfg = rtl_model.preset("vlsi")
    golden.generate(cfg, tmp_path / "a", seed=3, count=300)
    golden.generate(cfg, tmp_path / "b", seed=3, count=300)
    golden.generate(cfg, tmp_path / "c", seed=4, count=300)
    assert _digests(tmp_path / "a") == _digests(tmp_path / "b")
    assert _digests(tmp_path / "a") != _digests(tmp_path / "c")


def test_a_failed_generation_leaves_the_previous_set(tmp_path, sets):
    d = tmp_path / "set"
    golden.generate(rtl_model.preset("mmx"), d, seed=1, count=100)
    before = _digests(d)
    bad = random_ptm(np.random.default_rng(0), 3, 3, "RGB")
    with pytest.raises(ptm.PtmError, match="LRGB"):
        golden.generate(rtl_model.preset("mmx"), d, seed=2, count=100, p=bad)
    assert _digests(d) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["set"]


@pytest.mark.parametrize("name", list(rtl_model.PRESETS))
def test_scoreboard_entry_matches_the_files(sets, name):
    d = sets[name]
    m = json.loads((d / "manifest.json").read_text())
    files = {f[:-4]: decode_hex((d / f).read_bytes(), meta["bits"], meta["signed"])
             for f, meta in m["files"].items() if f.endswith(".hex")}
    src = np.load(d / "source.npz")
    starts = list(src["group_starts"])
    cfg = rtl_model.preset(name)
    for vec in (0, m["counts"]["corner"] + 1, m["vectors"] - 1):
        g = max(i for i, s in enumerate(starts) if s <= vec)
        light = (src["lu"][vec], src["lv"][vec]) if cfg.texel_light else (src["lu"][g], src["lv"][g])
        stages = golden.expected_stages(cfg, [int(files[f"in_coeff_{i}"][vec]) for i in range(6)],
                                        [int(files[f"in_rgb_{i}"][vec]) for i in range(3)],
                                        src["scale"][g].tolist(), src["bias"][g].tolist(), light)
        for stem, value in stages.items():
            assert int(files[stem][vec]) == value, (vec, stem)


def test_hex_encoding_is_twos_complement_fixed_width():
    assert encode_hex(np.array([-1, 0, 5, -32768]), 16, ["h"]) == b"// h\nffff\n0000\n0005\n8000\n"
    assert encode_hex(np.array([-1, 2]), 13, []) == b"1fff\n0002\n"
    assert decode_hex(b"// c\n1fff\n0002\n", 13, True).tolist() == [-1, 2]
