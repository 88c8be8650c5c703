"""The fixed-point normals datapath (rtl_model.normals) against its scalar oracle and the float64 normals."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import ptm
from rtl_model import ConfigError, Format, Rounding
from rtl_model import normals as N
from tests.helpers import examples
from tests.strategies import BYTES, normals_configs

ROUNDINGS = st.sampled_from(list(Rounding))


def _texel_bytes(cfg, coeffs, y, x):
    if cfg.channels == 3:
        return [[int(v) for v in coeffs[y, x, ch, :5]] for ch in range(3)]
    return [int(v) for v in coeffs[y, x, :5]]


def _check_against_oracle(cfg, coeffs, scale, bias):
    r = N.run_normals(cfg, coeffs, scale, bias, trace=True)
    h, w = coeffs.shape[:2]
    for y in range(h):
        for x in range(w):
            out, ok = N.oracle_texel(cfg, _texel_bytes(cfg, coeffs, y, x), scale, bias)
            assert bool(r.valid[y, x]) == ok, (y, x)
            assert tuple(int(v) for v in r.out[y, x]) == out, (y, x, r.out[y, x], out)
    # every traced value inside its wire
    formats = {w.stage: w.format() for w in N.normals_wires(cfg)}
    for name, v in r.stages.items():
        assert formats[name].contains(v), name
    return r


@settings(max_examples=examples(150), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cfg=normals_configs(), coeffs=hnp.arrays(np.uint8, (3, 4, 6), elements=BYTES),
       bias=st.lists(st.integers(0, 255), min_size=6, max_size=6), data=st.data())
def test_drawn_configs_equal_the_oracle(cfg, coeffs, bias, data):
    sf = cfg.scale_fmt  # scales the register holds (rounded to it: the oracle rounds them itself)
    hi = sf.real(sf.max_raw)
    scale = data.draw(st.lists(st.floats(min(hi, 2.0 ** -sf.frac_bits), hi), min_size=6, max_size=6))
    _check_against_oracle(cfg, coeffs, scale, bias)


@settings(max_examples=examples(100), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cfg=normals_configs(channels=3), coeffs=hnp.arrays(np.uint8, (3, 4, 3, 6), elements=BYTES),
       bias=st.lists(st.integers(0, 255), min_size=6, max_size=6), data=st.data())
def test_drawn_rgb_configs_equal_the_oracle(cfg, coeffs, bias, data):
    """channels 3: the channel sum's front end (u10 sums, s11 centred) and every wire after it."""
    sf = cfg.scale_fmt
    hi = sf.real(sf.max_raw)
    scale = data.draw(st.lists(st.floats(min(hi, 2.0 ** -sf.frac_bits), hi), min_size=6, max_size=6))
    r = _check_against_oracle(cfg, coeffs, scale, bias)
    assert np.array_equal(r.stages["sum"], coeffs[..., :5].astype(np.int64).sum(axis=2).reshape(-1, 5))


def _rgb_dome(seed=0):
    """`_dome`'s texels as an RGB PTM: red its bytes, green and blue a few units off (the mean polynomial
    moves a little; the reference is computed on the same PTM)."""
    p = _dome()
    rng = np.random.default_rng(seed)
    c = p.coeffs.astype(np.int64)
    rgb = np.stack([c, np.clip(c + rng.integers(-3, 4, c.shape), 0, 255), np.clip(c - rng.integers(-3, 4, c.shape),
                                                                                0, 255)], axis=2)
    return ptm.Ptm(rgb.astype(np.uint8), None, p.scale, p.bias)


def test_rgb_and_lrgb_configs_refuse_the_other_kind():
    lrgb, rgb = _dome(), _rgb_dome()
    for cfg, p, says in ((N.NORMALS.preset("normals"), rgb, "normals-rgb preset"),
                         (N.NORMALS.preset("normals-rgb"), lrgb, "normals or normals-table preset")):
        with pytest.raises(ConfigError, match=says) as e:
            N.run_normals(cfg, p.coeffs, p.scale, p.bias)
        assert e.value.field == "format"
    with pytest.raises(ConfigError) as e:
        N.NormalsConfig(channels=2)
    assert e.value.field == "channels"
    for stage in ("gain", "specular"):  # their normals are an LRGB PTM's
        with pytest.raises(ConfigError) as e:
            import rtl_model
            rtl_model.STAGES[stage].preset(stage).replace(normals=N.NORMALS.preset("normals-rgb"))
        assert e.value.field == "normals"


