"""requantise against two independent oracles: exact rational arithmetic, and apytypes."""

from fractions import Fraction
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from tests.helpers import examples
from rtl_model import ConfigError, Format, Overflow, Rounding, requantise


def _round_rational(q: Fraction, mode: Rounding) -> int:
    fl = math.floor(q)
    frac = q - fl
    if mode is Rounding.TRN:
        return fl
    if mode is Rounding.TRN_ZERO:
        return fl if q >= 0 or frac == 0 else fl + 1
    if mode is Rounding.RND:
        return fl + (frac >= Fraction(1, 2))
    if frac != Fraction(1, 2):
        return fl + (frac > Fraction(1, 2))
    return fl + (fl % 2)  # ties to even


def _oracle(raw: int, src: Format, dst: Format, mode: Rounding, ovf: Overflow) -> int:
    value = Fraction(raw, 1) * Fraction(2) ** -src.frac_bits
    y = _round_rational(value * Fraction(2) ** dst.frac_bits, mode)
    if dst.min_raw <= y <= dst.max_raw:
        return y
    if ovf is Overflow.SAT:
        return max(dst.min_raw, min(dst.max_raw, y))
    y &= (1 << dst.bits) - 1
    return y - (1 << dst.bits) if dst.signed and y > dst.max_raw else y


FORMATS = [Format.s(4, 3), Format.u(3, 4), Format.s(2, 5), Format.u(7, 0), Format.s(6, -1), Format.u(2, 2)]


@pytest.mark.parametrize("mode", list(Rounding))
@pytest.mark.parametrize("ovf", list(Overflow))
def test_exhaustive_small_formats_against_rationals(mode, ovf):
    for src in FORMATS:
        xs = np.arange(src.min_raw, src.max_raw + 1)
        for dst in FORMATS:
            got, events = requantise(xs, src, dst, mode, ovf)
            want = [_oracle(int(x), src, dst, mode, ovf) for x in xs]
            assert got.tolist() == want, (src, dst)


def test_counts_overflow_events():
    y, n = requantise(np.array([-9, -8, 0, 7, 8, 100]), Format.s(8, 0), Format.s(4, 0), Rounding.TRN, Overflow.SAT)
    assert y.tolist() == [-8, -8, 0, 7, 7, 7] and n == 3
    y, n = requantise(np.array([-9, 8]), Format.s(5, 0), Format.s(4, 0), Rounding.TRN, Overflow.WRAP)
    assert y.tolist() == [7, -8] and n == 2


def test_ties():
    src, dst = Format.s(8, 1), Format.s(8, 0)  # values k/2
    xs = np.array([-5, -3, -1, 1, 3, 5])  # -2.5 -1.5 -0.5 0.5 1.5 2.5
    assert requantise(xs, src, dst, Rounding.TRN, Overflow.SAT)[0].tolist() == [-3, -2, -1, 0, 1, 2]
    assert requantise(xs, src, dst, Rounding.TRN_ZERO, Overflow.SAT)[0].tolist() == [-2, -1, 0, 0, 1, 2]
    assert requantise(xs, src, dst, Rounding.RND, Overflow.SAT)[0].tolist() == [-2, -1, 0, 1, 2, 3]
    assert requantise(xs, src, dst, Rounding.RND_CONV, Overflow.SAT)[0].tolist() == [-2, -2, 0, 0, 2, 2]


@pytest.mark.parametrize("bad, text", [
    (dict(bits=0, frac_bits=0, signed=False), "format width 0 is outside 1..60"),
    (dict(bits=61, frac_bits=0, signed=True), "format width 61 is outside 1..60"),
    (dict(bits=1, frac_bits=0, signed=True), "a signed format needs at least 2 bits"),
    (dict(bits=8, frac_bits=1.5, signed=True), "frac_bits 1.5 is not an integer"),
])
def test_format_validation_names_the_value(bad, text):
    with pytest.raises(ConfigError) as e:
        Format(**bad)
    assert text in str(e.value)


def test_format_parse_and_str():
    f = Format.parse("s3.13")
    assert (f.bits, f.int_bits, f.frac_bits, f.signed) == (16, 3, 13, True) and str(f) == "s3.13"
    assert Format.parse("u8") == Format.u(8, 0)
    with pytest.raises(ConfigError, match="x8"):
        Format.parse("x8")


def test_value_outside_its_format_is_refused():
    with pytest.raises(ConfigError, match="outside"):
        requantise(np.array([300]), Format.u(8), Format.u(8), Rounding.TRN, Overflow.SAT)


def test_shifts_beyond_the_host_are_refused():
    with pytest.raises(ConfigError, match="62"):
        requantise(np.array([1]), Format(8, 70, True), Format(8, 0, True), Rounding.TRN, Overflow.SAT)


# -- apytypes, pinned ----------------------------------------------------------
apytypes = pytest.importorskip("apytypes", reason="apytypes is a test dependency (pip install -e .[test])")
_APY_Q = {Rounding.TRN: "TRN", Rounding.TRN_ZERO: "TRN_ZERO", Rounding.RND: "RND", Rounding.RND_CONV: "RND_CONV"}


@settings(max_examples=examples(400), deadline=None)
@given(src_bits=st.integers(2, 48), src_frac=st.integers(-8, 48), dst_bits=st.integers(2, 48),
       dst_frac=st.integers(-8, 48), mode=st.sampled_from(list(Rounding)), ovf=st.sampled_from(list(Overflow)),
       data=st.data())
def test_signed_requantise_matches_apytypes(src_bits, src_frac, dst_bits, dst_frac, mode, ovf, data):
    src, dst = Format(src_bits, src_frac, True), Format(dst_bits, dst_frac, True)
    edge = [src.min_raw, src.max_raw, 0, -1, 1]
    xs = data.draw(st.lists(st.one_of(st.sampled_from(edge), st.integers(src.min_raw, src.max_raw)),
                            min_size=1, max_size=20))
    shift = src.frac_bits - dst.frac_bits
    assume(shift <= 62 and src.bits - shift <= 62)  # the host's limits, refused with an error (tested above)
    got, _ = requantise(np.array(xs), src, dst, mode, ovf)
    mask = (1 << src.bits) - 1
    arr = apytypes.APyFixedArray([x & mask for x in xs], int_bits=src.int_bits, frac_bits=src.frac_bits)
    out = arr.cast(int_bits=dst.int_bits, frac_bits=dst.frac_bits,
                   quantization=getattr(apytypes.QuantizationMode, _APY_Q[mode]),
                   overflow=getattr(apytypes.OverflowMode, ovf.name))
    want = [b - (1 << dst.bits) if b > dst.max_raw else b for b in (int(v) for v in out.to_bits())]
    assert got.tolist() == want
