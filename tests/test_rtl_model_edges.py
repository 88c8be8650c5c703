"""The spec's edge cases (docs/datapath.md), each exact and agreed by every engine.

1. Frame constants, registers and edge quantisation are rounded once from the exact value
   of their float64 inputs (float64 floor(x + 0.5) rounds 0.49999999999999994 to 1).
2. Biases outside 0..255: every engine computes the same image and events, or every one
   refuses with ConfigError naming the field.
3. Every overflow is counted or refused: mmx's PSUBD wrap.
4. No shift qualifies; the s16 boundary 32767.5; the folded rounding offset at F = 0.
"""

from __future__ import annotations

import numpy as np
import pytest

import kernels
import ptm
import rtl_model
from rtl_model import ConfigError, _scalar

NEAR_HALF = 0.49999999999999994  # the largest double below 1/2: x + 0.5 rounds up to 1.0 in float64
FRAME_ARCHS = ["mmx", "mmx-wide", "mmx16", "vlsi"]



def _one_texel(scale, bias=(0, 0, 0, 0, 0, 0), coeffs=(255, 255, 255, 255, 255, 255), rgb=(255, 255, 255)):
    return ptm.Ptm(np.array(coeffs, np.uint8).reshape(1, 1, 6), np.array(rgb, np.uint8).reshape(1, 1, 3),
                   np.array(scale, float), np.array(bias))


def _every_texel_of(c_index: int, scale, bias) -> ptm.Ptm:
    """256 texels: coefficient c_index takes every byte, the others 255, RGB full."""
    c = np.full((16, 16, 6), 255, np.uint8)
    c[..., c_index] = np.arange(256, dtype=np.uint8).reshape(16, 16)
    return ptm.Ptm(c, np.full((16, 16, 3), 255, np.uint8), np.array(scale, float), np.array(bias))


def _engines_agree(ctx, p, light, cfg):
    """Model (stage and fast), scalar oracle and kernel: the same image and events, or all refuse."""
    try:
        slow = rtl_model.run(p, light, cfg, trace=True)
    except ConfigError as e:
        for engine in (lambda: rtl_model.run(p, light, cfg),
                       lambda: _scalar.texel_stages(cfg, p.coeffs[0, 0].tolist(), p.rgb[0, 0].tolist(),
                                                    p.scale.tolist(), p.bias.tolist(), light),
                       lambda: kernels.Session(p, ctx).run(light, cfg)):
            with pytest.raises(ConfigError):
                engine()
        return e
    fast = rtl_model.run(p, light, cfg)
    nonzero = lambda ev: {k: v for k, v in ev.items() if v}
    assert np.array_equal(fast.image, slow.image) and nonzero(fast.events) == nonzero(slow.events)
    for y in range(p.height):
        for x in range(p.width):
            o = _scalar.texel_stages(cfg, p.coeffs[y, x].tolist(), p.rgb[y, x].tolist(), p.scale.tolist(),
                                     p.bias.tolist(), light)
            assert o["out"] == slow.image[y, x].tolist(), (cfg.name, y, x)
    report = kernels.compare(kernels.Session(p, ctx), light, cfg)
    assert report is None, report
    return slow


# -- 1. rounded once, exactly --------------------------------------------------------
@pytest.mark.parametrize("arch", FRAME_ARCHS)
def test_a_weight_just_below_a_half_rounds_down(ctx, arch):
    """W3 = RND(0.49999999999999994) = 0, where float64 floor(x + 0.5) gives 1. scale_5 = 1.9 pins F at 14."""
    scale = [0, 0, 0, NEAR_HALF / 2**14, 0, 1.9]
    cfg = rtl_model.preset(arch)
    fc = rtl_model.frame_constants(cfg, scale, [0] * 6, 1.0, 0.0)
    assert fc.shift == 14 and fc.weights[3] == 0
    assert _scalar.frame_stages(cfg, scale, [0] * 6, 1.0, 0.0)["weights"][3] == 0
    _engines_agree(ctx, _every_texel_of(3, scale, [0, 0, 0, 0, 0, 0]), (1.0, 0.0), cfg)


