"""The fixed-point diffuse-gain stage (rtl_model.gain) against its scalar oracle, an independent reading of
docs/reflectance.md (tests/oracle/gain_reading.py, written from the document alone), the float64 diffuse
gain, and its OpenCL kernel."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import engines
import kernels
import ptm
from rtl_model import ConfigError, Format, Rounding
from rtl_model import gain as G
from rtl_model import normals as N
from tests.helpers import examples
from tests.strategies import gain_configs


def _inputs(rng, cfg, k):
    f = cfg.normals.quot_frac
    c = rng.integers(0, 256, (k, 6), dtype=np.uint8)
    q = rng.integers(-(1 << (f + 1)), 1 << (f + 1), (k, 2))
    q[: k // 4] = rng.integers(-(1 << f), (1 << f) + 1, (k // 4, 2))  # most valid texels' maxima lie in the disk
    q[0], q[1] = [-(1 << (f + 1)), -(1 << (f + 1))], [(1 << (f + 1)) - 1, (1 << (f + 1)) - 1]  # the wire's ends
    valid = rng.integers(0, 2, k).astype(bool)
    return c, q, valid


def _scales(rng, cfg):
    sf = cfg.normals.scale_fmt
    hi = sf.real(sf.max_raw)
    return rng.uniform(min(hi, 2.0 ** -sf.frac_bits), hi, 6)


@settings(max_examples=examples(120), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cfg=gain_configs(), seed=st.integers(0, 2**31), g=st.floats(0.05, 100.0))
def test_drawn_configs_equal_both_oracles(cfg, seed, g):
    from tests.oracle.gain_reading import gain_texel

    rng = np.random.default_rng(seed)
    c, q, valid = _inputs(rng, cfg, 24)
    scale, bias = _scales(rng, cfg), rng.integers(0, 256, 6)
    try:
        r = G.run_gain(cfg, c, q, valid, scale, bias, g, trace=True)
    except ConfigError as e:
        assert e.field == "gain"  # g below the register's LSB
        return
    nc = cfg.normals
    total = 0
    for t in range(c.shape[0]):
        want, sat = G.oracle_texel(cfg, c[t], int(q[t, 0]), int(q[t, 1]), bool(valid[t]), scale, bias, g)
        other, sat2 = gain_texel(list(map(int, c[t])), int(q[t, 0]), int(q[t, 1]), bool(valid[t]), list(scale),
                                 list(map(int, bias)), g, scale_bits=nc.scale_fmt.bits, scale_frac=nc.scale_fmt.frac_bits,
                                 quot_frac=nc.quot_frac, gain_frac=cfg.gain_frac, term_frac=cfg.term_frac,
                                 term_round=cfg.term_round.name, out_bits=cfg.out_bits, out_frac=cfg.out_frac,
                                 out_round=cfg.out_round.name)
        assert list(r.out[t]) == want == other, t
        assert sat == sat2
        total += sat
    assert r.events["out"] == total and r.events["invalid"] == int(np.count_nonzero(~valid))
    untraced = G.run_gain(cfg, c, q, valid, scale, bias, g)
    assert np.array_equal(untraced.out, r.out) and untraced.events == r.events


def test_the_preset_is_the_float_gain_within_its_steps(fitted):
    p = fitted["LRGB"]
    cfg = G.GAIN.preset("gain")
    nr = N.run_normals(cfg.normals, p.coeffs, p.scale, p.bias, carry=True)
    for g in (0.25, 1.0, 3.0, 20.0):
        r = G.run_gain(cfg, p.coeffs, nr.carry["quot"], nr.valid, p.scale, p.bias, g)
        words = r.out / 2.0 ** cfg.out_frac
        want = ptm.diffuse_gain(p, g).coeffs
        v = nr.valid
        assert v.mean() > 0.9
        err = np.abs(words[v] - want[v]).max(axis=0)
        # curvature: g times the scale register's half step on |c - b| <= 255, and the output's half LSB
        step = 255 * 2.0 ** -13
        assert err[:3].max() < g * step + 2.0 ** -9 + 1e-9
        # slope and constant follow (u0, v0): a quotient off the float maximum by its half LSB 2^-(F+1), doubled
        # for the scale registers' rounding of the polynomial it is the maximum of
        A = np.abs(p.dequantised()[v]).max(axis=0)
        dl = 2.0 ** -cfg.normals.quot_frac
        assert err[3:5].max() < abs(1 - g) * ((2 * A[0] + A[2]) * dl + 2 * step) + step + 2.0 ** -9
        assert err[5] < abs(1 - g) * ((A[0] + A[1] + A[2]) * 2 * dl + 3 * step) + step + 2.0 ** -9
        if g == 1.0:  # the identity on every valid texel, up to the registers and the output rounding
            a = (p.coeffs.astype(float) - p.bias) * (np.round(p.scale * 2 ** 12) / 2 ** 12)
            assert np.abs(words[v] - a[v]).max() <= 2.0 ** -9


def test_gain_ptm_renders_like_the_float_gain(fitted):
    p = fitted["LRGB"]
    cfg = G.GainConfig()
    for g in (0.5, 2.0):
        q, ev = engines.gain_ptm(p, cfg, g, "model")
        ref = ptm.diffuse_gain_ptm(p, g)
        worst = max(int(np.abs(ptm.relight(q, l).image.astype(int) - ptm.relight(ref, l).image).max())
                    for l in ptm.compression_lights())
        assert worst <= 2 and ev["out"] == 0


def test_invalid_texels_pass_through_and_are_filled_from_float(fitted):
    p = fitted["LRGB"]
    cfg = G.GainConfig()
    coeffs = p.coeffs.copy()
    assert p.bias[1] == 255 and p.bias[2] < 200
    coeffs[0, :8] = [0, 255, 200, 127, 127, 200]  # a1 = 0, a2 != 0: 4 a0 a1 - a2^2 < 0, a saddle
    q = p.replace(coeffs=coeffs)
    nr = N.run_normals(cfg.normals, q.coeffs, q.scale, q.bias, carry=True)
    assert not nr.valid[0, :8].any()
    r = G.run_gain(cfg, q.coeffs, nr.carry["quot"], nr.valid, q.scale, q.bias, 4.0)
    S, b = G.gain_registers(cfg, q.scale, q.bias)
    a = (coeffs[0, :8].astype(np.int64) - np.array(b)) * np.array(S)
    assert np.array_equal(r.out[0, :8], (a + (1 << 3)) >> 4)  # sf 12 to FO 8, RND: the coefficients themselves
    _, ev = engines.gain_ptm(q, cfg, 4.0, "model")
    assert ev["invalid"] == int(np.count_nonzero(~nr.valid))


@pytest.mark.parametrize("g", [0.3, 1.0, 5.0, 100.0])
def test_the_kernel_equals_the_model(fitted, ctx, g):
    p = fitted["LRGB"]
    for cfg in (G.GainConfig(), G.GainConfig(out_bits=14, term_frac=6, term_round=Rounding.TRN,
                                             out_round=Rounding.RND_CONV)):
        m = G.GAIN.run_ptm(cfg, p, g)
        k = kernels.run_gain_ptm(cfg, p, g, ctx)
        assert np.array_equal(k.out, m.out) and k.events == m.events and np.array_equal(k.valid, m.valid)
        rng = np.random.default_rng(int(g * 10))
        for count in (3001, 7, 2):  # the kernel takes 8 texels per work-item: whole and partial vectors
            c, q, valid = _inputs(rng, cfg, count)
            scale, bias = _scales(rng, cfg), rng.integers(0, 256, 6)
            m = G.run_gain(cfg, c, q, valid, scale, bias, g)
            k = kernels.run_gain(cfg, c, q, valid, scale, bias, g, ctx)
            assert np.array_equal(k.out, m.out) and k.events == m.events, count


@pytest.mark.slow
@settings(max_examples=examples(15), deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                           HealthCheck.function_scoped_fixture])
@given(cfg=gain_configs(), seed=st.integers(0, 2**31), g=st.floats(0.05, 100.0))
def test_the_kernel_equals_the_model_on_drawn_configs(ctx, cfg, seed, g):
    rng = np.random.default_rng(seed)
    c, q, valid = _inputs(rng, cfg, 61)
    scale, bias = _scales(rng, cfg), rng.integers(0, 256, 6)
    try:
        m = G.run_gain(cfg, c, q, valid, scale, bias, g)
    except ConfigError as e:
        assert e.field == "gain"  # g below the register's LSB
        return
    k = kernels.run_gain(cfg, c, q, valid, scale, bias, g, ctx)
    assert np.array_equal(k.out, m.out) and k.events == m.events


def test_refusals():
    for g in (0.0, -1.0, 100.5, float("nan")):
        with pytest.raises(ConfigError, match="0 < g <= 100") as e:
            G.gain_register(G.GainConfig(), g)
        assert e.value.field == "gain"
    with pytest.raises(ConfigError, match="rounds to 0") as e:
        G.gain_register(G.GainConfig(gain_frac=2), 0.1)
    with pytest.raises(ConfigError) as e:
        G.GainConfig(term_frac=2, gain_frac=4)  # FT + FG < sf = 12
    assert e.value.field == "term_frac"
    with pytest.raises(ConfigError) as e:
        G.GainConfig(normals=N.NormalsConfig(quot_frac=20, scale_fmt=Format(12, 12, False)))  # q: 13 + 12 + 40 bits
    assert e.value.field == "normals"
    with pytest.raises(ConfigError) as e:
        G.run_gain(G.GainConfig(), np.zeros((1, 6), np.uint8), np.zeros((1, 2), int), np.ones(1, bool),
                   np.ones(6), [0, 0, 0, 0, 0, 300], 2.0)
    assert e.value.field == "bias"
    with pytest.raises(ConfigError, match="at most out_frac 36") as e:  # const5, s50.24, moved to 37 bits of fraction
        G.GainConfig(out_bits=60, out_frac=37)
    assert e.value.field == "out_frac"
    rng = np.random.default_rng(1)  # the widest accepted FO runs: every source's left shift fits the host
    coef, quot = rng.integers(0, 256, (64, 6)).astype(np.uint8), rng.integers(-4096, 4096, (64, 2))
    G.run_gain(G.GainConfig(out_bits=60, out_frac=36), coef, quot, np.ones(64, bool), np.ones(6), [128] * 6, 2.0)
    cfg = G.GAIN.configure("gain", ["term_frac=10", "normals.quot_frac=10"])
    assert cfg.term_frac == 10 and cfg.normals.quot_frac == 10 and cfg.name.startswith("gain+")