def _dome(h=24, w=32, k=-90):
    """Concave polynomials with their maximum all over the disk (and some beyond it)."""
    yy, xx = np.mgrid[0:h, 0:w]
    u0, v0 = (xx / (w - 1)) * 2.4 - 1.2, (yy / (h - 1)) * 2.4 - 1.2
    a = np.zeros((h, w, 6))
    a[..., 0] = a[..., 1] = k
    a[..., 3], a[..., 4] = -2 * k * u0, -2 * k * v0  # grad = 0 at (u0, v0)
    a[..., 2] = 7 * np.sin(xx + yy)
    a[..., 5] = 200
    return ptm.quantise(ptm.FloatPtm(a, np.full((h, w, 3), 180.0)))


@pytest.mark.parametrize("name", list(N.NORMALS_PRESETS))
def test_presets_on_a_dome_equal_the_oracle_and_the_float_normals(name):
    cfg = N.NORMALS.preset(name)
    p = _dome() if cfg.channels == 1 else _rgb_dome()
    r = _check_against_oracle(cfg, p.coeffs, p.scale, p.bias)
    # the float normals of the PTM the registers hold (scales rounded to scale_fmt): what remains is the
    # quotients' rounding, the root's and the bytes'
    frac = cfg.scale_fmt.frac_bits
    held = np.array([s * 2.0 ** -frac for s in r.registers["scale"]] + [p.scale[5]])
    fl = ptm.normals(p.replace(scale=held))
    interior = fl.path == 0
    # valid exactly where the float maximum is interior, but for texels within a step of the rim
    rim = np.abs(np.hypot(fl.maximum[..., 0], fl.maximum[..., 1]) - 1) < 2.0 ** -(cfg.quot_frac - 2)
    assert np.array_equal(r.valid[~rim], interior[~rim])
    assert 0 < r.valid.sum() < r.valid.size
    want = ptm.normal_map_bytes(fl.normals)
    diff = np.abs(r.out.astype(int) - want.astype(int))[r.valid]
    assert diff[:, :2].max() <= 1, diff[:, :2].max()  # lu, lv: one rounding of the quotient, one of the byte
    # z: the recurrence is within a byte; a table floored to steps of 2^-k in 1 - lu^2 - lv^2 errs up to
    # sqrt(2^-k) in z (where z is near 0), 127.5 sqrt(2^-k) bytes
    z_bound = 1 if cfg.sqrt == "exact" else int(np.ceil(127.5 * 2.0 ** (-cfg.sqrt_table_bits / 2))) + 1
    assert diff[:, 2].max() <= z_bound, (diff[:, 2].max(), z_bound)
    assert np.array_equal(r.out[~r.valid], np.broadcast_to([128, 128, 255], r.out[~r.valid].shape))


def test_a_full_table_is_the_exact_root():
    """With one entry per value of 1 - lu^2 - lv^2 the table holds the nearest root, as the recurrence."""
    p = _dome()
    exact = N.run_normals(N.NormalsConfig(quot_frac=8), p.coeffs, p.scale, p.bias)
    table = N.run_normals(N.NormalsConfig(quot_frac=8, sqrt="table", sqrt_table_bits=16), p.coeffs, p.scale, p.bias)
    assert np.array_equal(exact.out, table.out)
    coarse = N.run_normals(N.NormalsConfig(quot_frac=8, sqrt="table", sqrt_table_bits=4), p.coeffs, p.scale, p.bias)
    assert not np.array_equal(exact.out, coarse.out)  # and a coarse one differs


def test_saturating_quotients_are_counted_and_not_valid():
    a = np.array([[[-1, -1, 0, 500, 0, 0]]], dtype=float)  # maximum at lu = 250
    p = ptm.quantise(ptm.FloatPtm(a, np.zeros((1, 1, 3))))
    r = N.run_normals(N.NormalsConfig(), p.coeffs, p.scale, p.bias)
    assert r.events["quot"] == 1 and not r.valid[0, 0]