def test_the_weight_error_is_exact():
    """The bound's weight error: W 2^-F - scale m, computed without float64 rounding of the product."""
    scale = [0, 0, 0, NEAR_HALF / 2**14, 0, 1.9]
    fc = rtl_model.frame_constants(rtl_model.preset("vlsi"), scale, [0] * 6, 1.0, 0.0)
    assert fc.shift == 14 and fc.weight_errors[3] == -NEAR_HALF / 2**14  # W3 = 0: the error is all of x


def test_a_light_just_below_half_an_lsb_rounds_down(ctx):
    """vlsi-texel's light quantiser: lu = 0.49999999999999994 LSB rounds to 0; exactly 1/2 rounds up."""
    cfg = rtl_model.preset("vlsi-texel")
    lsb = 2.0 ** -cfg.light_fmt.frac_bits
    lu = np.array([[NEAR_HALF * lsb, 0.5 * lsb, -NEAR_HALF * lsb, -0.5 * lsb, 1.5 * lsb, 7.0]])
    lu_q, _, n = rtl_model.quantise_light(cfg, lu, np.zeros_like(lu), lu.shape)
    assert lu_q.tolist() == [[0, 1, 0, 0, 2, cfg.light_fmt.max_raw]] and n == 1
    assert [_scalar._edge(float(x), cfg.light_fmt) for x in lu[0]] == lu_q[0].tolist()


@pytest.mark.parametrize("frac", [4, 13, 20])
def test_light_maps_and_frame_lights_quantise_like_the_oracle(frac):
    """Light maps in chunks (more texels than one chunk) and frame lights broadcast: every value as
    the scalar oracle's edge rounding, saturations (both ends) counted per texel."""
    cfg = rtl_model.preset("vlsi-texel").replace(light_fmt=rtl_model.Format.s(3, frac))
    lsb = 2.0 ** -frac
    rng = np.random.default_rng(frac)
    h, w = 300, 257  # 77,100 texels: two chunks
    edges = np.array([NEAR_HALF * lsb, 0.5 * lsb, -NEAR_HALF * lsb, -0.5 * lsb, 1.5 * lsb, -2.5 * lsb, 7.0, -7.0,
                      4.0 - 0.5 * lsb, -4.0 - 0.5 * lsb, -4.0 - NEAR_HALF * lsb])
    lu = rng.uniform(-4.5, 4.5, (h, w))
    lu.flat[::997][:edges.size] = edges
    lu.flat[-edges.size:] = edges
    lu_q, lv_q, n = rtl_model.quantise_light(cfg, lu, -lu, (h, w))
    sample = np.r_[np.arange(0, h * w, 97), h * w - edges.size + np.arange(edges.size)]
    for i in sample:
        assert lu_q.flat[i] == _scalar._edge(float(lu.flat[i]), cfg.light_fmt)
        assert lv_q.flat[i] == _scalar._edge(float(-lu.flat[i]), cfg.light_fmt)
    fmt = cfg.light_fmt
    exact = lambda x: np.floor(x * 2.0 ** frac) + (x * 2.0 ** frac - np.floor(x * 2.0 ** frac) >= 0.5)  # in range
    assert n == int(np.count_nonzero((exact(lu) > fmt.max_raw) | (exact(lu) < fmt.min_raw))
                    + np.count_nonzero((exact(-lu) > fmt.max_raw) | (exact(-lu) < fmt.min_raw)))
    for x in [0.3, -7.0, 4.0 - 0.5 * lsb, NEAR_HALF * lsb]:  # frame lights: one value for every texel
        u, v, m = rtl_model.quantise_light(cfg, x, 0.0, (h, w))
        assert u.shape == (h, w) and np.all(u == _scalar._edge(x, fmt)) and np.all(v == 0)
        assert m == (h * w if not fmt.min_raw <= exact(np.float64(x)) <= fmt.max_raw else 0)


