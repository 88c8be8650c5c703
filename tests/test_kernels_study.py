"""The study's statistics on the device (eval_ptm and ptm_stats.cl for frame lights, the fused kernel for
vlsi-texel) equal those computed from the numpy images, exactly."""

from __future__ import annotations

import numpy as np
import pytest

import kernels
import ptm
import rtl_model
from tests.helpers import random_ptm

LIGHTS = [(0.0, 0.0), (0.5, -0.3), (-0.9, 0.2), (1.5, 0.9), (0.1, 0.95), (-2.0, 0.0), (1.0, 1.0)]



def _numpy_stats(p, light, cfg):
    return rtl_model.error_stats(rtl_model.evaluate(p, light, cfg), ptm.relight(p, light).image)


@pytest.mark.parametrize("kind", ["LRGB", "RGB"])
def test_study_equals_numpy_on_fitted_and_random_ptms(ctx, kind, fitted):
    for p in (fitted[kind], random_ptm(np.random.default_rng(4), 37, 300, kind)):
        s = kernels.Session(p, ctx)
        for name in rtl_model.PRESETS:
            cfg = rtl_model.preset(name)
            got = s.study(cfg, LIGHTS)
            assert got == [_numpy_stats(p, light, cfg) for light in LIGHTS], name


@pytest.mark.parametrize("h, w", [(1, 1), (3, 5), (1, 9), (23, 23)])
def test_study_at_sizes_that_leave_a_partial_vector_and_group(ctx, h, w):
    """Spare lanes of the last 8 texels and the last group's missing work-items count nothing."""
    p = random_ptm(np.random.default_rng(h * w), h, w, "LRGB")
    s = kernels.Session(p, ctx)
    for name in ("mmx", "vlsi", "vlsi-texel"):
        cfg = rtl_model.preset(name)
        assert s.study(cfg, LIGHTS) == [_numpy_stats(p, light, cfg) for light in LIGHTS], name


def test_study_of_a_uniform_ptm_fills_one_bin_per_group(ctx):
    """Every texel the same: a group's 512 texels x 3 channels land in one bin, the most the packed
    histogram fields ever hold (6 bits for a work-item's 24, then unpacked per work-item)."""
    rng = np.random.default_rng(9)
    one = random_ptm(rng, 1, 1, "LRGB")
    p = one.replace(coeffs=np.broadcast_to(one.coeffs, (64, 96, 6)).copy(), rgb=np.broadcast_to(one.rgb, (64, 96, 3)).copy())
    s = kernels.Session(p, ctx)
    cfg = rtl_model.preset("mmx")
    got = s.study(cfg, LIGHTS)
    want = [_numpy_stats(p, light, cfg) for light in LIGHTS]
    assert got == want
    assert any(max(st.hist) == st.count for st in want)  # a single bin holds every value


def test_study_of_swept_configs(ctx, real_fitted):
    p = real_fitted
    s = kernels.Session(p, ctx)
    base = rtl_model.preset("vlsi")
    for cfg in (base.replace(product_bits=18, acc_bits=20), base.replace(weight_bits=10, product_bits=12, lum_frac_bits=1),
                base.replace(lum_int_bits=8, color_norm="shift8", color_round=rtl_model.Rounding.TRN)):
        assert s.study(cfg, LIGHTS) == [_numpy_stats(p, light, cfg) for light in LIGHTS]


def test_stats_fields():
    img = np.array([[[10, 12, 9]]], np.uint8)
    ref = np.array([[[10, 10, 20]]], np.uint8)
    st = rtl_model.error_stats(img, ref)
    assert (st.count, st.max_abs, st.sum, st.sum_sq, st.exact) == (3, 11, -9, 125, 1)
    assert st.hist[0] == 1 and st.hist[rtl_model.HIST_HALF + 1] == 1 and st.hist[rtl_model.HIST_HALF + 3] == 1
