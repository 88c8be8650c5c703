"""The palette lookup kernels (ptm_palette.cl) equal rtl_model.lookup bit for bit, events included."""

from __future__ import annotations

import numpy as np
import pytest

import kernels
import ptm
from rtl_model import ConfigError
from rtl_model import lookup as L
from tests.helpers import random_ptm
from tests.test_rtl_model_palette import LIGHTS


@pytest.fixture(scope="module")
def sessions(fitted, ctx):
    """{(kind, in_table): (palettised PTM, its session)} for both PTM kinds and both forms."""
    out = {}
    for kind in ("LRGB", "RGB"):
        for in_table in (False, True):
            q = ptm.palettise(fitted[kind], 48, colour_in_table=in_table)
            out[kind, in_table] = (q, kernels.PaletteSession(q, ctx))
    return out


def _nonzero(d):
    return {k: v for k, v in d.items() if v}


@pytest.mark.parametrize("name", list(L.LOOKUP_PRESETS))
@pytest.mark.parametrize("in_table", [False, True])
@pytest.mark.parametrize("kind", ["LRGB", "RGB"])
def test_kernel_equals_model(sessions, name, in_table, kind):
    q, s = sessions[kind, in_table]
    cfg = L.LOOKUP_PRESETS[name]
    counted = False
    for light in LIGHTS:
        m = L.run_lookup(q, light, cfg)
        k = s.run(light, cfg)
        assert np.array_equal(k.out, m.out), light
        assert k.events == _nonzero(m.events), light  # the same names, per entry and per texel
        s.launch(light, cfg, count_events=False)  # the image-only build the bench times
        assert np.array_equal(s.read_image(), m.out), light
        counted |= bool(k.events)
    assert counted


def test_a_per_texel_light_is_refused(sessions):
    q, s = sessions["LRGB", False]
    maps = (np.zeros(q.coeffs.shape[:2]), np.zeros(q.coeffs.shape[:2]))
    with pytest.raises(ConfigError, match="frame-light"):
        s.run(maps, L.LOOKUP.preset("mmx-lut"))


def test_an_unpalettised_ptm_is_refused(rng, ctx):
    with pytest.raises(ptm.PtmError, match="no palette"):
        kernels.PaletteSession(random_ptm(rng), ctx)