def test_a_scale_just_below_half_an_lsb_rounds_down():
    cfg = rtl_model.preset("vlsi-texel")
    lsb = 2.0 ** -cfg.scale_fmt.frac_bits
    assert rtl_model.scale_register(cfg, [NEAR_HALF * lsb, 0.5 * lsb, 1.0, 0, 2.5 * lsb, 3.0]) == \
           (0, 1, 1 << cfg.scale_fmt.frac_bits, 0, 3, 3 << cfg.scale_fmt.frac_bits)


# -- 2. biases outside 0..255 ----------------------------------------------------------
@pytest.mark.parametrize("bias5", [-1, 256, 1000, -131071, 2**31 - 1])
@pytest.mark.parametrize("name", list(rtl_model.PRESETS))
def test_biases_outside_a_byte_agree_or_are_refused_alike(ctx, name, bias5):
    p = _every_texel_of(5, [1.0, 0.5, 0.25, 2.0, 1.5, 1.0], [10, 20, 30, 40, 50, bias5])
    result = _engines_agree(ctx, p, (0.3, -0.2), rtl_model.preset(name))
    if isinstance(result, ConfigError):
        assert result.field == "bias" and "0..255" in str(result)
    elif name in ("mmx16", "vlsi-texel"):
        pytest.fail(f"{name} needs biases in 0..255 (its s16 / s10 decode) and must refuse {bias5}")


def test_a_wider_accumulator_holds_a_larger_bias_constant(ctx):
    """vlsi's K register is one bit narrower than the accumulator: acc_bits=34 accepts a bias the default refuses."""
    p = _every_texel_of(5, [1.0, 0.5, 0.25, 2.0, 1.5, 1.0], [10, 20, 30, 40, 50, 2**24])
    base = rtl_model.preset("vlsi").replace(weight_shift=10)
    assert isinstance(_engines_agree(ctx, p, (0.3, -0.2), base), ConfigError)
    wide = _engines_agree(ctx, p, (0.3, -0.2), base.replace(acc_bits=40))
    assert not isinstance(wide, ConfigError) and abs(wide.frame.bias_constant) >= 2**26


# -- 3. counted, never silent ----------------------------------------------------------
@pytest.mark.parametrize("arch", ["mmx", "mmx-wide"])
def test_psubd_wraps_and_is_counted_under_a_fixed_shift(ctx, arch):
    """bias_5 = -131071 at F = 14: K fits s32 but acc - K does not; the old model wrapped uncounted."""
    p = _every_texel_of(5, [1.0] * 6, [0, 0, 0, 0, 0, -131071])
    cfg = rtl_model.preset(arch).replace(weight_shift=14)
    ev = _engines_agree(ctx, p, (0.0, 0.0), cfg)
    assert ev.events["lum_acc"] > 0
    # The per-frame shift is chosen so that PSUBD cannot wrap for any texel.
    per_frame = _engines_agree(ctx, p, (0.0, 0.0), rtl_model.preset(arch))
    assert per_frame.events["lum_acc"] == 0 and per_frame.frame.shift_qualified


def test_mmx16_shift_rule_is_exact_about_negative_floors():
    """The PADDSW rule uses each PMULHW term's exact range (floors of negatives reach one lower)."""
    scale = [4.0, 4.0, 4.0, 4.0, 4.0, 4.0]
    bias = [255] * 6  # every centred coefficient <= 0: the sums run negative
    cfg = rtl_model.preset("mmx16")
    fc = rtl_model.frame_constants(cfg, scale, bias, 0.7, 0.7)
    from rtl_model.arch.mmx16 import adder_ranges
    assert all(lo >= -32768 and hi <= 32767 for lo, hi in adder_ranges(fc.weights, bias, fc.round_offset))
    assert fc.shift == _scalar.frame_stages(cfg, scale, bias, 0.7, 0.7)["shift"]


