"""Floating-point wire formats (rtl_model._float) against oracles that share nothing with them: apytypes'
APyFloat (IEEE-style formats, every rounding direction), numpy's float16 and ml_dtypes (OCP's E4M3,
bfloat16), on every value of the small formats, the midpoints between neighbours and the float64 values
either side of each midpoint, and by hypothesis elsewhere."""

from __future__ import annotations

import apytypes as apy
import ml_dtypes
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rtl_model import ConfigError
from rtl_model._float import FLOAT_FORMATS, FloatFormat, FloatRounding, decode, float_format, quantise

#: numpy warns when an oracle's cast overflows, which the probes do on purpose.
pytestmark = pytest.mark.filterwarnings("ignore:overflow encountered in cast:RuntimeWarning")

_APY = {FloatRounding.RNE: apy.QuantizationMode.TIES_EVEN, FloatRounding.RNA: apy.QuantizationMode.TIES_AWAY,
        FloatRounding.RTZ: apy.QuantizationMode.TO_ZERO, FloatRounding.RUP: apy.QuantizationMode.TO_POS,
        FloatRounding.RDN: apy.QuantizationMode.TO_NEG}


def _apy_bits(x: float, fmt: FloatFormat, rounding: FloatRounding) -> int:
    return int(apy.APyFloat.from_float(float(x), 11, 52).cast(fmt.exp_bits, fmt.man_bits, fmt.bias,
                                                              _APY[rounding]).to_bits())


def _probes(fmt: FloatFormat) -> np.ndarray:
    """Every finite value of a small format, the midpoints between neighbours, the float64 values either
    side of each, beyond the largest, and the special values."""
    values = decode(np.arange(1 << fmt.bits, dtype=np.uint64), fmt)
    finite = np.unique(values[np.isfinite(values)])
    mids = (finite[:-1] + finite[1:]) / 2
    probes = np.concatenate([finite, mids, np.nextafter(mids, np.inf), np.nextafter(mids, -np.inf),
                             [fmt.max_finite * 1.0625, fmt.max_finite * 4, 1e300, -1e300, np.inf, -np.inf, np.nan,
                              0.0, -0.0, 5e-324, -5e-324]])
    return probes


def _same(ours: np.ndarray, theirs: np.ndarray, fmt: FloatFormat) -> np.ndarray:
    """Equal bit patterns, any NaN equal to any NaN."""
    nan = np.isnan(decode(ours, fmt)) & np.isnan(decode(theirs, fmt))
    return (ours == theirs) | nan


@pytest.mark.parametrize("name", ["e5m2", "e4m3_ieee", "e3m2", "e2m1", "e3m4"])
@pytest.mark.parametrize("rounding", list(FloatRounding))
def test_small_ieee_formats_equal_apytypes_everywhere(name, rounding):
    fmt = FloatFormat(name, 4, 3) if name == "e4m3_ieee" else float_format(name)
    x = _probes(fmt)
    ours, _ = quantise(x, fmt, rounding)
    theirs = np.array([_apy_bits(v, fmt, rounding) for v in x], np.uint64)
    ok = _same(ours, theirs, fmt)
    assert ok.all(), [(x[i], int(ours[i]), int(theirs[i])) for i in np.flatnonzero(~ok)[:5]]


def test_fp16_equals_numpy_half_on_every_value_and_every_midpoint():
    fmt = FLOAT_FORMATS["fp16"]
    x = _probes(fmt)
    ours, values = quantise(x, fmt)
    theirs = x.astype(np.float16).view(np.uint16).astype(np.uint64)
    assert _same(ours, theirs, fmt).all()
    finite = np.isfinite(x.astype(np.float16))
    assert np.array_equal(values[finite], x.astype(np.float16).astype(np.float64)[finite])


@pytest.mark.parametrize("name, theirs", [("e4m3", ml_dtypes.float8_e4m3fn), ("e5m2", ml_dtypes.float8_e5m2),
                                          ("bf16", ml_dtypes.bfloat16)])
