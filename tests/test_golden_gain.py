"""Golden sets of the diffuse-gain stage: generated, checked, damage found; the kernel re-evaluates."""

from __future__ import annotations

import dataclasses
import shutil

import numpy as np
import pytest

import golden
import kernels
import ptm
from golden._hexfile import decode_hex
from ptmsim.cli import main
from rtl_model import gain as G


@pytest.fixture(scope="module")
def gain_set(tmp_path_factory):
    d = tmp_path_factory.mktemp("gain") / "set"
    assert main(["golden", "generate", "--datapath", "gain", "--count", "400", "--set", "term_frac=10",
                 "--out", str(d)]) == 0
    return d


def test_a_set_checks_and_holds_its_cases(gain_set, capsys):
    assert main(["golden", "check", str(gain_set)]) == 0
    assert "every output re-evaluated by the OpenCL kernel agrees" in capsys.readouterr().out
    m = golden.read_manifest(gain_set)
    assert m["kind"] == "gain" and m["config"]["term_frac"] == 10 and m["counts"]["random"] == 400
    gains = {c["g"] for c in m["cases"] if c["kind"] == "corner"}
    assert {1.0, 100.0} <= gains and min(gains) < 2.0 ** -8
    # the corner cases hold the quotient wire's ends and both valid values
    q = decode_hex((gain_set / "in_quot_0.hex").read_bytes(), 14, True)
    assert q.min() == -(1 << 13) and q.max() == (1 << 13) - 1
    v = decode_hex((gain_set / "in_valid.hex").read_bytes(), 1, False)
    assert 0 < v.sum() < v.size


def test_the_out_files_are_the_oracles(gain_set):
    m = golden.read_manifest(gain_set)
    cfg = G.GAIN.config_from_dict(m["config"])

    def val(stem):
        f = m["files"][f"{stem}.hex"]
        return decode_hex((gain_set / f"{stem}.hex").read_bytes(), f["bits"], f["signed"])

    c = np.stack([val(f"in_coef_{i}") for i in range(6)], axis=1)
    q0, q1, v = val("in_quot_0"), val("in_quot_1"), val("in_valid")
    out = np.stack([val(f"out_{i}") for i in range(6)], axis=1)
    rng = np.random.default_rng(3)
    for case in m["cases"]:
        for t in rng.integers(case["first"], case["first"] + case["count"], 5):
            want, _ = G.oracle_texel(cfg, c[t], int(q0[t]), int(q1[t]), bool(v[t]), case["scale"], case["bias"],
                                     case["g"])
            assert list(out[t]) == want, (case["kind"], t)


def test_damage_and_a_wrong_kernel_are_found(gain_set, tmp_path, monkeypatch, capsys):
    d = tmp_path / "copy"
    shutil.copytree(gain_set, d)
    f = d / "lin3.hex"
    f.write_bytes(f.read_bytes().replace(b"\n0", b"\n1", 1))
    assert main(["golden", "check", str(d)]) == 1
    assert "changed file (sha256 differs): lin3.hex" in capsys.readouterr().out
    real = kernels.STAGE_KERNELS["gain"]

    def wrong(*args, **kw):
        r = real.run(*args, **kw)
        out = r.out.copy()
        out[0, 5] += 1
        return dataclasses.replace(r, out=out)

    monkeypatch.setitem(kernels.STAGE_KERNELS, "gain", dataclasses.replace(real, run=wrong))
    problems = golden.check(gain_set)
    assert problems and all("kernel out_5 differs" in p for p in problems)


def test_relight_through_the_fixed_point_gain(tmp_path, fitted, capsys):
    src = tmp_path / "p.ptm"
    ptm.write_ptm(fitted["LRGB"], src)
    outs = {}
    for engine in ("model", "opencl"):
        png = tmp_path / f"{engine}.png"
        assert main(["relight", str(src), "--light", "0.3", "0.2", "--diffuse-gain", "2.5", "--engine", engine,
                     "--gain-datapath", "gain", "-o", str(png)]) == 0
        assert "by the fixed-point stage gain" in capsys.readouterr().out
        from PIL import Image

        outs[engine] = np.asarray(Image.open(png))
    assert np.array_equal(outs["model"], outs["opencl"])
    assert main(["relight", str(src), "--light", "0", "0", "--engine", "model", "--gain-datapath", "gain",
                 "-o", str(tmp_path / "x.png")]) == 1
    assert "give --diffuse-gain" in capsys.readouterr().err
