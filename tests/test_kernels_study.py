"""The fused study kernel's statistics equal those computed from the numpy images, exactly."""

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
