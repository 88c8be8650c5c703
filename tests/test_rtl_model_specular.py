"""The fixed-point specular unit (rtl_model.specular) against its scalar oracle and the float64 highlight, and
the command line's fixed-point specular enhancement."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import engines
import ptm
import rtl_model
from ptmsim.cli import main
from rtl_model import ConfigError, Rounding
from rtl_model import normals as N
from rtl_model import specular as SP
from tests.helpers import examples

ROUNDINGS = st.sampled_from(list(Rounding))


@st.composite
def specular_configs(draw):
    f = draw(st.integers(4, 12))  # the normals datapath's host limit at its u4.12 scale registers
    return SP.SpecularConfig(name="drawn", normals=N.NormalsConfig(quot_frac=f, sqrt_table_bits=8),
                             half_frac=draw(st.integers(4, 20)), dot_frac=draw(st.integers(2, 20)),
                             dot_round=draw(ROUNDINGS), power=draw(st.sampled_from(SP.POWERS)),
                             table_bits=draw(st.integers(1, 12)), pow_frac=draw(st.integers(1, 20)),
                             pow_round=draw(ROUNDINGS), coef_frac=draw(st.integers(1, 16)))


@settings(max_examples=examples(150), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cfg=specular_configs(), seed=st.integers(0, 2**31), lu=st.floats(-1.5, 1.5), lv=st.floats(-1.5, 1.5),
       kd=st.floats(0, 3), ks=st.floats(0, 3), n_int=st.integers(1, 200), n_real=st.floats(0.01, 300))
def test_drawn_configs_equal_the_oracle(cfg, seed, lu, lv, kd, ks, n_int, n_real):
    rng = np.random.default_rng(seed)
    f, k = cfg.normals.quot_frac, 20
    n = n_int if cfg.power == "squaring" else n_real
    # unit normals in the quotient and z wires, some rounded past the unit sphere, and the wires' ends
    th, ph = rng.uniform(0, 2 * np.pi, k), rng.uniform(0, np.pi / 2, k)
    quot = np.rint(np.stack([np.sin(ph) * np.cos(th), np.sin(ph) * np.sin(th)], axis=1) * 2 ** f).astype(np.int64)
    z = np.rint(np.cos(ph) * 2 ** f).astype(np.int64)
    quot[0], z[0] = [(1 << (f + 1)) - 1, -(1 << (f + 1))], (1 << (f + 1)) - 1
    valid = rng.integers(0, 4, k) > 0
    diffuse = rng.integers(0, 256, (k, 3))
    r = SP.run_specular(cfg, quot, z, valid, diffuse, (lu, lv), kd, ks, n, trace=True)
    for t in range(k):
        want = SP.oracle_texel(cfg, int(quot[t, 0]), int(quot[t, 1]), int(z[t]), bool(valid[t]), diffuse[t], (lu, lv),
                               kd, ks, n)
        assert list(r.out[t]) == want, t
    assert np.array_equal(SP.run_specular(cfg, quot, z, valid, diffuse, (lu, lv), kd, ks, n).out, r.out)
    # the out events: bytes whose rounded sum passed 255 (the diffuse term alone where not valid)
    sh = cfg.coef_frac + cfg.pow_frac
    kd_reg = SP.specular_frame(cfg, (lu, lv), kd, ks, n).kd
    summed = np.where(valid[:, None], r.stages["mix"], kd_reg * diffuse * (1 << cfg.pow_frac))
    assert r.events["out"] == int(np.count_nonzero((summed + (1 << (sh - 1))) >> sh > 255))


def _highlights(cfg, p, light, ks, n):
    nr = N.run_normals(cfg.normals, p.coeffs, p.scale, p.bias, carry=True)
    diffuse = np.zeros(p.coeffs.shape[:2] + (3,), np.uint8)
    r = SP.run_specular(cfg, nr.carry["quot"], nr.carry["z"], nr.valid, diffuse, light, 0.0, ks, n, trace=True)
    fixed = r.stages["spec"] / 2.0 ** (cfg.coef_frac + cfg.pow_frac)
    nf = ptm.normals(p).normals
    want = 255 * ks * np.clip(nf @ SP.half_vector(*light), 0, None) ** n
    return np.abs(fixed - want)[nr.valid]


@pytest.mark.parametrize("name", list(SP.SPECULAR_PRESETS))
def test_the_presets_highlight_is_the_float_highlight_within_its_steps(fitted, name):
    p = fitted["LRGB"]
    cfg = SP.SPECULAR.preset(name)
    f, d, k, pf = cfg.normals.quot_frac, cfg.dot_frac, cfg.table_bits, cfg.pow_frac
    for light, ks, n in (((0.3, 0.2), 1.0, 20), ((0.8, -0.3), 0.5, 64), ((0.0, 0.0), 2.0, 5)):
        err = _highlights(cfg, p, light, ks, n)
        # N.H off by the normal's steps (the quotients' half LSB per component, the root's) and the dot's rounding,
        # the table's bin (floored), the power's own roundings; x^n moves by at most n times its argument's error
        dx = 4 * 2.0 ** -f + 2.0 ** -(d + 1) + (2.0 ** -k if cfg.power == "table" else 0.0)
        bound = 255 * ks * (n * dx + (n + 1) * 2.0 ** -pf) + 2.0 ** -cfg.coef_frac * 255 * 2
        assert err.max() <= bound, (light, err.max(), bound)


def test_the_image_is_the_datapath_plus_the_highlight(fitted):
    p = fitted["LRGB"]
    cfg = SP.SPECULAR.preset("specular")
    dcfg = rtl_model.preset("vlsi")
    img, ev = engines.specular_image(p, cfg, (0.3, 0.2), 1.0, 0.5, 20, dcfg, "model")
    ref = ptm.specular(p, (0.3, 0.2), 1.0, 0.5, 20)
    assert np.abs(img.astype(int) - ref).max() <= 3
    # ks = 0: the datapath's own image, kd = 1 exactly representable
    img0, _ = engines.specular_image(p, cfg, (0.3, 0.2), 1.0, 0.0, 20, dcfg, "model")
    assert np.array_equal(img0, rtl_model.evaluate(p, (0.3, 0.2), dcfg))


def test_refusals():
    cfg = SP.SPECULAR.preset("specular-squaring")
    with pytest.raises(ConfigError, match="integer 1..1024") as e:
        SP.specular_frame(cfg, (0, 0), 1, 1, 2.5)
    assert e.value.field == "specular"
    for kd, ks, n in ((-1, 1, 2), (1, 101, 2), (1, 1, 0), (1, 1, 1e5)):
        with pytest.raises(ConfigError) as e:
            SP.specular_frame(SP.SpecularConfig(), (0, 0), kd, ks, n)
        assert e.value.field == "specular"
    with pytest.raises(ConfigError) as e:
        SP.SpecularConfig(power="cordic")
    assert e.value.field == "power"
    cfg = SP.SPECULAR.configure("specular", ["table_bits=6", "normals.quot_frac=10"])
    assert cfg.table_bits == 6 and cfg.normals.quot_frac == 10


def test_command_line(tmp_path, fitted, capsys):
    src = tmp_path / "p.ptm"
    ptm.write_ptm(fitted["LRGB"], src)
    from PIL import Image

    imgs = {}
    for engine in ("model", "opencl"):
        png = tmp_path / f"{engine}.png"
        assert main(["relight", str(src), "--light", "0.3", "0.2", "--specular", "1", "0.5", "20", "--engine", engine,
                     "--datapath", "vlsi", "-o", str(png)]) == 0
        assert "by the fixed-point unit specular" in capsys.readouterr().out
        imgs[engine] = np.asarray(Image.open(png))
    assert np.array_equal(imgs["model"], imgs["opencl"])
    want, _ = engines.specular_image(fitted["LRGB"], SP.SPECULAR.preset("specular"), (0.3, 0.2), 1, 0.5, 20,
                                     rtl_model.preset("vlsi"), "model")
    assert np.array_equal(imgs["model"], want)
    assert main(["relight", str(src), "--light", "0", "0", "--specular-datapath", "specular", "-o",
                 str(tmp_path / "x.png")]) == 1
    assert "--specular-datapath selects" in capsys.readouterr().err


@pytest.mark.parametrize("name", list(SP.SPECULAR_PRESETS))
def test_the_kernel_equals_the_model(fitted, ctx, name):
    import kernels

    p = fitted["LRGB"]
    base = SP.SPECULAR.preset(name)
    cfgs = [base, base.replace(dot_frac=7, dot_round=Rounding.TRN, table_bits=9, pow_frac=9, pow_round=Rounding.RND_CONV,
                               coef_frac=5)]
    for cfg in cfgs:
        nr = N.run_normals(cfg.normals, p.coeffs, p.scale, p.bias, carry=True)
        kn = kernels.run_normals_ptm(cfg.normals, p, carry=True, context=ctx)
        valid = kn.valid
        assert np.array_equal(valid, nr.valid) and np.array_equal(kn.carry["quot"][valid], nr.carry["quot"][valid])
        assert np.array_equal(kn.carry["z"], np.where(nr.valid, nr.carry["z"], 0))
        diffuse = rtl_model.evaluate(p, (0.3, 0.2), rtl_model.preset("vlsi"))
        for light, kd, ks, n in (((0.3, 0.2), 1.0, 0.5, 20), ((0.9, -0.2), 0.7, 3.0, 64), ((1.5, 0.3), 1.2, 0.3, 5)):
            m = SP.run_specular(cfg, nr.carry["quot"], nr.carry["z"], nr.valid, diffuse, light, kd, ks, n)
            k = kernels.run_specular(cfg, nr.carry["quot"], nr.carry["z"], nr.valid, diffuse, light, kd, ks, n, ctx)
            assert np.array_equal(k.out, m.out) and k.events == m.events, light
        # random normals, valid bits and colours, the wires' ends among them
        rng = np.random.default_rng(5)
        f = cfg.normals.quot_frac
        q = rng.integers(-(1 << (f + 1)), 1 << (f + 1), (4000, 2))
        zz = rng.integers(0, 1 << (f + 1), 4000)
        v = rng.integers(0, 2, 4000).astype(bool)
        dif = rng.integers(0, 256, (4000, 3))
        m = SP.run_specular(cfg, q, zz, v, dif, (-0.4, 0.7), 2.0, 1.5, 9)
        k = kernels.run_specular(cfg, q, zz, v, dif, (-0.4, 0.7), 2.0, 1.5, 9, ctx)
        assert np.array_equal(k.out, m.out) and k.events == m.events


def test_texels_without_a_normal_saturate_and_count_like_the_others():
    """docs/reflectance.md: where valid is 0, out_c = RND(KD D_c / 2^FK), SAT to 255, counted as out events."""
    cfg = SP.SpecularConfig()
    quot = np.zeros((3, 2), np.int64)
    z = np.full(3, 1 << cfg.normals.quot_frac, np.int64)
    valid = np.array([False, False, True])
    diffuse = np.array([[255, 2, 0], [3, 1, 0], [255, 0, 0]], np.int64)
    r = SP.run_specular(cfg, quot, z, valid, diffuse, (0.0, 0.0), 100.0, 0.0, 20)
    # 100 x 255 saturates; 100 x 2 = 200, 100 x 3 = 300 saturates, 100 x 1 = 100; the valid texel alike (ks 0)
    assert r.out.tolist() == [[255, 200, 0], [255, 100, 0], [255, 0, 0]]
    assert r.events["out"] == 3 and r.events["invalid"] == 2
