"""The error bound holds (hypothesis hunts for a counterexample) and is not vacuous."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import ptm
from tests.helpers import examples
import rtl_model
from rtl_model import ConfigError
from tests.strategies import ANY_CONFIG, LIGHTS, small_ptms


def _measured(cfg, p, light):
    img, ev = rtl_model.evaluate(p, light, cfg, trace=True)
    ref = ptm.relight(p, light)
    bound = rtl_model.error_bound(cfg, p, light)
    mask = bound.in_domain(ref.luminance, ev.events)
    err = np.abs(img.astype(np.int64) - ref.image).max(axis=-1)
    return err, mask, bound


@settings(max_examples=examples(300), deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(cfg=ANY_CONFIG, p=small_ptms(h=4, w=4), light=LIGHTS)
def test_no_texel_exceeds_the_bound(cfg, p, light):
    try:
        err, mask, bound = _measured(cfg, p, light)
    except ConfigError:
        assume(False)
    assume(mask.any())
    assert err[mask].max() <= bound.lsb, (bound, err[mask].max())


@given(p=small_ptms(kind="LRGB", h=8, w=8), lu=st.floats(-1, 1), lv=st.floats(-1, 1))
@settings(max_examples=examples(100), deadline=None)
def test_bound_holds_for_per_texel_lights(p, lu, lv):
    cfg = rtl_model.preset("vlsi-texel")
    rng = np.random.default_rng(abs(hash((lu, lv))) % 2**32)
    light = (np.clip(lu + rng.uniform(-1, 1, (8, 8)), -2, 2), np.clip(lv + rng.uniform(-1, 1, (8, 8)), -2, 2))
    try:
        err, mask, bound = _measured(cfg, p, light)
    except ConfigError:
        assume(False)
    assume(mask.any())
    assert err[mask].max() <= bound.lsb


@pytest.mark.parametrize("name", list(rtl_model.PRESETS))
@pytest.mark.parametrize("kind", ["LRGB", "RGB"])
def test_bound_is_not_vacuous(name, kind, fitted):
    """On a fitted PTM the measured worst case reaches the bound within one LSB (bounds are 1..3 LSB)."""
    p = fitted[kind]
    cfg = rtl_model.preset(name)
    worst, bound_max = 0, 0
    for light in [(0, 0), (0.5, -0.3), (-0.9, 0.2), (0.1, 0.95), (-2, 0), (0.33, 0.61)]:
        err, mask, bound = _measured(cfg, p, light)
        assert mask.mean() > 0.5
        worst = max(worst, int(err[mask].max()))
        bound_max = max(bound_max, bound.lsb)
        assert err[mask].max() <= bound.lsb
    assert worst >= bound_max - 1 and worst >= 1, (worst, bound_max)


def test_clamping_is_outside_the_domain_and_shows(fitted):
    """mmx clamps L at 255: those texels are excluded from the bound, and there the error is large."""
    p = fitted["LRGB"]
    cfg = rtl_model.preset("mmx")
    err, mask, bound = _measured(cfg, p, (0.5, -0.3))
    assert (~mask).any() and err[~mask].max() > bound.lsb
