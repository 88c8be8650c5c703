"""The normals datapath's OpenCL kernel equals rtl_model.normals bit for bit, events included."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import kernels
import ptm
from rtl_model import ConfigError, Rounding
from rtl_model import normals as N
from tests.helpers import examples, random_ptm
from tests.test_rtl_model_normals import _dome, normals_configs


def _same(p, cfg, ctx):
    m = N.run_normals(cfg, p.coeffs, p.scale, p.bias)
    k = kernels.run_normals(p, cfg, ctx)
    assert np.array_equal(k.out, m.out) and np.array_equal(k.valid, m.valid)
    assert k.events == m.events
    return m


@pytest.mark.parametrize("rounding", list(Rounding))
@pytest.mark.parametrize("sqrt", ["exact", "table"])
def test_every_rounding_and_root_on_a_dome(ctx, rounding, sqrt):
    m = _same(_dome(), N.NormalsConfig(quot_frac=9, div_round=rounding, sqrt=sqrt, sqrt_table_bits=7), ctx)
    assert 0 < m.valid.sum() < m.valid.size


def test_presets_on_the_fitted_ptm(ctx, fitted):
    for cfg in N.NORMALS_PRESETS.values():
        m = _same(fitted["LRGB"], cfg, ctx)
        assert m.valid.any()


def test_saturation_is_counted_alike(ctx):
    a = np.array([[[-1, -1, 0, 500, 0, 0], [-60, -60, 0, 30, 20, 100]]], dtype=float)
    m = _same(ptm.quantise(ptm.FloatPtm(a, np.zeros((1, 2, 3)))), N.NormalsConfig(), ctx)
    assert m.events["quot"] == 1


@settings(max_examples=examples(20), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cfg=normals_configs(), seed=st.integers(0, 2**32 - 1))
def test_drawn_configs(ctx, cfg, seed):
    for p in (_dome(9, 11), random_ptm(np.random.default_rng(seed), 6, 7).replace(scale=np.full(6, 0.75))):
        try:
            _same(p, cfg, ctx)
        except ConfigError as e:
            assert e.field == "scale"


def test_refusals_are_the_models(ctx):
    p = random_ptm(np.random.default_rng(1), 2, 2)
    with pytest.raises(ConfigError, match="bias"):
        kernels.run_normals(p.replace(bias=np.array([0, 0, 300, 0, 0, 0])), N.NormalsConfig(), ctx)
    with pytest.raises(ptm.PtmError, match="LRGB"):
        kernels.run_normals(random_ptm(np.random.default_rng(1), 2, 2, "RGB"), N.NormalsConfig(), ctx)
