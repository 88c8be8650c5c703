"""The byte mip-map datapath (rtl_model.mip) against its oracle, ptm's bytes method and its golden set."""

from __future__ import annotations

import json

import numpy as np
import pytest

import golden
import ptm
from rtl_model import ConfigError, Rounding
from rtl_model import mip as M
from ptmsim.cli import main


@pytest.mark.parametrize("rounding", list(Rounding))
def test_every_sum_equals_the_oracle(rounding):
    """All 1021 sums (each tie s = 4k + 2 among them) in every rounding mode; every traced value on its wire."""
    cfg = M.MipConfig(rounding=rounding)
    sums = np.arange(1021)
    quads = np.stack([(sums + k) // 4 for k in range(4)], axis=1).astype(np.uint8)
    st = M.run_mip(cfg, quads).stages
    assert np.array_equal(st["sum"], sums)
    want = [M.oracle_quad(cfg, list(q))[1] for q in quads]
    assert st["out"].tolist() == want
    formats = {w.stage: w.format() for w in M.mip_wires(cfg)}
    for name, v in st.items():
        assert formats[name].contains(v), name


@pytest.mark.parametrize("rounding", ["RND", "TRN"])
def test_ptms_bytes_method_is_this_datapath(rng, rounding):
    p = ptm.Ptm(rng.integers(0, 256, (9, 7, 6), dtype=np.uint8), rng.integers(0, 256, (9, 7, 3), dtype=np.uint8),
                np.ones(6), np.zeros(6, int))
    q = ptm.mip_level(p, "bytes", rounding)
    from ptm._mip import _pad_even

    pad = _pad_even(p.coeffs)  # 9 x 7: the last row and column repeated
    blocks = np.stack([pad[0::2, 0::2], pad[1::2, 0::2], pad[0::2, 1::2], pad[1::2, 1::2]], axis=-1)  # (5, 4, 6, 4)
    st = M.run_mip(M.MipConfig(rounding=Rounding[rounding]), blocks.reshape(-1, 4)).stages
    assert np.array_equal(st["out"].reshape(q.coeffs.shape), q.coeffs)


def test_golden_set_generates_checks_and_finds_damage(tmp_path, capsys):
    out = tmp_path / "mip"
    assert main(["golden", "generate", "--datapath", "mip", "--set", "rounding=RND_CONV", "--seed", "1",
                 "--count", "100", "--out", str(out)]) == 0
    m = json.loads((out / "manifest.json").read_text())
    assert m["kind"] == "mip" and m["config"]["rounding"] == "RND_CONV" and m["vectors"] == 1021 + 6 + 100
    vals = golden.decode_hex((out / "out.hex").read_bytes(), 8, False)
    sums = golden.decode_hex((out / "sum.hex").read_bytes(), 10, False)
    cfg = M.MipConfig(rounding=Rounding.RND_CONV)
    assert all(o == M.oracle_quad(cfg, [s, 0, 0, 0])[1] for o, s in zip(vals, sums))
    capsys.readouterr()
    assert main(["golden", "check", str(out)]) == 0
    said = capsys.readouterr().out
    assert "OK" in said and "OpenCL" not in said
    (out / "sum.hex").write_text("000\n")
    assert main(["golden", "check", str(out)]) == 1
    assert "changed file (sha256 differs): sum.hex" in capsys.readouterr().out


def test_refusals():
    with pytest.raises(ConfigError, match="uint8"):
        M.run_mip(M.MipConfig(), np.zeros((3, 4), np.int64))
    with pytest.raises(ConfigError, match="no such field of the byte mip datapath; fields: rounding"):
        M.MIP.apply_settings(M.MipConfig(), ["bits=9"])
    with pytest.raises(ConfigError, match="unknown mip datapath"):
        M.MIP.preset("vlsi")