def test_ml_dtypes_formats_round_to_nearest_even_alike(name, theirs):
    """OCP's E4M3 (no infinities: overflow and infinity to NaN, 464 the tie to 448), E5M2 and bfloat16."""
    fmt = FLOAT_FORMATS[name]
    x = _probes(fmt) if fmt.bits <= 8 else np.concatenate([
        _probes(FloatFormat("bf16-low", 8, 7)).astype(np.float64)[:200000]])
    ours, _ = quantise(x, fmt)
    want = x.astype(theirs).view(np.uint8 if fmt.bits == 8 else np.uint16).astype(np.uint64)
    ok = _same(ours, want, fmt)
    assert ok.all(), [(x[i], int(ours[i]), int(want[i])) for i in np.flatnonzero(~ok)[:5]]


def test_e4m3_values_as_the_ocp_specification_gives_them():
    fmt = FLOAT_FORMATS["e4m3"]
    assert fmt.max_finite == 448 and fmt.bias == 7 and fmt.nan_bits == 0x7F
    bits, values = quantise(np.array([448.0, 464.0, 465.0, 1e9, -np.inf, 2.0 ** -9, 2.0 ** -10, 0.0146484375]), fmt)
    assert bits.tolist()[:3] == [0x7E, 0x7E, 0x7F] and np.isnan(values[2]) and np.isnan(values[3])
    assert np.isnan(values[4]) and values[5] == 2.0 ** -9 and values[6] == 0 and values[7] == 0.015625
    sat = FloatFormat("e4m3-sat", 4, 3, infinities=False, overflow="saturate")
    assert quantise(np.array([1e9, -np.inf]), sat)[1].tolist() == [448.0, -448.0]


def test_flush_to_zero_and_saturation():
    ftz = FloatFormat("fp16-ftz", 5, 10, subnormals=False)
    tiny = 2.0 ** -15  # a subnormal of fp16
    _, v = quantise(np.array([tiny, -tiny, 2.0 ** -14, 2.0 ** -14 * (1 - 2.0 ** -12)]), ftz)
    assert v[0] == 0 and v[1] == 0 and np.signbit(v[1]) and v[2] == 2.0 ** -14
    assert v[3] == 2.0 ** -14  # rounds up to the smallest normal: kept
    sat = FloatFormat("fp16-sat", 5, 10, overflow="saturate")
    assert quantise(np.array([1e6, -np.inf, np.inf]), sat)[1].tolist() == [65504.0, -65504.0, 65504.0]


@settings(max_examples=300, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False, width=64), st.integers(2, 8), st.integers(1, 12),
       st.sampled_from(list(FloatRounding)))
def test_any_ieee_format_equals_apytypes(x, e, m, rounding):
    fmt = FloatFormat(f"e{e}m{m}", e, m)
    ours, _ = quantise(np.array([x]), fmt, rounding)
    assert _same(ours, np.array([_apy_bits(x, fmt, rounding)], np.uint64), fmt).all()


@settings(max_examples=200, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False, width=64), st.sampled_from(list(FloatRounding)))
def test_fp32_equals_apytypes(x, rounding):
    fmt = FLOAT_FORMATS["fp32"]
    ours, _ = quantise(np.array([x]), fmt, rounding)
    assert _same(ours, np.array([_apy_bits(x, fmt, rounding)], np.uint64), fmt).all()
    if rounding is FloatRounding.RNE:
        assert int(ours[0]) == int(np.array([x]).astype(np.float32).view(np.uint32)[0])


def test_bad_formats_are_refused():
    for bad in (dict(exp_bits=1, man_bits=3), dict(exp_bits=5, man_bits=60), dict(exp_bits=4, man_bits=0)):
        with pytest.raises(ConfigError):
            FloatFormat("bad", **bad)
    with pytest.raises(ConfigError, match="unknown float format"):
        float_format("fp7")
    assert float_format("e6m9").bits == 16
