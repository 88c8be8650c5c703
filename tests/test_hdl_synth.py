"""Yosys's cost of a generated design: totals that are the sum of the stages and the registers, a cache
that returns the same figures, and the FPGA flow."""

from __future__ import annotations

import pytest

import hdl
import rtl_model

pytestmark = [pytest.mark.synth, pytest.mark.slow]


@pytest.fixture
def cache(synth_cache):
    return synth_cache


def test_generic_flow_splits_into_stages_and_is_cached(cache):
    design = hdl.generate(rtl_model.preset("mmx16"))
    r = hdl.synthesise(design)
    assert set(r["stages"]) == {p.stage for p in design.ports if p.role == "expected"}
    assert r["transistors"] == r["registers"]["transistors"] + sum(s["transistors"] for s in r["stages"].values())
    assert r["gate_equivalents"] == r["transistors"] / 4
    # Every stage register bit (and the valid chain) is a flip-flop of the top; delay lines and frame
    # registers add more.
    stage_bits = sum(p.bits for p in design.ports if p.role == "expected")
    assert r["registers"]["flip_flops"] >= stage_bits
    assert r["stages"]["terms"]["transistors"] > 10 * r["stages"]["lum8"]["transistors"]  # six PMULHW vs a clamp
    assert list(cache.rglob("*.json")), "the result was cached"
    again = hdl.synthesise(design)
    assert again == r


def test_a_narrower_datapath_costs_less(cache):
    wide = hdl.synthesise(hdl.generate(rtl_model.preset("vlsi")))
    narrow = hdl.synthesise(hdl.generate(rtl_model.preset("vlsi").replace(weight_bits=10, color_norm="shift8")))
    assert narrow["transistors"] < 0.8 * wide["transistors"]
    assert narrow["stages"]["products"]["transistors"] < wide["stages"]["products"]["transistors"]


def test_ice40_flow(cache):
    r = hdl.synthesise(hdl.generate(rtl_model.preset("mmx")), "ice40")
    assert r["luts"] > 0 and r["flip_flops"] > 0 and r["dsps"] > 0  # PMADDWD's products go to SB_MAC16


def test_background_synthesis_fills_the_cache_and_drops_what_it_has_not_started(tmp_path, monkeypatch):
    """What a report starts early (hdl.BackgroundSynthesis): its results are the cache's, `finish` stops
    taking designs (of three queued, at most the one running completes), and a failure is not raised (the
    caller's own synthesise call meets it again)."""
    import dataclasses
    import json

    monkeypatch.setenv("PTMSIM_CACHE", str(tmp_path))
    small = hdl.generate(rtl_model.preset("vlsi").replace(weight_bits=8, color_norm="shift8"))
    assert hdl.BackgroundSynthesis([(small, "generic")]).finish() == 1
    files = list((tmp_path / "synth").glob("*.json"))
    assert len(files) == 1
    assert hdl.synthesise(small) == json.loads(files[0].read_text())
    queued = [hdl.generate(rtl_model.preset("vlsi").replace(weight_bits=b)) for b in (9, 10, 11)]
    assert hdl.BackgroundSynthesis([(d, "generic") for d in queued]).finish() <= 1
    assert len(list((tmp_path / "synth").glob("*.json"))) <= 2
    broken = dataclasses.replace(small, sv="module broken(; endmodule\n")
    assert hdl.BackgroundSynthesis([(broken, "generic")]).finish() == 0
    with pytest.raises(Exception, match="yosys failed"):
        hdl.synthesise(broken)
