"""The numpy model equals the naive scalar oracle, stage by stage, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings

import rtl_model
from rtl_model import _scalar
from tests.strategies import ANY_CONFIG, CORNER_LIGHTS, LIGHTS, small_ptms
from tests.helpers import examples, model_equals_oracle, random_ptm


@pytest.mark.parametrize("name", list(rtl_model.PRESETS))
@pytest.mark.parametrize("kind", ["LRGB", "RGB"])
def test_presets_on_corner_lights(name, kind):
    rng = np.random.default_rng(7)
    p = random_ptm(rng, 4, 5, kind)
    p = p.replace(bias=np.array([0, 255, 128, 127, 3, 0]), scale=np.array([2.0, 2.0, 1.5, 3.0, 0.25, 2.0]))
    compared = 0
    for light in CORNER_LIGHTS:
        compared += model_equals_oracle(p, light, rtl_model.preset(name)) is not None
    assert compared == len(CORNER_LIGHTS)


def test_per_texel_light_on_the_texel_datapath():
    rng = np.random.default_rng(8)
    p = random_ptm(rng, 3, 4, "LRGB").replace(scale=np.array([2.0, 1.0, 0.5, 3.0, 2.5, 1.25]))
    cfg = rtl_model.preset("vlsi-texel")
    lu = rng.uniform(-2, 2, (3, 4))
    lv = rng.uniform(-2, 2, (3, 4))
    img, ev = rtl_model.evaluate(p, (lu, lv), cfg, trace=True)
    for y in range(3):
        for x in range(4):
            o = _scalar.texel_stages(cfg, p.coeffs[y, x].tolist(), p.rgb[y, x].tolist(), p.scale.tolist(),
                                     p.bias.tolist(), (lu[y, x], lv[y, x]))
            assert img[y, x].tolist() == o["out"]
            assert ev.stages["lum"][y, x] == o["channels"][0]["lum"]


@settings(max_examples=examples(150), deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(cfg=ANY_CONFIG, p=small_ptms(), light=LIGHTS)
def test_drawn_configs_agree_with_the_oracle(cfg, p, light):
    ev = model_equals_oracle(p, light, cfg)
    assume(ev is not None)
