"""Hypothesis strategies shared by the rtl_model tests: datapath configs, PTMs, lights."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import ptm
import rtl_model
from rtl_model import ConfigError, Format, Overflow, Rounding

ROUNDINGS = st.sampled_from(list(Rounding))
OVERFLOWS = st.sampled_from(list(Overflow))


@st.composite
def vlsi_configs(draw):
    wb = draw(st.integers(4, 24))
    fields = dict(
        arch="vlsi", name="drawn",
        weight_bits=wb,
        weight_shift=draw(st.one_of(st.none(), st.integers(0, 20))),
        weight_round=draw(ROUNDINGS),
        product_bits=draw(st.one_of(st.none(), st.integers(9, wb + 8))),
        product_round=draw(ROUNDINGS),
        acc_overflow=draw(OVERFLOWS),
        lum_int_bits=draw(st.integers(7, 11)),
        lum_frac_bits=draw(st.integers(0, 8)),
        lum_round=draw(ROUNDINGS),
        lum_overflow=draw(OVERFLOWS),
        color_norm=draw(st.sampled_from(["div255", "shift8"])),
        color_round=draw(ROUNDINGS),
    )
    pw = wb + 8 if fields["product_bits"] is None else fields["product_bits"]
    fields["acc_bits"] = draw(st.one_of(st.none(), st.integers(pw, min(60, pw + 6))))
    return rtl_model.DatapathConfig(**fields)


@st.composite
def texel_configs(draw):
    def fmt(int_lo, int_hi, frac_lo, frac_hi):
        return Format.s(draw(st.integers(int_lo, int_hi)), draw(st.integers(frac_lo, frac_hi)))

    pf = fmt(12, 20, 0, 12)
    return rtl_model.DatapathConfig(
        arch="vlsi-texel", name="drawn",
        light_fmt=fmt(2, 4, 4, 14), term_fmt=fmt(2, 5, 4, 14), term_round=draw(ROUNDINGS),
        scale_fmt=Format.u(draw(st.integers(3, 6)), draw(st.integers(4, 14))),
        coef_fmt=fmt(10, 14, 0, 10), coef_round=draw(ROUNDINGS), product_fmt=pf, product_round=draw(ROUNDINGS),
        acc_bits=draw(st.one_of(st.none(), st.integers(pf.bits, min(60, pf.bits + 4)))),
        acc_overflow=draw(OVERFLOWS), lum_int_bits=draw(st.integers(7, 11)), lum_frac_bits=draw(st.integers(0, 8)),
        lum_round=draw(ROUNDINGS), lum_overflow=draw(OVERFLOWS),
        color_norm=draw(st.sampled_from(["div255", "shift8"])), color_round=draw(ROUNDINGS))


@st.composite
def mmx_configs(draw):
    arch = draw(st.sampled_from(["mmx", "mmx-wide", "mmx16"]))
    base = rtl_model.preset(arch)
    lo, hi = rtl_model.architecture(arch).shift_range
    return base.replace(name="drawn", weight_shift=draw(st.one_of(st.none(), st.integers(lo, min(hi, 16)))),
                        lum_round=draw(st.sampled_from([Rounding.TRN, Rounding.RND])))


ANY_CONFIG = st.one_of(mmx_configs(), vlsi_configs(), texel_configs(), st.sampled_from(list(rtl_model.PRESETS.values())))

#: Lights at the corners the datapaths must get right, then anything in |l| <= 2.
CORNER_LIGHTS = [(0.0, 0.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0), (0.7071, -0.7071),
                 (2.0, 0.0), (-2.0, 2.0), (1.999, -1.999)]
LIGHTS = st.one_of(st.sampled_from(CORNER_LIGHTS),
                   st.tuples(st.floats(-2, 2, allow_nan=False), st.floats(-2, 2, allow_nan=False)))


#: Bytes with the edges weighted in: hypothesis shrinks towards 0, and 255 and the midpoints are where
#: datapaths saturate or round, so they are drawn often rather than hoped for.
BYTES = st.one_of(st.sampled_from([0, 255, 127, 128, 1, 254]), st.integers(0, 255))


@st.composite
def small_ptms(draw, kind=None, h=3, w=4):
    """A PTM whose every byte, bias and scale hypothesis draws (and shrinks) itself. The first
    texels are the corners: all coefficients 0, all 255, with white and black colour."""
    kind = kind or draw(st.sampled_from(["LRGB", "RGB"]))
    shape = (h, w, 6) if kind == "LRGB" else (h, w, 3, 6)
    coeffs = draw(hnp.arrays(np.uint8, shape, elements=BYTES))
    coeffs[0, 0] = 0
    if w > 1:
        coeffs[0, 1] = 255
    rgb = None
    if kind == "LRGB":
        rgb = draw(hnp.arrays(np.uint8, (h, w, 3), elements=BYTES))
        rgb[0, :2] = 255
        if w > 2:
            rgb[0, 2] = 0
    bias = np.array(draw(st.lists(BYTES, min_size=6, max_size=6)))
    scale = np.array(draw(st.lists(st.one_of(st.sampled_from([0.01, 1.0, 2.0, 3.99, 7.5]),
                                             st.floats(0.05, 4.0, allow_nan=False)),
                                   min_size=6, max_size=6)))
    return ptm.Ptm(coeffs, rgb, scale, bias)


#: Biases across the container's whole range, with the edges and the byte range weighted in.
HOSTILE_BIAS = st.one_of(st.integers(0, 255), st.sampled_from([-1, 256, -131071, 131071, 2**31 - 1, -(2**31 - 1)]),
                         st.integers(-(2**31 - 1), 2**31 - 1))
#: Scales from 1e-6 to 1e4 in magnitude, with 0, negatives and the double just below a half LSB.
HOSTILE_SCALE = st.one_of(st.sampled_from([0.0, 1e-6, -1e-6, 1e4, -1e4, 0.49999999999999994 / 2**14, 2.0, 0.5]),
                          st.floats(-1e4, 1e4, allow_nan=False),
                          st.builds(lambda m, e: m * 10.0**e, st.sampled_from([1.0, -1.0, 3.7, -0.61]),
                                    st.integers(-6, 4)))


@st.composite
def hostile_ptms(draw, kind=None, h=2, w=3):
    """Small PTMs whose arrays hypothesis draws itself (so failures shrink), with biases across the
    container's range and scales from 1e-6 to 1e4, zero and negative included."""
    from hypothesis.extra import numpy as hnp

    kind = kind or draw(st.sampled_from(["LRGB", "RGB"]))
    shape = (h, w, 6) if kind == "LRGB" else (h, w, 3, 6)
    coeffs = draw(hnp.arrays(np.uint8, shape, elements=st.one_of(st.sampled_from([0, 255]), st.integers(0, 255))))
    rgb = draw(hnp.arrays(np.uint8, (h, w, 3), elements=st.integers(0, 255))) if kind == "LRGB" else None
    # Half the PTMs keep every bias in a byte (what mmx16 and vlsi-texel accept), half roam the container's range.
    bias = np.array(draw(st.one_of(st.lists(st.integers(0, 255), min_size=6, max_size=6),
                                   st.lists(HOSTILE_BIAS, min_size=6, max_size=6))))
    scale = np.array(draw(st.lists(HOSTILE_SCALE, min_size=6, max_size=6)))
    return ptm.Ptm(coeffs, rgb, scale, bias)


