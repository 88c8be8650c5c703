"""The table-driven fast path equals the stage model bit for bit, events included."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import rtl_model
from rtl_model import ConfigError
from tests.helpers import examples, random_ptm
from tests.strategies import CORNER_LIGHTS, LIGHTS, mmx_configs, small_ptms, texel_configs, vlsi_configs


def _same(p, light, cfg):
    fast = rtl_model.run(p, light, cfg)
    slow = rtl_model.run(p, light, cfg, fast=False)
    assert np.array_equal(fast.image, slow.image)
    nonzero = lambda ev: {k: v for k, v in ev.items() if v}
    assert nonzero(fast.events) == nonzero(slow.events)
    return fast


@pytest.mark.parametrize("name", ["mmx", "mmx-wide", "mmx16", "vlsi"])
@pytest.mark.parametrize("kind", ["LRGB", "RGB"])
@pytest.mark.parametrize("size", [(1, 1), (7, 3), (300, 301)])  # 300 x 301 spans two chunks for RGB PTMs
def test_presets(name, kind, size):
    rng = np.random.default_rng(size[0])
    p = random_ptm(rng, size[0], size[1], kind)
    for light in CORNER_LIGHTS:
        _same(p, light, rtl_model.preset(name))


def test_fitted_ptms_take_the_fast_path(fitted):
    for kind in ("LRGB", "RGB"):
        p = fitted[kind]
        for name in ("mmx", "mmx-wide", "mmx16", "vlsi"):
            for light in [(0, 0), (0.5, -0.3), (1.5, 0.9), (-2, 0)]:
                _same(p, light, rtl_model.preset(name))


def test_saturating_fixed_shift_falls_back_exactly():
    rng = np.random.default_rng(12)
    p = random_ptm(rng, 16, 16).replace(scale=np.full(6, 3.5))
    cfg = rtl_model.preset("mmx16").replace(weight_shift=16)
    ev = _same(p, (1.2, -1.1), cfg)
    assert ev.events.get("acc", 0) > 0  # the stage model ran and counted PADDSW saturations


@settings(max_examples=examples(150), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cfg=st.one_of(mmx_configs(), vlsi_configs()), p=small_ptms(h=5, w=9), light=LIGHTS)
def test_drawn_configs(cfg, p, light):
    try:
        _same(p, light, cfg)
    except ConfigError:
        assume(False)


@pytest.mark.parametrize("norm", ["div255", "shift8"])
@pytest.mark.parametrize("rounding", ["TRN", "TRN_ZERO", "RND", "RND_CONV", "RND_ZERO", "RND_INF", "RND_MIN_INF"])
@pytest.mark.parametrize("lum", [(9, 0), (9, 4), (10, 3)])
def test_vlsi_colour_table_is_the_colour_stage(norm, rounding, lum):
    """Every (L, R) pair through the table equals the colour stage's arithmetic, saturations counted alike."""
    from rtl_model.arch import vlsi

    cfg = rtl_model.preset("vlsi").replace(color_norm=norm, color_round=rtl_model.Rounding[rounding],
                                          lum_int_bits=lum[0], lum_frac_bits=lum[1])
    assert vlsi.colour_table(cfg) is not None
    n_lum = cfg.lum_fmt.max_raw + 1
    lum_raw = np.repeat(np.arange(n_lum, dtype=np.int64), 256)
    rgb = np.tile(np.arange(256, dtype=np.uint8), n_lum)[:, None].repeat(3, axis=1)
    rgb[:, 1] = rgb[::-1, 1]  # other channels other orders
    rgb[:, 2] = (rgb[:, 2].astype(int) * 7 % 256).astype(np.uint8)
    table_out = np.empty((lum_raw.size, 3), np.uint8)
    n_table = vlsi.fast_output(cfg, lum_raw, rgb, table_out)
    direct, n_direct = vlsi._colour(cfg, rgb.astype(np.int64) * lum_raw[:, None])
    assert np.array_equal(table_out, direct) and n_table == n_direct
    assert n_direct > 0  # L reaches 2^9 - 1 > 255: the sweep includes saturating pairs
    # TRN and RND take the float32 form (its own exhaustive check passed for each of these), others the table
    assert (vlsi.colour_float(cfg) is not None) == (rounding in ("TRN", "RND"))


def test_the_float_colour_check_finds_a_wrong_scale():
    """The exhaustive check behind `colour_float` fails for float32 scales one step off, and for the
    wrong rounding offset: it is a check, not a formality."""
    from rtl_model.arch import vlsi

    cfg = rtl_model.preset("vlsi")
    scale, half = vlsi.colour_float(cfg)
    flat, sat_from = vlsi.colour_table(cfg)
    assert vlsi.float_colour_is_exact(scale, half, flat, sat_from)
    assert not vlsi.float_colour_is_exact(np.nextafter(scale, np.float32(0)), half, flat, sat_from)
    assert not vlsi.float_colour_is_exact(np.nextafter(scale, np.float32(1)), half, flat, sat_from)
    assert not vlsi.float_colour_is_exact(scale, np.float32(0.0), flat, sat_from)


