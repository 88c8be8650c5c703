"""Golden sets of the specular unit: generated, checked against the oracle, damage found; the kernel re-evaluates."""

from __future__ import annotations

import dataclasses
import shutil

import numpy as np
import pytest

import golden
import kernels
from golden._hexfile import decode_hex
from ptmsim.cli import main
from rtl_model import specular as SP


@pytest.fixture(scope="module", params=["specular", "specular-squaring"])
def spec_set(request, tmp_path_factory):
    d = tmp_path_factory.mktemp("spec") / request.param
    assert main(["golden", "generate", "--datapath", request.param, "--count", "300", "--out", str(d)]) == 0
    return d


def test_a_set_checks_and_is_the_oracle(spec_set, capsys):
    assert main(["golden", "check", str(spec_set)]) == 0
    assert "every output re-evaluated by the OpenCL kernel agrees" in capsys.readouterr().out
    m = golden.read_manifest(spec_set)
    cfg = SP.SPECULAR.config_from_dict(m["config"])
    assert m["kind"] == "specular" and m["counts"]["random"] == 300

    def val(stem):
        f = m["files"][f"{stem}.hex"]
        return decode_hex((spec_set / f"{stem}.hex").read_bytes(), f["bits"], f["signed"])

    q0, q1, z, v = val("in_quot_0"), val("in_quot_1"), val("in_z"), val("in_valid")
    dif = np.stack([val(f"in_diffuse_{c}") for c in range(3)], axis=1)
    out = np.stack([val(f"out_{c}") for c in range(3)], axis=1)
    rng = np.random.default_rng(2)
    for case in m["cases"]:
        if cfg.power == "table":  # the frame's ROM is in the set, as the document's formula
            t = decode_hex((spec_set / case["table"]).read_bytes(), cfg.pow_frac + 1, False)
            assert np.array_equal(t, SP.power_table(cfg, case["n"]))
        for i in rng.integers(case["first"], case["first"] + case["count"], 6):
            want = SP.oracle_texel(cfg, int(q0[i]), int(q1[i]), int(z[i]), bool(v[i]), dif[i], tuple(case["light"]),
                                   case["kd"], case["ks"], case["n"])
            assert list(out[i]) == want, (case["kind"], i)


def test_damage_and_a_wrong_kernel_are_found(spec_set, tmp_path, monkeypatch, capsys):
    d = tmp_path / "copy"
    shutil.copytree(spec_set, d)
    f = d / "ndoth.hex"
    f.write_bytes(f.read_bytes().replace(b"\n0", b"\n1", 1))
    assert main(["golden", "check", str(d)]) == 1
    assert "changed file (sha256 differs): ndoth.hex" in capsys.readouterr().out
    real = kernels.STAGE_KERNELS["specular"]

    def wrong(*args, **kw):
        r = real.run(*args, **kw)
        out = r.out.copy()
        out[0, 1] ^= 1
        return dataclasses.replace(r, out=out)

    monkeypatch.setitem(kernels.STAGE_KERNELS, "specular", dataclasses.replace(real, run=wrong))
    problems = golden.check(spec_set)
    assert problems and all("kernel out_1 differs" in p for p in problems)


#: Configs whose sets must reach every threshold bin too: a coarser and a finer N.H, wider h, a coarse kd and
#: ks register (P = FK + 6, the finest power whose every KS the register holds), squaring.
VARIANTS = {"specular": [dict(dot_frac=8), dict(half_frac=16, dot_frac=16), dict(coef_frac=4, pow_frac=10)],
            "specular-squaring": [dict(pow_frac=8, dot_round="RND_CONV")]}


@pytest.mark.parametrize("preset,fields", [(p, {}) for p in VARIANTS] + [(p, f) for p, fs in VARIANTS.items() for f in fs])
def test_every_threshold_bin_has_vectors(tmp_path, preset, fields):
    """The directed corners reach what random normals reach about once in 2^(F + FH - D) draws: N.H at
    dot_round's tie and one LSB either side, at the clamp and the saturation; mix at the output byte's tie
    and one LSB either side. Every bin the coverage counts (`SpecularStage.thresholds`) holds vectors."""
    from rtl_model import Rounding
    from tests.helpers import stage_set_wires

    conv = {k: Rounding.parse(v) if k.endswith("_round") else v for k, v in fields.items()}
    cfg = SP.SPECULAR.preset(preset).replace(**conv)
    golden.generate_stage_set("specular", cfg, tmp_path / "set", seed=3, count=200)
    th = SP.SPECULAR.thresholds(cfg, stage_set_wires(SP.SPECULAR, cfg, tmp_path / "set"))
    hits = {f"{name}: {p}": int(np.count_nonzero(np.asarray(v).reshape(-1) == p)) for name, (v, pts) in th.items()
            for p in pts}
    missing = [k for k, n in hits.items() if n == 0]
    assert len(hits) == 15 and not missing, (missing, hits)
