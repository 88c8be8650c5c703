"""The per-frame shift search starts at the largest shift that saturates no weight (a weight saturated at
F is saturated at every larger F): the same frame constants as the search from the top of the range, on
drawn configs, scales, biases and lights, extreme ones among them (issue 27: the search took 65% of a
sweep's host time)."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rtl_model
from rtl_model import ConfigError, Rounding
from rtl_model.arch import _base
from tests.helpers import examples
from tests.strategies import mmx_configs, vlsi_configs

SCALES = st.lists(st.one_of(st.floats(1e-6, 20.0), st.sampled_from([0.0, 1e-300, 2.0 ** -40, 1e6, 3.0])),
                  min_size=6, max_size=6)
LIGHT = st.floats(-8.0, 8.0)


@settings(max_examples=examples(300), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cfg=st.one_of(mmx_configs(), vlsi_configs(), st.sampled_from([rtl_model.preset(n) for n in
                                                                     ("mmx", "mmx-wide", "mmx16", "vlsi")])),
       scale=SCALES, bias=st.lists(st.integers(0, 255), min_size=6, max_size=6), lu=LIGHT, lv=LIGHT)
def test_the_bounded_search_takes_the_shift_the_full_search_takes(cfg, scale, bias, lu, lv):
    if cfg.texel_light:
        return
    arch = rtl_model.architecture(cfg)
    try:
        fast = arch.frame_constants(cfg, np.array(scale), np.array(bias), lu, lv)
    except ConfigError as e:
        fast = e.detail
    original = _base.unsaturated_shift
    try:
        _base.unsaturated_shift = lambda targets, bits, rounding, limit: limit  # the search from the top
        try:
            full = arch.frame_constants(cfg, np.array(scale), np.array(bias), lu, lv)
        except ConfigError as e:
            full = e.detail
    finally:
        _base.unsaturated_shift = original
    assert fast == full


def test_the_bound_is_the_largest_unsaturated_shift():
    from rtl_model._exact import dyadic, round_dyadic

    rng = np.random.default_rng(3)
    for _ in range(2000):
        t = [dyadic(float(x)) for x in rng.choice([-1, 1], 3) * 10.0 ** rng.uniform(-12, 12, 3)]
        bits, mode = int(rng.integers(2, 33)), Rounding(list(Rounding)[int(rng.integers(len(Rounding)))])
        f = _base.unsaturated_shift(t, bits, mode, 200)
        lo, hi = -(1 << (bits - 1)), (1 << (bits - 1)) - 1
        fits = lambda g: all(lo <= round_dyadic(x, g, mode) <= hi for x in t)  # noqa: E731
        assert fits(f) and (f == 200 or not fits(f + 1))


def test_weight_errors_are_the_exact_difference_rounded_once():
    """Integer arithmetic and one scaling by a power of two (was Fractions, 40% of the frame constants' time),
    against the exact rational rounded once by Fraction, over float64's whole range."""
    import math
    from fractions import Fraction

    from rtl_model._exact import dyadic

    rng = np.random.default_rng(1)
    for _ in range(20000):
        t = [dyadic(float(x)) for x in rng.choice([-1, 1], 6) * 10.0 ** rng.uniform(-320, 308, 6)]
        f, w = int(rng.integers(0, 64)), [int(x) for x in rng.integers(-2**40, 2**40, 6)]
        want = []
        for (n, e), wi in zip(t, w):
            err = Fraction(wi, 1 << f) - Fraction(n) * Fraction(2) ** e
            try:
                want.append(float(err))
            except OverflowError:
                want.append(math.inf if err > 0 else -math.inf)
        assert _base.weight_errors(t, w, f) == tuple(want)