@pytest.mark.parametrize("changes, field", [
    ({"scale_fmt": Format.s(4, 12)}, "scale_fmt"), ({"scale_fmt": Format.u(9, 12)}, "scale_fmt"),
    ({"quot_frac": 0}, "quot_frac"), ({"quot_frac": 21}, "quot_frac"), ({"sqrt": "newton"}, "sqrt"),
    ({"sqrt_round": Rounding.RND_CONV}, "sqrt_round"), ({"sqrt_table_bits": 25}, "sqrt_table_bits"),
    ({"quot_frac": 12, "sqrt_table_bits": 21}, "sqrt_table_bits"),  # below 2F, above the ROM limit
    ({"scale_fmt": Format.u(8, 12), "quot_frac": 10}, "quot_frac"),  # 20-bit scales: 59 + 10 bits beyond the host
])
def test_bad_configs_are_refused_by_field(changes, field):
    with pytest.raises(ConfigError) as e:
        N.NormalsConfig().replace(**changes)
    assert e.value.field == field


def test_bad_ptms_are_refused():
    c = np.zeros((1, 1, 6), np.uint8)
    with pytest.raises(ConfigError, match="bias") as e:
        N.run_normals(N.NormalsConfig(), c, np.ones(6), [0, 0, 300, 0, 0, 0])
    assert e.value.field == "bias"
    with pytest.raises(ConfigError, match="does not fit") as e:
        N.run_normals(N.NormalsConfig(), c, [1, 1, 1, 99, 1, 1], np.zeros(6))
    assert e.value.field == "scale"
    with pytest.raises(ConfigError, match="unknown normals datapath"):
        N.NORMALS.preset("vlsi")


@settings(max_examples=examples(25), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cfg=normals_configs())
def test_drawn_configs_on_concave_texels_equal_the_oracle(cfg):
    """Drawn bytes are rarely concave with their maximum inside the disk: the dome's texels mostly are."""
    from hypothesis import assume

    p = _dome(10, 12)
    try:
        r = _check_against_oracle(cfg, p.coeffs, p.scale, p.bias)
    except ConfigError as e:
        assert e.field == "scale"
        assume(False)
    assume(r.valid.any())


def test_chunked_and_traced_runs_agree():
    """The untraced model runs in chunks of 2^15 texels on every core: the same bytes and events."""
    p = _dome(200, 210)  # 42,000 texels: two chunks
    cfg = N.NormalsConfig(quot_frac=9)
    a = N.run_normals(cfg, p.coeffs, p.scale, p.bias)
    b = N.run_normals(cfg, p.coeffs, p.scale, p.bias, trace=True)
    assert np.array_equal(a.out, b.out) and np.array_equal(a.valid, b.valid) and a.events == b.events
    assert 0 < a.valid.sum() < a.valid.size


def test_the_exact_root_ignores_the_table_width():
    """sqrt_table_bits is the table root's field: quot_frac 3 (2F = 6 < the default 8) is accepted with the exact
    root and refused with the table."""
    assert N.NormalsConfig().replace(quot_frac=3).quot_frac == 3
    with pytest.raises(ConfigError) as e:
        N.NormalsConfig().replace(quot_frac=3, sqrt="table")
    assert e.value.field == "sqrt_table_bits"


def test_an_lrgb_ptm_three_texels_wide_is_not_taken_for_rgb():
    """Found by review: (H, 3, 6) is an LRGB PTM of width 3 as well as RGB texels; a PTM's kind decides (the
    kernel had read past its planes)."""
    import engines

    p = _dome(h=6, w=3)
    with pytest.raises(ConfigError, match="normals or normals-table") as e:
        N.NORMALS.run_ptm(N.NORMALS.preset("normals-rgb"), p)
    assert e.value.field == "format"
    with pytest.raises(ConfigError, match="normals or normals-table"):
        engines.run_stage_ptm("normals", "opencl", N.NORMALS.preset("normals-rgb"), p)
    r = N.NORMALS.run_ptm(N.NORMALS.preset("normals"), p)  # its own preset runs
    assert r.out.shape == (6, 3, 3)
