"""Mip-maps (ptm._mip): sizes down to 1x1, odd sides, the float and byte ways, and the seed's claim."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ptm
from ptm import _mip as M
from tests.helpers import examples, random_ptm


@pytest.mark.parametrize("w, h", [(1, 1), (2, 1), (5, 3), (7, 8), (64, 48)])
@pytest.mark.parametrize("method", M.MIP_METHODS)
def test_every_level_down_to_one_texel(rng, w, h, method):
    levels = M.mip_levels(random_ptm(rng, h, w), method)
    sizes = [(q.width, q.height) for q in levels]
    assert sizes[0] == (w, h) and sizes[-1] == (1, 1)
    for (w0, h0), (w1, h1) in zip(sizes, sizes[1:]):
        assert (w1, h1) == (-(-w0 // 2), -(-h0 // 2))
    assert len(levels) == (max(w, h) - 1).bit_length() + 1


def test_odd_sides_repeat_their_last_row_and_column():
    a = np.arange(15, dtype=np.int64).reshape(3, 5)
    s = M.box_sum(a)
    assert s.shape == (2, 3)
    assert s[0, 0] == 0 + 1 + 5 + 6
    assert s[0, 2] == 4 + 4 + 9 + 9  # last column with itself
    assert s[1, 0] == 10 + 11 + 10 + 11  # last row with itself
    assert s[1, 2] == 4 * 14


@settings(max_examples=examples(60), deadline=None)
@given(c=st.lists(st.integers(0, 255), min_size=24, max_size=24), rounding=st.sampled_from(["RND", "TRN"]))
def test_bytes_are_the_rounded_mean_of_four(c, rounding):
    coeffs = np.array(c, np.uint8).reshape(2, 2, 6)
    p = ptm.Ptm(coeffs, np.zeros((2, 2, 3), np.uint8), np.ones(6), np.zeros(6, int))
    q = M.mip_level(p, "bytes", rounding)
    s = sum(int(coeffs[y, x, 0]) for y in range(2) for x in range(2))
    want = (s + 2) // 4 if rounding == "RND" else s // 4
    assert q.coeffs[0, 0, 0] == want and q.scale.tolist() == p.scale.tolist()


def test_float_levels_are_the_box_filter_of_the_float_coefficients(rng):
    """A float level is quantised from the float mean of the full-size coefficients (never from a
    quantised level): every coefficient within half a step of it."""
    p = random_ptm(rng, 16, 12)
    levels = M.mip_levels(p, "float")
    a = p.dequantised()
    for q in levels[1:]:
        a = M.box_mean(a)
        assert np.all(np.abs(q.dequantised() - a) <= q.scale / 2 * (1 + 1e-9))


def test_the_seeds_claim_holds_for_the_polynomial_and_not_for_shaded_normal_maps(fitted):
    from reports._mip_report import mip_section

    m = mip_section("fitted", fitted["LRGB"])
    for r in m["rows"]:
        assert r["unquantised_lum"]["max"] < 1e-9  # linear in the coefficients: exact up to float rounding
    first = m["rows"][0]
    assert first["float_lum"]["mean"] < 1.0 and first["bytes_lum"]["mean"] < 2.0
    # mip-mapping a normal map and shading it smooths the geometry: far larger errors
    assert first["normal_map_shading"]["mean"] > 3 * first["float_lum"]["mean"]


def test_bad_methods_are_refused(rng):
    with pytest.raises(ptm.PtmError, match="method") as e:
        M.mip_levels(random_ptm(rng), "bilinear")
    assert e.value.field == "method"
    with pytest.raises(ptm.PtmError, match="rounding"):
        M.mip_level(random_ptm(rng), "bytes", "RND_CONV")