# -- 4. no shift qualifies, the s16 boundary, F = 0 ---------------------------------------
@pytest.mark.parametrize("arch", FRAME_ARCHS)
def test_no_shift_qualifies_takes_the_lowest_and_counts(ctx, arch):
    p = _every_texel_of(5, [1.0, 1.0, 1.0, 1.0, 1.0, 1e5], [0, 0, 0, 0, 0, 0])
    cfg = rtl_model.preset(arch)
    ev = _engines_agree(ctx, p, (0.0, 0.0), cfg)
    lo = rtl_model.architecture(cfg).shift_range[0]
    assert ev.frame.shift == lo and not ev.frame.shift_qualified and ev.events["weights"] == 1
    assert ev.frame.weights[5] == (1 << (cfg.weight_bits - 1)) - 1


@pytest.mark.parametrize("arch", ["mmx", "mmx-wide", "vlsi"])
def test_the_s16_boundary(arch):
    """RND(32767.5) = 32768 does not fit s16, so that shift does not qualify; RND(-32768.5) = -32768 does."""
    cfg = rtl_model.preset(arch)
    up = rtl_model.frame_constants(cfg, [0, 0, 0, 0, 0, 32767.5 / 2**10], [0] * 6, 0.0, 0.0)
    assert up.shift == 9 and up.weights[5] == 16384 and up.weight_saturations == 0
    down = rtl_model.frame_constants(cfg, [0, 0, 0, 0, 0, -32768.5 / 2**10], [0] * 6, 0.0, 0.0)
    assert down.shift == 10 and down.weights[5] == -32768 and down.weight_saturations == 0
    for fc, s5 in ((up, 32767.5), (down, -32768.5)):
        assert _scalar.frame_stages(cfg, [0, 0, 0, 0, 0, s5 / 2**10], [0] * 6, 0.0, 0.0)["shift"] == fc.shift


@pytest.mark.parametrize("arch", ["mmx", "mmx-wide"])
def test_no_rounding_offset_is_folded_at_shift_zero(ctx, arch):
    """At F = 0 PSRAD drops nothing, so RND needs no offset: K = sum(bias_i W_i) exactly."""
    bias = [3, 5, 7, 11, 13, 17]
    p = _every_texel_of(0, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0], bias)
    cfg = rtl_model.preset(arch).replace(weight_shift=0)
    ev = _engines_agree(ctx, p, (0.5, -0.5), cfg)
    assert ev.frame.bias_constant == sum(b * w for b, w in zip(bias, ev.frame.weights))
    one = rtl_model.preset(arch).replace(weight_shift=1)
    fc1 = rtl_model.frame_constants(one, p.scale, bias, 0.5, -0.5)
    assert fc1.bias_constant == sum(b * w for b, w in zip(bias, fc1.weights)) - 1


# -- every engine, hostile inputs ------------------------------------------------------------
from hypothesis import HealthCheck, event, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from tests.helpers import examples, model_equals_oracle  # noqa: E402
from tests.strategies import ANY_CONFIG, LIGHTS, hostile_ptms  # noqa: E402


def _model_engines_agree(p, light, cfg) -> bool:
    """Stage model, fast path and scalar oracle (stage by stage): equal, or all refuse. True if evaluated."""
    try:
        slow = rtl_model.run(p, light, cfg, trace=True)
    except ConfigError:
        with pytest.raises(ConfigError):
            rtl_model.run(p, light, cfg)
        for y, x in ((0, 0), (p.height - 1, p.width - 1)):
            coeffs = p.coeffs[y, x].tolist()
            with pytest.raises(ConfigError):
                _scalar.texel_stages(cfg, coeffs, None if p.rgb is None else p.rgb[y, x].tolist(), p.scale.tolist(),
                                     p.bias.tolist(), light)
        return False
    fast = rtl_model.run(p, light, cfg)
    nonzero = lambda ev: {k: v for k, v in ev.items() if v}
    assert np.array_equal(fast.image, slow.image) and nonzero(fast.events) == nonzero(slow.events)
    model_equals_oracle(p, light, cfg)
    return True


