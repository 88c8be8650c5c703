"""The palette lookup datapaths (rtl_model.lookup): bit for bit the base datapath on the expanded PTM,
against the stage model, the scalar oracle and hypothesis; events counted per entry and per texel."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ptm
import rtl_model
from rtl_model import ConfigError
from rtl_model import lookup as L
from tests.helpers import examples, random_ptm

LIGHTS = [(0.0, 0.0), (0.3, 0.2), (0.9, -0.4), (-0.6, 0.75), (1.7, 0.0), (-2.5, 1.5)]


@pytest.fixture(scope="module")
def palettised(fitted):
    return {False: ptm.palettise(fitted["LRGB"], 64), True: ptm.palettise(fitted["LRGB"], 64, colour_in_table=True)}


def _lum_event_texels(cfg, q, light) -> int:
    """The base's luminance events (per texel) on the expanded PTM."""
    ev = rtl_model.run(q, light, cfg.base)
    names = L.entry_wire_names(cfg, False)
    return sum(v for k, v in ev.events.items() if k in names)


@pytest.mark.parametrize("name", list(L.LOOKUP_PRESETS))
@pytest.mark.parametrize("in_table", [False, True])
def test_lookup_is_the_base_datapath_on_the_expanded_ptm(palettised, name, in_table):
    cfg = L.LOOKUP_PRESETS[name]
    q = palettised[in_table]
    arch = rtl_model.architecture(cfg.base)
    seen_events = False
    for light in LIGHTS:
        ref = rtl_model.run(q, light, cfg.base, trace=True)
        fast = L.run_lookup(q, light, cfg)
        slow = L.run_lookup(q, light, cfg, trace=True)
        assert np.array_equal(fast.out, ref.image) and np.array_equal(slow.out, ref.image)
        (fast_entry, fast_texel), (slow_entry, slow_texel) = (L.split_events(cfg, in_table, r.events) for r in (fast, slow))
        if not in_table:
            assert np.array_equal(slow.stages["lum_lookup"], ref.stages[arch.lum_stage])
            assert fast_texel == slow_texel
            # per texel, the colour stage counts exactly what the base counts there
            for k, v in slow_texel.items():
                assert v == ref.events.get(k, 0), k
        assert fast_entry == slow_entry
        # a luminance overflow in some texel is one in its entry, and the other way round for used entries
        lum_events = sum(v for k, v in fast_entry.items() if k != "weights" and k in L.entry_wire_names(cfg, False))
        used = np.unique(q.palette.index)
        assert (lum_events > 0) >= (_lum_event_texels(cfg, q, light) > 0)
        if len(used) == q.palette.entries:
            assert (lum_events > 0) == (_lum_event_texels(cfg, q, light) > 0)
        seen_events |= any(v for k, v in fast_entry.items() if k != "weights") or any(fast_texel.values())
    assert seen_events  # the lights include ones that saturate L (mmx-wide: clamp a negative L)


@pytest.mark.parametrize("name", list(L.LOOKUP_PRESETS))
@pytest.mark.parametrize("forms", ["palettised", "rgb_palettised"])  # an LRGB PTM's palettes, an RGB PTM's
def test_sampled_texels_equal_the_scalar_oracle(request, forms, name):
    cfg = L.LOOKUP_PRESETS[name]
    rng = np.random.default_rng(7)
    for in_table, q in request.getfixturevalue(forms).items():
        for light in ((0.3, 0.2), (1.7, 0.0)):
            img = L.run_lookup(q, light, cfg).out
            for y, x in zip(rng.integers(0, q.height, 12), rng.integers(0, q.width, 12)):
                o = L.oracle_texel(cfg, q, int(y), int(x), light)
                assert np.array_equal(o["index"], q.palette.index[y, x])  # an RGB LUT texel's: three
                assert list(img[y, x]) == list(o["out"]), (y, x)


@settings(max_examples=examples(40), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31), k=st.integers(1, 256), name=st.sampled_from(sorted(L.LOOKUP_PRESETS)),
       in_table=st.booleans(), rgb_ptm=st.booleans(), lu=st.floats(-3, 3), lv=st.floats(-3, 3))
def test_random_palettes_under_random_lights(seed, k, name, in_table, rgb_ptm, lu, lv):
    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(1, 9)), int(rng.integers(1, 9))
    base = random_ptm(rng, h, w)
    if rgb_ptm:  # an RGB PTM's palette: polynomials and an index per channel, or whole texels
        table = rng.integers(0, 256, (k, 3, 6) if in_table else (k, 6), dtype=np.uint8)
        index = rng.integers(0, k, (h, w) if in_table else (h, w, 3), dtype=np.uint8)
        pal = ptm.Palette(table=table, colour=None, index=index)
        q = ptm.Ptm(coeffs=pal.coeffs(), rgb=None, scale=base.scale, bias=base.bias, palette=pal)
    else:
        table = rng.integers(0, 256, (k, 6), dtype=np.uint8)
        colour = rng.integers(0, 256, (k, 3), dtype=np.uint8) if in_table else None
        index = rng.integers(0, k, (h, w), dtype=np.uint8)
        pal = ptm.Palette(table=table, colour=colour, index=index)
        q = ptm.Ptm(coeffs=pal.coeffs(), rgb=pal.rgb() if in_table else base.rgb, scale=base.scale, bias=base.bias,
                    palette=pal)
    cfg = L.LOOKUP_PRESETS[name]
    try:
        ref = rtl_model.run(q, (lu, lv), cfg.base)
    except ConfigError as e:
        with pytest.raises(ConfigError, match=str(e)[:30]):
            L.run_lookup(q, (lu, lv), cfg)
        return
    assert np.array_equal(L.run_lookup(q, (lu, lv), cfg).out, ref.image)
    assert np.array_equal(L.run_lookup(q, (lu, lv), cfg, trace=True).out, ref.image)


