"""The OpenCL kernels equal rtl_model bit for bit: images and overflow events."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import kernels
import ptm
import rtl_model
from rtl_model import ConfigError
from tests.helpers import examples, random_ptm
from tests.strategies import CORNER_LIGHTS, LIGHTS, mmx_configs, small_ptms, texel_configs, vlsi_configs



def _exact(session, light, cfg):
    report = kernels.compare(session, light, cfg)
    assert report is None, report
    # The image-only build (no event counters) is a separate program, the one `ptmsim bench` times.
    assert np.array_equal(session.evaluate(light, cfg, count_events=False), rtl_model.evaluate(session.ptm, light, cfg))


@pytest.mark.parametrize("kind", ["LRGB", "RGB"])
@pytest.mark.parametrize("size", [(1, 1), (3, 7), (129, 257)])
def test_every_preset_corner_lights_odd_sizes(ctx, kind, size):
    p = random_ptm(np.random.default_rng(size[1]), size[0], size[1], kind)
    s = kernels.Session(p, ctx)
    for name in rtl_model.PRESETS:
        for light in CORNER_LIGHTS:
            _exact(s, light, rtl_model.preset(name))


def test_fitted_ptms(ctx, synthetic, real_capture):
    for capture in (synthetic[0], real_capture):
        for kind in ("LRGB", "RGB"):
            s = kernels.Session(ptm.fit_ptm(capture, kind), ctx)
            for name in rtl_model.PRESETS:
                for light in [(0.0, 0.0), (0.31, -0.52), (-0.9, 0.1), (1.6, 1.1)]:
                    _exact(s, light, rtl_model.preset(name))


def test_per_texel_light_maps(ctx):
    rng = np.random.default_rng(5)
    p = random_ptm(rng, 33, 17).replace(scale=np.array([2.0, 1.0, 0.5, 3.0, 2.5, 1.25]))
    s = kernels.Session(p, ctx)
    light = (rng.uniform(-2.5, 2.5, (33, 17)), rng.uniform(-2.5, 2.5, (33, 17)))  # some saturate s3.13? no: < 4
    _exact(s, light, rtl_model.preset("vlsi-texel"))
    _exact(s, (np.full((33, 17), 5.0), light[1]), rtl_model.preset("vlsi-texel"))  # light saturates


@pytest.mark.parametrize("cfg", [
    rtl_model.preset("mmx").replace(weight_shift=0), rtl_model.preset("mmx").replace(weight_shift=30),
    rtl_model.preset("mmx-wide").replace(weight_shift=0), rtl_model.preset("mmx-wide").replace(weight_shift=30),
    rtl_model.preset("mmx16").replace(weight_shift=9), rtl_model.preset("mmx16").replace(weight_shift=24),
    rtl_model.preset("vlsi").replace(weight_shift=0), rtl_model.preset("vlsi").replace(weight_shift=40),
    rtl_model.preset("vlsi").replace(lum_frac_bits=0), rtl_model.preset("vlsi").replace(lum_frac_bits=24),
    rtl_model.preset("vlsi").replace(weight_bits=24, product_bits=12, acc_bits=30),
    rtl_model.preset("vlsi-texel").replace(light_fmt=rtl_model.Format.s(2, 28), term_fmt=rtl_model.Format.s(4, 26)),
], ids=lambda c: c.name + str(c.config_hash()))
def test_shift_counts_at_their_edges(ctx, cfg):
    p = random_ptm(np.random.default_rng(9), 9, 11).replace(scale=np.array([0.02, 0.5, 1.0, 2.0, 3.0, 3.9]))
    s = kernels.Session(p, ctx)
    for light in [(0.0, 0.0), (1.0, -1.0), (0.003, 0.001)]:
        _exact(s, light, cfg)  # every frame here is evaluable: shifts that do not fit saturate, counted


@pytest.mark.slow
@settings(max_examples=examples(40), deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                           HealthCheck.function_scoped_fixture])
@given(cfg=st.one_of(mmx_configs(), vlsi_configs(), texel_configs()), p=small_ptms(h=4, w=5), light=LIGHTS)
def test_drawn_configs(ctx, cfg, p, light):
    try:
        rtl_model.evaluate(p, light, cfg)
    except ConfigError:
        assume(False)
    _exact(kernels.Session(p, ctx), light, cfg)


def test_mismatch_report_names_texel_and_stage(ctx, monkeypatch):
    p = random_ptm(np.random.default_rng(1), 4, 4)
    s = kernels.Session(p, ctx)
    cfg = rtl_model.preset("vlsi")
    real_run = s.run

    def broken(light, c):  # a kernel whose output is off by one at texel (2, 1)
        img, ev = real_run(light, c)
        img = img.copy()
        img[2, 1, 0] ^= 1
        return img, ev

    monkeypatch.setattr(s, "run", broken)
    report = kernels.compare(s, (0.2, 0.3), cfg)
    assert "row 2, column 1" in report and "stage out" in report


@pytest.mark.parametrize("kind", ["LRGB", "RGB"])
def test_float_kernel_is_close_to_the_reference(ctx, fitted, kind):
    """float32 with 8-bit textures: within one LSB of the float64 reference almost everywhere."""
    p = fitted[kind]
    s = kernels.Session(p, ctx)
    for light in [(0.0, 0.0), (0.4, -0.3), (1.5, 0.5)]:
        d = np.abs(s.evaluate_float(light).astype(int) - ptm.relight(p, light).image)
        assert d.max() <= 1 and np.mean(d == 0) > 0.99


def test_evaluate_mirrors_rtl_model(ctx):
    p = random_ptm(np.random.default_rng(2), 6, 5)
    for name in rtl_model.PRESETS:
        assert np.array_equal(kernels.evaluate(p, (0.1, 0.7), rtl_model.preset(name)),
                              rtl_model.evaluate(p, (0.1, 0.7), rtl_model.preset(name)))


def test_light_maps_are_sent_every_frame_unless_made_resident(ctx):
    """A light map changed in place between frames is seen; resident maps are reused on request."""
    p = random_ptm(np.random.default_rng(6), 8, 9).replace(scale=np.array([2.0, 1.0, 0.5, 3.0, 2.5, 1.25]))
    cfg = rtl_model.preset("vlsi-texel")
    s = kernels.Session(p, ctx)
    lu, lv = np.full((8, 9), 0.2), np.full((8, 9), -0.4)
    first = s.evaluate((lu, lv), cfg)
    lu[:] = 1.3  # the same array, new values
    assert np.array_equal(s.evaluate((lu, lv), cfg), rtl_model.evaluate(p, (lu, lv), cfg))
    assert not np.array_equal(first, rtl_model.evaluate(p, (lu, lv), cfg))
    s.upload_light(cfg, (lu, lv))
    assert np.array_equal(s.evaluate(kernels.RESIDENT_LIGHT, cfg), rtl_model.evaluate(p, (lu, lv), cfg))
    with pytest.raises(ConfigError, match="upload_light"):
        s.evaluate(kernels.RESIDENT_LIGHT, cfg.replace(light_fmt=rtl_model.Format.s(3, 12)))


def test_vlsi_lane_width_follows_the_frame(ctx):
    """vlsi runs its luminance path in 32-bit lanes when a frame's values fit (LUM_INT): exact on
    both sides of that choice, left shifts and right shifts up to the 30-bit limit included."""
    from kernels._build import build_options
    from rtl_model.arch.vlsi import product_bits

    p = random_ptm(np.random.default_rng(12), 7, 9).replace(scale=np.array([0.02, 0.5, 1.0, 2.0, 3.0, 3.9]))
    s = kernels.Session(p, ctx)
    seen = set()
    base = rtl_model.preset("vlsi").replace(weight_bits=10, acc_bits=20, lum_frac_bits=2)
    for shift in range(0, 41, 3):
        cfg = base.replace(weight_shift=shift)
        for light in [(0.0, 0.0), (0.7, -0.4)]:
            consts = rtl_model.prepare(cfg, p, light)
            lum_int = [o for o in build_options(cfg, False, [consts]) if o.startswith("-DLUM_INT=")]
            right = consts.shift - (cfg.weight_bits + 8 - product_bits(cfg)) - cfg.lum_frac_bits
            seen.add((lum_int[0], right < 0))
            _exact(s, light, cfg)
    assert {("-DLUM_INT=1", True), ("-DLUM_INT=1", False), ("-DLUM_INT=0", False)} <= seen


@pytest.mark.parametrize("scale_fmt", [rtl_model.Format.u(19, 12), rtl_model.Format.u(20, 12)],
                         ids=["u31-fits-int32", "u32-needs-int64"])
def test_vlsi_texel_vector_path_multiplies_32_bit_only_where_values_fit(ctx, scale_fmt):
    """The vector path multiplies 32 x 32 bits only for wires whose every value is an int32: a
    32-bit unsigned scale register (values up to 2^32 - 1) takes the 64-bit multiply."""
    from kernels._build import build_options

    cfg = rtl_model.preset("vlsi-texel").replace(scale_fmt=scale_fmt)
    assert ("-DSCALE32=1" in build_options(cfg, False)) == (scale_fmt.bits == 31)
    top = 5.2e5 if scale_fmt.bits == 31 else 9.9e5  # the u32 case holds raw values above 2^31
    p = random_ptm(np.random.default_rng(14), 9, 13).replace(scale=np.array([top, 1e5, 3.0, 2.0e4, 0.7 * top, 1.0]))
    s = kernels.Session(p, ctx)
    rng = np.random.default_rng(15)
    light = (rng.uniform(-1.2, 1.2, (9, 13)), rng.uniform(-1.2, 1.2, (9, 13)))
    _exact(s, light, cfg)


def _colour_pairs(cfg, rng):
    """(L, R) pairs for the colour stage: every pair while L has at most 13 bits, else every R
    with 0..1023, the top 1024 raw values of L, the values where R L crosses a saturation or a
    rounding tie of each R, and a random 2^13."""
    top = cfg.lum_fmt.max_raw
    if top < 1 << 13:
        lums = np.arange(top + 1, dtype=np.int64)
    else:
        d = 255 << cfg.lum_frac_bits
        r = np.arange(1, 256)
        edges = np.concatenate([(k * d + d // 2) // r for k in (0, 1, 127, 254, 255)] + [(256 * d) // r])
        lums = np.unique(np.clip(np.concatenate([np.arange(1024), top - np.arange(1024), edges - 1, edges,
                                                 edges + 1, rng.integers(0, top + 1, 1 << 13)]), 0, top))
    lum = np.repeat(lums, 256)
    r = np.tile(np.arange(256, dtype=np.uint8), lums.size)
    return lum, r


@pytest.mark.parametrize("rounding", ["TRN", "TRN_ZERO", "RND", "RND_CONV", "RND_ZERO", "RND_INF", "RND_MIN_INF"])
@pytest.mark.parametrize("norm", ["div255", "shift8"])
def test_vlsi_colour_stage_on_every_pair(ctx, norm, rounding):
    """vlsi_colour.h's colour() (its /255 by add, min, shift and multiply-high where it applies)
    against rtl_model's colour stage, saturation flags included, for every luminance fraction
    0..12 (shift8, whose code the /255 change did not touch: 0, 4 and 12) and every (L, R) pair
    while L has at most 13 bits (docs/kernels.md)."""
    import pyopencl as cl
    from pathlib import Path

    from rtl_model.arch import vlsi

    source = (Path(__file__).parent / "oracle" / "colour_grid.cl").read_text()
    rng = np.random.default_rng(12)
    queue = cl.CommandQueue(ctx)
    for frac in range(13) if norm == "div255" else (0, 4, 12):
        cfg = rtl_model.preset("vlsi").replace(color_norm=norm, color_round=rtl_model.Rounding[rounding],
                                              lum_frac_bits=frac)
        defines = dict(vlsi.output_defines(cfg), COUNT_EVENTS=1, EV_OUT=0, EV_LEN=1)
        prog = kernels.program(ctx, "oracle/colour_grid.cl", tuple(f"-D{k}={v}" for k, v in sorted(defines.items())),
                               text=source)
        lum, r = _colour_pairs(cfg, rng)
        mf = cl.mem_flags
        bufs = [cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=a) for a in (lum.astype(np.int32), r)]
        out, sat = np.empty(lum.size, np.uint8), np.empty(lum.size, np.uint8)
        out_buf, sat_buf = (cl.Buffer(ctx, mf.WRITE_ONLY, a.nbytes) for a in (out, sat))
        prog.colour_grid(queue, (lum.size,), None, *bufs, out_buf, sat_buf)
        cl.enqueue_copy(queue, out, out_buf)
        cl.enqueue_copy(queue, sat, sat_buf)
        q = vlsi._quotient(cfg, r.astype(np.int64) * lum)
        assert np.array_equal(out, np.minimum(q, 255)), (frac, np.flatnonzero(out != np.minimum(q, 255))[:5])
        assert np.array_equal(sat.astype(bool), q > 255), frac
        assert (q > 255).any() and (q < 255).any()
