"""DatapathConfig: presets, validation, --set, and that the wire table matches the traced stages."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import rtl_model
from rtl_model import ConfigError, Format, Rounding
from tests.helpers import random_ptm


def test_presets_and_names():
    assert set(rtl_model.PRESETS) == {"mmx", "mmx-wide", "mmx16", "vlsi", "vlsi-texel"}
    assert set(rtl_model.PRESETS) == set(rtl_model.ARCHITECTURES)  # one preset per architecture module
    for name, text in rtl_model.preset_names():
        assert rtl_model.preset(name).name == name and text
    with pytest.raises(ConfigError, match="mmx, mmx-wide, mmx16, vlsi, vlsi-texel"):
        rtl_model.preset("sse")


def test_sweep_is_dataclasses_replace():
    base = rtl_model.preset("vlsi")
    cfg = dataclasses.replace(base, acc_bits=30, lum_round=Rounding.RND_CONV)
    acc = [next(w for w in rtl_model.wire_table(c) if w.stage == "acc").bits for c in (cfg, base)]
    assert acc == [30, 28]  # the default: 24-bit products + 4
    assert cfg.config_hash() != base.config_hash()
    assert dataclasses.replace(base, name="x").config_hash() == base.config_hash()


@pytest.mark.parametrize("preset, settings, text", [
    ("vlsi", ["acc_bits=20"], "acc_bits 20 must be at least the product width"),
    ("vlsi", ["product_bits=8"], "outside 9..24"),
    ("vlsi", ["weight_shift=41"], "weight_shift 41"),
    ("vlsi", ["lum_round=NEAREST"], "unknown rounding"),
    ("vlsi", ["lum_frac_bits=x"], "not an integer"),
    ("vlsi", ["bogus=1"], "no such field"),
    ("vlsi", ["acc_bits"], "field=value"),
    ("mmx", ["acc_bits=24"], "cannot be changed in the mmx datapath"),
    ("mmx", ["weight_shift=31"], "below its lane width"),
    ("mmx-wide", ["lum_int_bits=9"], "cannot be changed in the mmx-wide datapath"),
    ("mmx16", ["weight_shift=8"], "9..24"),
    ("mmx", ["lum_round=RND_CONV"], "floors"),
    ("vlsi-texel", ["light_fmt=s1.14"], r"cover \+-1"),
    ("vlsi-texel", ["coef_fmt=u13.6"], "signed"),
    ("vlsi-texel", ["coef_fmt=s40.0", "term_fmt=s4.20"], "exceeds 60 bits"),
    ("vlsi-texel", ["term_fmt=s6.-2"], "needs 0 or more fraction bits"),  # its RTL's 1.0 is 1 << frac
])
def test_invalid_settings_are_refused_with_the_value(preset, settings, text):
    with pytest.raises(ConfigError, match=text):
        rtl_model.apply_settings(rtl_model.preset(preset), settings)


def test_set_parses_every_field_type():
    cfg = rtl_model.apply_settings(rtl_model.preset("vlsi-texel"),
                                   ["term_fmt=s4.10", "coef_round=rnd_conv", "acc_overflow=wrap", "lum_int_bits=8"])
    assert cfg.term_fmt == Format.s(4, 10) and cfg.coef_round is Rounding.RND_CONV
    assert cfg.acc_overflow.name == "WRAP" and cfg.lum_int_bits == 8
    assert rtl_model.apply_settings(rtl_model.preset("mmx"), ["weight_shift=frame"]).weight_shift is None


@pytest.mark.parametrize("name", list(rtl_model.PRESETS))
@pytest.mark.parametrize("kind", ["LRGB", "RGB"])
def test_wire_table_names_and_widths_match_the_trace(name, kind):
    """Every traced stage is a documented wire, every wire is traced, and every value fits its wire."""
    cfg = rtl_model.preset(name)
    p = random_ptm(np.random.default_rng(3), 6, 7, kind).replace(bias=np.array([0, 255, 128, 127, 3, 0]),
                                                                 scale=np.array([2.0, 2, 1.5, 3, 0.25, 2]))
    _, ev = rtl_model.evaluate(p, (0.4, -0.9), cfg, trace=True)
    wires = {w.stage: w for w in rtl_model.wire_table(cfg)}
    frame = {w.stage for w in wires.values() if w.when == "frame"}
    traced = set(ev.stages) | (frame if ev.frame else set())
    expected = set(wires) - ({w.stage for w in wires.values() if w.lrgb_only} if kind == "RGB" else set())
    assert traced == expected
    for stage, value in ev.stages.items():
        fmt = ev.formats[stage]
        w = wires[stage]
        assert (fmt.bits, fmt.signed) == (w.bits, w.signed), stage
        assert fmt.contains(value), (stage, value.min(), value.max(), fmt)
    if ev.frame:
        for stage in frame:  # every frame register fits its wire at this frame's shift
            values = np.atleast_1d(ev.frame.register(stage))
            assert wires[stage].format(ev.frame.shift).contains(values), stage
