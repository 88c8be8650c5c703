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
    # a tie: q = fl + 1/2 exactly
    if mode is Rounding.RND_ZERO:
        return fl + 1 if q < 0 else fl
    if mode is Rounding.RND_INF:
        return fl if q < 0 else fl + 1
    if mode is Rounding.RND_MIN_INF:
        return fl
    return fl + (fl % 2)  # RND_CONV: ties to even


def _oracle(raw: int, src: Format, dst: Format, mode: Rounding, ovf: Overflow) -> int:
    value = Fraction(raw, 1) * Fraction(2) ** -src.frac_bits
    y = _round_rational(value * Fraction(2) ** dst.frac_bits, mode)
    lo = -dst.max_raw if (ovf is Overflow.SAT_SYM and dst.signed) else dst.min_raw
    if lo <= y <= dst.max_raw:
        return y
    if ovf in (Overflow.SAT, Overflow.SAT_SYM):
        return max(lo, min(dst.max_raw, y))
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
#: apytypes takes ac_fixed's names for every rounding ptmsim models.
_APY_Q = {m: m.name for m in Rounding}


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
    # apytypes has no symmetric saturation: SAT_SYM is its SAT followed by raising the most negative
    # value to -max (clip(clip(y, min, max), -max, max) = clip(y, -max, max) as -max > min).
    apy_ovf = "SAT" if ovf is Overflow.SAT_SYM else ovf.name
    out = arr.cast(int_bits=dst.int_bits, frac_bits=dst.frac_bits,
                   quantization=getattr(apytypes.QuantizationMode, _APY_Q[mode]),
                   overflow=getattr(apytypes.OverflowMode, apy_ovf))
    want = [b - (1 << dst.bits) if b > dst.max_raw else b for b in (int(v) for v in out.to_bits())]
    if ovf is Overflow.SAT_SYM:
        want = [max(w, -dst.max_raw) for w in want]
    assert got.tolist() == want


@pytest.mark.parametrize("text, want", [
    ("AC_RND_CONV", Rounding.RND_CONV), ("ap_rnd_inf", Rounding.RND_INF), ("AP_RND_MIN_INF", Rounding.RND_MIN_INF),
    ("AC_RND_ZERO", Rounding.RND_ZERO), ("AC_TRN", Rounding.TRN), ("AP_TRN_ZERO", Rounding.TRN_ZERO),
    ("TIES_EVEN", Rounding.RND_CONV), ("ties_away", Rounding.RND_INF), ("TO_ZERO", Rounding.TRN_ZERO),
])
def test_roundings_take_ac_fixed_ap_fixed_and_apytypes_names(text, want):
    assert Rounding.parse(text) is want


@pytest.mark.parametrize("text, want", [("AP_SAT", Overflow.SAT), ("AC_SAT_SYM", Overflow.SAT_SYM),
                                        ("ac_wrap", Overflow.WRAP), ("sat_sym", Overflow.SAT_SYM)])
def test_overflows_take_ac_fixed_and_ap_fixed_names(text, want):
    assert Overflow.parse(text) is want


@pytest.mark.parametrize("text, says", [("AC_SAT_ZERO", "saturation to zero"), ("AP_WRAP_SM", "sign-magnitude"),
                                        ("JAM", "jamming")])
def test_modes_ptmsim_does_not_model_are_refused_by_name(text, says):
    with pytest.raises(ConfigError, match=f"{says}.*is not modelled; choose one of"):
        Rounding.parse(text) if text == "JAM" else Overflow.parse(text)


def test_sat_sym_never_produces_the_most_negative_value():
    y, n = requantise(np.array([-9, -8, -7, 0, 7, 8]), Format.s(8, 0), Format.s(4, 0), Rounding.TRN, Overflow.SAT_SYM)
    assert y.tolist() == [-7, -7, -7, 0, 7, 7] and n == 3  # -8 fits the wire but not -7..7: it counts
    y, n = requantise(np.array([-3, 0, 20]), Format.s(8, 0), Format.u(4, 0), Rounding.TRN, Overflow.SAT_SYM)
    assert y.tolist() == [0, 0, 15] and n == 2  # unsigned: the same as SAT


def test_ties_in_each_nearest_mode_by_hand():
    xs = np.array([-6, -5, -3, -2, -1, 1, 2, 3, 5, 6])  # s.1 values -3, -2.5, -1.5, -1, -0.5, 0.5, 1, 1.5, 2.5, 3
    src, dst = Format(8, 1, True), Format(8, 0, True)
    rows = {Rounding.RND: [-3, -2, -1, -1, 0, 1, 1, 2, 3, 3], Rounding.RND_ZERO: [-3, -2, -1, -1, 0, 0, 1, 1, 2, 3],
            Rounding.RND_INF: [-3, -3, -2, -1, -1, 1, 1, 2, 3, 3], Rounding.RND_MIN_INF: [-3, -3, -2, -1, -1, 0, 1, 1, 2, 3],
            Rounding.RND_CONV: [-3, -2, -2, -1, 0, 0, 1, 2, 2, 3]}
    for mode, want in rows.items():
        assert requantise(xs, src, dst, mode, Overflow.SAT)[0].tolist() == want, mode