def test_index_counter_counts_flagged_lookups():
    """Each of its three forms (none flagged, both ends flagged, anything else) against a plain lookup."""
    from rtl_model._fast import index_counter

    rng = np.random.default_rng(5)
    n = 1000
    j = np.arange(n)
    shapes = [np.zeros(n, bool), np.ones(n, bool), (j < 17) | (j > 900), j > 500, j < 3, rng.random(n) < 0.3,
              (j > 100) & (j < 200)]
    for flagged in shapes:
        idx = rng.integers(0, n, 5000)
        assert index_counter(flagged)(idx) == int(np.count_nonzero(flagged[idx]))


@pytest.mark.parametrize("changes, classes, kind", [
    ({}, True, "LRGB"),  # the preset: class tables and the colour table
    ({}, True, "RGB"),
    ({"lum_int_bits": 8, "lum_frac_bits": 0, "lum_overflow": "WRAP"}, True, "RGB"),  # output flags by lookup
    ({"lum_int_bits": 11, "lum_frac_bits": 5}, True, "LRGB"),  # 16-bit L: no colour table
    ({"lum_round": "RND_CONV"}, False, "LRGB"),  # ties to even need the dropped bits
    ({"lum_round": "TRN"}, True, "LRGB"),
    ({"product_bits": 16, "acc_bits": 16, "acc_overflow": "WRAP"}, "acc", "LRGB"),  # where it can wrap: general
    ({"lum_frac_bits": 0, "weight_shift": 0, "weight_bits": 12}, None, "LRGB"),  # few classes or none
])
def test_vlsi_luminance_classes_are_the_stage_model(monkeypatch, changes, classes, kind):
    """The class tables where they apply (and the general path where not) equal the stage model."""
    from rtl_model.arch import vlsi

    taken = []
    real = vlsi.lum_classes
    monkeypatch.setattr(vlsi, "lum_classes", lambda *a: taken.append(real(*a)) or taken[-1])
    fields = {k: (rtl_model.Rounding[v] if k.endswith("round") else rtl_model.Overflow[v] if k.endswith("overflow")
                  else v) for k, v in changes.items()}
    cfg = rtl_model.preset("vlsi").replace(**fields)
    rng = np.random.default_rng(7)
    p = random_ptm(rng, 40, 37, kind).replace(scale=np.full(6, 3.0))
    events, took = {}, {}
    for light in CORNER_LIGHTS:  # lights far outside the disk have too many classes: the general path
        try:
            ev = _same(p, light, cfg)
        except ConfigError:
            continue
        took[light] = taken[-1] is not None
        for k, v in ev.events.items():
            events[k] = events.get(k, 0) + v
    in_disk = [t for light, t in took.items() if np.hypot(*light) <= 1.0]
    assert in_disk, "no frame ran"
    if classes == "acc":  # the accumulator wrapped in some frames, which took the general path
        assert events.get("acc", 0) > 0 and not all(in_disk)
    elif classes is not None:
        assert all(t == classes for t in in_disk)
    if changes.get("lum_overflow") == "WRAP":
        assert events.get("lum", 0) > 0  # the wrapped luminance was exercised


def _light_maps(rng, h, w, reach=2.0):
    """Per-texel lights across the range the datapath takes, the edges of its wire included."""
    lu = rng.uniform(-reach, reach, (h, w))
    lv = rng.uniform(-reach, reach, (h, w))
    lu.flat[:4] = [-4.0, 5.0, 0.0, 1.0]  # -4: the wire's least value (s3.x); 5: beyond it, saturates
    lv.flat[:4] = [5.0, -4.0, 1.0, 0.0]
    return lu, lv


@pytest.mark.parametrize("kind", ["LRGB", "RGB"])
@pytest.mark.parametrize("size", [(1, 1), (7, 3), (130, 131)])  # 130 x 131 spans two chunks
def test_vlsi_texel_preset(kind, size):
    rng = np.random.default_rng(size[0] + 3)
    p = random_ptm(rng, size[0], size[1], kind)
    cfg = rtl_model.preset("vlsi-texel")
    ev = _same(p, _light_maps(rng, *size), cfg)
    for light in [(0.3, -0.2), (1.5, 1.5)]:  # frame lights, broadcast per texel
        _same(p, light, cfg)
    if size[0] > 1:
        assert ev.events.get("light", 0) > 0 and ev.events.get("lum", 0) > 0


@settings(max_examples=examples(100), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cfg=texel_configs(), p=small_ptms(h=5, w=9), seed=st.integers(0, 2**31))
def test_vlsi_texel_drawn_configs(cfg, p, seed):
    """Drawn formats, the light wire wider than the tables take (19..) included."""
    rng = np.random.default_rng(seed)
    try:
        _same(p, _light_maps(rng, p.height, p.width, reach=float(rng.uniform(0.5, 4))), cfg)
        wide = cfg.replace(light_fmt=rtl_model.Format.s(3, 17))  # 20 bits: the terms computed per chunk
        _same(p, _light_maps(rng, p.height, p.width), wide)
    except ConfigError:
        assume(False)
