import numpy as np
import pytest

import ptm
from tests.helpers import random_ptm


def test_the_kind_and_size_come_from_the_arrays():
    lrgb = ptm.Ptm(np.zeros((2, 5, 6), np.uint8), np.zeros((2, 5, 3), np.uint8), np.ones(6), np.zeros(6, int))
    rgb = ptm.Ptm(np.zeros((3, 4, 3, 6), np.uint8), None, np.ones(6), np.zeros(6, int))
    assert (lrgb.kind, lrgb.height, lrgb.width) == ("LRGB", 2, 5)
    assert (rgb.kind, rgb.height, rgb.width) == ("RGB", 3, 4)


def test_dequantised_is_raw_minus_bias_times_scale(rng):
    p = random_ptm(rng)
    y, x, i = 2, 3, 4
    want = (int(p.coeffs[y, x, i]) - int(p.bias[i])) * float(p.scale[i])
    assert p.dequantised()[y, x, i] == want


@pytest.mark.parametrize(
    "change, field",
    [
        (dict(coeffs=np.zeros((2, 2, 5), np.uint8)), "coeffs"),
        (dict(coeffs=np.zeros((2, 2, 6), np.int16)), "coeffs"),
        (dict(coeffs=np.zeros((0, 2, 6), np.uint8), rgb=np.zeros((0, 2, 3), np.uint8)), "coeffs"),
        (dict(rgb=None), "rgb"),
        (dict(rgb=np.zeros((2, 2, 3), np.float32)), "rgb"),
        (dict(scale=np.array([1, 1, 1, 1, 1, np.nan])), "scale"),
        (dict(scale=np.ones(5)), "scale"),
        (dict(bias=np.array([0, 0, 0, 0, 0, 0.5])), "bias"),
        (dict(bias=np.array([0, 0, 0, 0, 0, 2**40])), "bias"),
    ],
)
def test_validation_names_the_field(change, field):
    base = dict(coeffs=np.zeros((2, 2, 6), np.uint8), rgb=np.zeros((2, 2, 3), np.uint8),
                scale=np.ones(6), bias=np.zeros(6, int))
    base.update(change)
    with pytest.raises(ptm.PtmError) as e:
        ptm.Ptm(**base)
    assert e.value.field == field
    assert field in str(e.value)


def test_rgb_ptm_refuses_colour_bytes():
    with pytest.raises(ptm.PtmError, match="rgb"):
        ptm.Ptm(np.zeros((2, 2, 3, 6), np.uint8), np.zeros((2, 2, 3), np.uint8), np.ones(6), np.zeros(6, int))