@pytest.fixture(scope="module")
def rgb_palettised(fitted):
    return {in_table: ptm.palettise(fitted["RGB"], 64, colour_in_table=in_table) for in_table in (False, True)}


def _polynomials_as_rgb_texels(q: ptm.Ptm) -> ptm.Ptm:
    """The table's polynomials as an RGB PTM one texel high: a C_LUT entry is a texel; an LUT polynomial
    fills all three channels of its texel (so the base counts each of its events three times)."""
    pal = q.palette
    table = pal.table if pal.colour_in_table else np.repeat(pal.table[:, None, :], 3, axis=1)
    return ptm.Ptm(coeffs=np.ascontiguousarray(table[None]), rgb=None, scale=q.scale, bias=q.bias)


@pytest.mark.parametrize("name", list(L.LOOKUP_PRESETS))
@pytest.mark.parametrize("in_table", [False, True])
def test_rgb_lookup_is_the_base_datapath_on_the_expanded_ptm(rgb_palettised, name, in_table):
    """An RGB PTM's palette: the image is the base's on the expanded PTM; every event is counted once per
    table polynomial, exactly what the base counts on the table's polynomials as texels."""
    cfg = L.LOOKUP_PRESETS[name]
    q = rgb_palettised[in_table]
    seen_events = False
    for light in LIGHTS:
        ref = rtl_model.run(q, light, cfg.base)
        fast, slow = L.run_lookup(q, light, cfg), L.run_lookup(q, light, cfg, trace=True)
        assert np.array_equal(fast.out, ref.image) and np.array_equal(slow.out, ref.image)
        assert np.array_equal(slow.stages["out"], ref.image) and np.array_equal(slow.stages["index"], q.palette.index)
        entry, texel = L.split_events(cfg, in_table, fast.events, rgb=True)
        assert texel == {}  # nothing is computed per texel
        per_poly = rtl_model.run(_polynomials_as_rgb_texels(q), light, cfg.base).events
        repeat = 1 if in_table else 3
        # no entry event the base does not count (the base's names; its out is the entries' entry_out)
        assert {("out" if k == "entry_out" else k) for k, v in entry.items() if v} <= set(per_poly)
        for k, v in per_poly.items():
            got = entry["entry_out" if k == "out" else k]
            assert v == (got if k == "weights" else repeat * got), (k, v, got)  # weights: once per frame
        seen_events |= any(v for k, v in entry.items() if k != "weights")
    assert seen_events


def test_rgb_wire_tables(rgb_palettised):
    for cfg in L.LOOKUP_PRESETS.values():
        for in_table in (False, True):
            wires = {w.stage: w for w in L.lookup_wires(cfg, in_table, rgb=True)}
            assert [s for s, w in wires.items() if w.when == "texel"] == ["index", "out"]
            assert wires["index"].lanes == (1 if in_table else 3) and wires["table"].lanes == (18 if in_table else 6)
            assert wires["entry_out"].rounding == rtl_model.architecture(cfg.base).rgb_out_wire(cfg.base).rounding
            ev = L.run_lookup(rgb_palettised[in_table], (0.3, 0.2), cfg, trace=True)
            for k, v in {**ev.registers["entries"], **ev.stages}.items():
                assert ev.registers["formats"][k].contains(np.asarray(v)), k
                if k in wires and wires[k].when == "entry":  # K entries, each the wire's lanes
                    assert np.asarray(v).size == rgb_palettised[in_table].palette.entries * wires[k].lanes, k


def test_settings_reach_the_base(palettised):
    cfg = L.LOOKUP.configure("vlsi-lut", ["lum_int_bits=8", "color_norm=shift8"])
    assert cfg.base.lum_int_bits == 8 and cfg.base.color_norm == "shift8" and cfg.name.startswith("vlsi-lut+")
    q = palettised[False]
    assert np.array_equal(L.run_lookup(q, (0.4, 0.1), cfg).out, rtl_model.evaluate(q, (0.4, 0.1), cfg.base))


def test_wire_tables(palettised):
    for cfg in L.LOOKUP_PRESETS.values():
        for in_table in (False, True):
            wires = L.lookup_wires(cfg, in_table)
            names = [w.stage for w in wires]
            assert len(names) == len(set(names)) and names[-1] == "out"
            texel = [w.stage for w in wires if w.when == "texel"]
            assert texel[0] == "index"
            if in_table:
                assert texel == ["index", "out"]
            # every traced wire fits its format
            ev = L.run_lookup(palettised[in_table], (0.3, 0.2), cfg, trace=True)
            for k, v in {**ev.registers["entries"], **ev.stages}.items():
                assert ev.registers["formats"][k].contains(np.asarray(v)), k


def test_refusals(rng, palettised):
    with pytest.raises(ConfigError, match="frame-light") as e:
        L.LookupConfig(rtl_model.preset("vlsi-texel"))
    assert e.value.field == "base"
    with pytest.raises(ConfigError, match="no palette"):
        L.run_lookup(random_ptm(rng), (0, 0), L.LOOKUP.preset("mmx-lut"))
    q = palettised[False]
    with pytest.raises(ConfigError, match="one \\(lu, lv\\)"):
        L.run_lookup(q, (np.zeros(q.coeffs.shape[:2]), np.zeros(q.coeffs.shape[:2])), L.LOOKUP.preset("mmx-lut"))
    with pytest.raises(ConfigError, match="unknown lookup datapath"):
        L.LOOKUP.preset("mmx")