def try_config(make):
    """A config or None where the drawn combination is refused (validation is tested elsewhere)."""
    try:
        return make()
    except ConfigError:
        return None


@st.composite
def gain_configs(draw):
    """Diffuse-gain stage configs (with their normals datapaths) across every field's range."""
    sb = draw(st.integers(4, 16))
    f = draw(st.integers(2, min(14, 63 - (2 * (9 + sb) + 1))))  # the normals datapath's own host limit
    ncfg = rtl_model.normals.NormalsConfig(name="drawn", scale_fmt=Format(sb, draw(st.integers(0, sb)), False),
                                           quot_frac=f, sqrt_table_bits=min(8, 2 * f))
    fg = draw(st.integers(1, 16))
    sf = ncfg.scale_fmt.frac_bits
    ft = draw(st.integers(max(0, sf - fg), 30))
    try:
        return rtl_model.gain.GainConfig(name="drawn", normals=ncfg, gain_frac=fg, term_frac=ft,
                                         term_round=draw(ROUNDINGS), out_bits=draw(st.integers(8, 40)),
                                         out_frac=draw(st.integers(0, 24)), out_round=draw(ROUNDINGS))
    except ConfigError:
        return rtl_model.gain.GainConfig()  # a drawn combination beyond the host's 60 bits: refused, tested there


@st.composite
def normals_configs(draw, channels=1):
    """Normals datapath configs of either form across every field's range."""
    sb = draw(st.integers(4, 14 if channels == 3 else 16))
    f = draw(st.integers(2, min(16, 63 - (2 * ((9 if channels == 1 else 11) + sb) + 1))))
    sqrt = draw(st.sampled_from(rtl_model.normals.SQRT_MODES))
    return rtl_model.normals.NormalsConfig(
        name="drawn", scale_fmt=Format(sb, draw(st.integers(0, sb)), False), quot_frac=f, div_round=draw(ROUNDINGS),
        sqrt=sqrt, sqrt_round=draw(st.sampled_from([Rounding.TRN, Rounding.RND])),
        sqrt_table_bits=draw(st.integers(1, min(2 * f, 16))), channels=channels)
