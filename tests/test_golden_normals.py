"""Golden vectors of the normals datapath: deterministic, every wire's values the model's, checked
by regeneration and by the OpenCL kernel; damage is found and named."""

from __future__ import annotations

import json

import numpy as np
import pytest

import golden
from rtl_model import normals as N
from ptmsim.cli import main


@pytest.fixture(scope="module")
def normals_set(tmp_path_factory):
    d = tmp_path_factory.mktemp("gn") / "set"
    m = golden.generate_stage_set("normals", N.NormalsConfig(), d, seed=3, count=600)
    return d, m


def test_a_set_is_deterministic_and_complete(normals_set, tmp_path):
    d, m = normals_set
    again = golden.generate_stage_set("normals", N.NormalsConfig(), tmp_path / "again", seed=3, count=600)
    assert again == m
    for name in m["files"]:
        assert (d / name).read_bytes() == (tmp_path / "again" / name).read_bytes()
    assert m["counts"]["corner"] > 0 and m["counts"]["concave"] == 300 and m["counts"]["random"] == 300
    assert 0 < m["valid"] < m["vectors"]
    assert golden.check(d) == []


def test_every_file_is_the_model_on_its_inputs(normals_set):
    """The files read back (sign-extended) equal the model run on the inputs and registers they hold."""
    d, m = normals_set
    files = m["files"]
    val = lambda stem: golden.decode_hex((d / f"{stem}.hex").read_bytes(), files[f"{stem}.hex"]["bits"],
                                         files[f"{stem}.hex"]["signed"])
    cfg = N.NormalsConfig()
    for case in m["cases"]:
        a, k = case["first"], case["count"]
        c = np.stack([val(f"in_coef_{i}")[a:a + k] for i in range(5)] + [np.zeros(k, np.int64)], axis=1)
        scale = [val(f"reg_scale_{i}")[a] * 2.0 ** -12 for i in range(5)] + [1.0]
        bias = [int(val(f"reg_bias_{i}")[a]) for i in range(5)] + [0]
        r = N.run_normals(cfg, c.astype(np.uint8).reshape(1, k, 6), scale, bias, trace=True)
        assert np.array_equal(val("det")[a:a + k], r.stages["det"])
        assert np.array_equal(val("quot_1")[a:a + k], r.stages["quot"][:, 1])
        assert np.array_equal(val("z")[a:a + k], r.stages["z"])
        for lane in range(3):
            assert np.array_equal(val(f"out_{lane}")[a:a + k], r.out[0, :, lane])
    # the corners reach every path: valid and not, saturated quotients among them
    corner = slice(0, m["counts"]["corner"])
    assert set(val("valid")[corner]) == {0, 1} and set(val("concave")[corner]) == {0, 1}


def test_damage_is_found(normals_set, tmp_path):
    d, m = normals_set
    import shutil

    bad = tmp_path / "bad"
    shutil.copytree(d, bad)
    lines = (bad / "z.hex").read_text().splitlines()
    i = next(k for k, ln in enumerate(lines) if not ln.startswith("//"))
    lines[i] = "0fff" if lines[i] != "0fff" else "0000"
    (bad / "z.hex").write_text("\n".join(lines) + "\n")
    (bad / "extra.hex").write_text("00\n")
    problems = golden.check(bad)
    assert "changed file (sha256 differs): z.hex" in problems and "extra file not in the manifest: extra.hex" in problems


def test_command_line_generate_and_check(tmp_path, capsys):
    out = tmp_path / "v"
    assert main(["golden", "generate", "--datapath", "normals-table", "--set", "quot_frac=9", "--seed", "2",
                 "--count", "200", "--out", str(out)]) == 0
    said = capsys.readouterr().out
    m = json.loads((out / "manifest.json").read_text())
    assert m["kind"] == "normals" and m["config"]["quot_frac"] == 9 and m["config"]["sqrt"] == "table"
    assert f"wrote {m['vectors']} vectors" in said
    assert main(["golden", "check", str(out)]) == 0
    assert "OK" in capsys.readouterr().out
    (out / "valid.hex").write_text("junk\n")
    assert main(["golden", "check", str(out)]) == 1
    assert "FAIL changed file (sha256 differs): valid.hex" in capsys.readouterr().out


def test_an_rgb_set_sums_the_channels(tmp_path):
    """--datapath normals-rgb: the three channels' inputs, the bias3 registers and the sums on file; the set
    regenerates and the kernel agrees; an LRGB --ptm is refused naming the preset."""
    cfg = N.NORMALS.preset("normals-rgb")
    d = tmp_path / "rgb"
    m = golden.generate_stage_set("normals", cfg, d, seed=4, count=300)
    assert m["config"]["channels"] == 3 and 0 < m["valid"] < m["vectors"]
    files = m["files"]
    val = lambda stem: golden.decode_hex((d / f"{stem}.hex").read_bytes(), files[f"{stem}.hex"]["bits"],
                                         files[f"{stem}.hex"]["signed"])
    for i in range(5):
        total = sum(val(f"in_coef_{ch}_{i}") for ch in "rgb")
        assert np.array_equal(val(f"sum_{i}"), total)
        assert np.array_equal(val(f"reg_bias3_{i}"), 3 * val(f"reg_bias_{i}"))
    assert golden.check(d) == []
    from rtl_model import ConfigError
    with pytest.raises(ConfigError, match="normals or normals-table preset"):
        golden.generate_stage_set("normals", cfg, tmp_path / "bad", seed=4, count=50, p=golden.default_ptm(4))
    assert not (tmp_path / "bad").exists()


def test_the_corners_hold_exact_division_ties(normals_set):
    """Texels whose exact quotient lu 2^F is half an odd integer, where RND (half up) decides: a set without
    them could not tell RND from RND_ZERO or RND_CONV (an independent implementation found none there)."""
    d, m = normals_set
    files = m["files"]
    val = lambda stem: golden.decode_hex((d / f"{stem}.hex").read_bytes(), files[f"{stem}.hex"]["bits"],
                                         files[f"{stem}.hex"]["signed"])
    f = N.NormalsConfig().quot_frac
    num, det, quot, concave = val("num_0"), val("det"), val("quot_0"), val("concave")
    ties = [(int(n), int(q)) for n, dd, q, c in zip(num, det, quot, concave)
            if c and (int(n) << (f + 1)) % int(dd) == 0 and ((int(n) << (f + 1)) // int(dd)) % 2]
    # RND rounds half up: q = q_exact + 1/2, so 2 q - 1 = 2 q_exact (0.5 -> 1, -0.5 -> 0, -1.5 -> -1)
    assert len(ties) >= 6 and {1, -1, 3, -3} <= {2 * q - 1 for _, q in ties}, ties