@pytest.mark.slow
@settings(max_examples=examples(300), deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(cfg=ANY_CONFIG, p=hostile_ptms(), light=LIGHTS)
def test_hostile_inputs_model_fast_path_and_oracle(cfg, p, light):
    evaluated = _model_engines_agree(p, light, cfg)
    event(f"{cfg.arch} {'evaluated' if evaluated else 'refused'}")


@settings(max_examples=examples(60), deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(name=st.sampled_from(list(rtl_model.PRESETS)), fixed=st.booleans(), p=hostile_ptms(h=3, w=4), light=LIGHTS)
def test_hostile_inputs_kernel(ctx, name, fixed, p, light):
    """The kernel against the model on hostile PTMs: the same image and events, or the same refusal."""
    cfg = rtl_model.preset(name)
    if fixed and not cfg.texel_light:
        lo, hi = rtl_model.architecture(cfg).shift_range
        cfg = cfg.replace(weight_shift=(lo + hi) // 2)
    try:
        rtl_model.run(p, light, cfg)
    except ConfigError:
        event(f"{name} refused")
        with pytest.raises(ConfigError):
            kernels.Session(p, ctx).run(light, cfg)
        return
    event(f"{name} evaluated")
    report = kernels.compare(kernels.Session(p, ctx), light, cfg)
    assert report is None, report


@pytest.mark.parametrize("name", ["mmx", "mmx-wide", "mmx16", "vlsi"])
@pytest.mark.parametrize("scale0, light, saturates", [(1e308, (2.0, 0.0), True), (1.0, (ptm.MAX_LIGHT, 0.0), True),
                                                      (1e-300, (1e-10, 0.0), False)])
def test_scales_and_lights_near_float64s_range(ctx, name, scale0, light, saturates):
    """Exact conversion takes any finite input: weights saturate (counted), nothing overflows a float,
    and the bound, out of its domain, says no more than 255 LSB."""
    p = _every_texel_of(0, [scale0, 0.5, 0.5, 1.0, 1.0, 1.0], [3, 0, 0, 0, 0, 0])
    cfg = rtl_model.preset(name)
    ev = _engines_agree(ctx, p, light, cfg)
    b = rtl_model.error_bound(cfg, p, light)
    assert 0 <= b.lsb <= 255
    assert (ev.events["weights"] >= 1 and not ev.frame.shift_qualified) == saturates


@pytest.mark.parametrize("name", list(rtl_model.PRESETS))
def test_a_light_beyond_the_limit_is_refused_by_every_engine(ctx, name):
    p = _every_texel_of(0, [1.0] * 6, [0] * 6)
    beyond = float(np.nextafter(ptm.MAX_LIGHT, np.inf))
    for engine in (lambda: rtl_model.run(p, (0.0, -beyond), rtl_model.preset(name)),
                   lambda: rtl_model.run(p, (0.0, -beyond), rtl_model.preset(name), trace=True),
                   lambda: kernels.Session(p, ctx).run((0.0, -beyond), rtl_model.preset(name))):
        with pytest.raises(ptm.PtmError, match=r"light: \|lu\| and \|lv\| must be at most 1000"):
            engine()


@pytest.mark.parametrize("arch", FRAME_ARCHS)
def test_a_fixed_shift_reports_whether_it_meets_the_rule(arch):
    cfg = rtl_model.preset(arch)
    lo, hi = rtl_model.architecture(cfg).shift_range
    scale = [1e5] * 6
    fixed = rtl_model.frame_constants(cfg.replace(weight_shift=lo + 1), scale, [0] * 6, 0.0, 0.0)
    assert fixed.weight_saturations > 0 and not fixed.shift_qualified
    assert _scalar.frame_stages(cfg.replace(weight_shift=lo + 1), scale, [0] * 6, 0.0, 0.0)["qualified"] is False
    ok = rtl_model.frame_constants(cfg.replace(weight_shift=lo + 1), [1e-3] * 6, [0] * 6, 0.0, 0.0)
    assert ok.shift_qualified and ok.weight_saturations == 0
