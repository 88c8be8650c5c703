"""The report builder on a PTM input (no capture) with the model fallback, and its sweep list."""

from __future__ import annotations

import json

import numpy as np
import pytest

import reports
import rtl_model
from tests.helpers import random_ptm


def test_sweep_configs_are_valid_and_distinct():
    configs = reports.sweep_configs(quick=False)
    hashes = [c.config_hash() for c in configs]
    assert len(hashes) == len(set(hashes)) > 30
    assert {c.arch for c in configs} == set(rtl_model.ARCHITECTURES)  # every architecture is swept
    assert all(rtl_model.datapath_bits(c) > 0 for c in configs)


@pytest.mark.slow
def test_report_on_a_ptm_without_opencl(tmp_path, monkeypatch):
    """Where no OpenCL device exists, sweeps fall back to rtl_model and the report still builds."""
    import kernels

    def no_device(*args, **kwargs):
        raise kernels.KernelError("no OpenCL platform found (test)")

    monkeypatch.setattr(kernels, "Session", no_device)
    monkeypatch.setattr(kernels, "get_context", no_device)
    p = random_ptm(np.random.default_rng(0), 12, 16).replace(bias=np.array([160, 160, 160, 127, 127, 0]),
                                                              scale=np.full(6, 2.0))
    monkeypatch.setattr(reports._report, "sweep_configs", lambda quick: [rtl_model.preset("vlsi"),
                                                                          rtl_model.preset("mmx")])
    res = reports.build_report([reports.ReportInput("random", p)], tmp_path / "r", quick=True, bench_sizes=[16])
    assert res["study_engine"].startswith("rtl_model")
    saved = json.loads((tmp_path / "r" / "results.json").read_text())
    assert saved["sweep"][0]["inputs"]["random"]["all"]["count"] > 0
    assert not any(f["engine"].startswith("opencl") for f in saved["throughput"]["figures"])
    assert "float32 kernel (vs canonical)" not in saved["inputs"][0]["budget"]
    fw = saved["float_wires"]
    assert fw["bound_exceeded"] == 0 and all(r["inputs"]["random"]["engine"] == "model" for r in fw["rows"])
    index = (tmp_path / "r" / "index.md").read_text()
    assert "rtl_model (no OpenCL device)" in index and "## Precision sweep" in index


@pytest.mark.slow
@pytest.mark.synth
def test_report_with_synthesised_area(tmp_path, monkeypatch, synth_cache):
    """Every swept config synthesised: areas in results.json, the Pareto plot on area, the cheapest by area."""
    p = random_ptm(np.random.default_rng(0), 12, 16).replace(bias=np.array([160, 160, 160, 127, 127, 0]),
                                                              scale=np.full(6, 2.0))
    configs = [rtl_model.preset("vlsi"), rtl_model.preset("vlsi").replace(name="shift8", color_norm="shift8"),
               rtl_model.preset("mmx")]
    monkeypatch.setattr(reports._report, "sweep_configs", lambda quick: configs)
    res = reports.build_report([reports.ReportInput("random", p)], tmp_path / "r", quick=True, bench_sizes=[16],
                               area=True)
    areas = {row["name"]: row["area"]["gate_equivalents"] for row in res["sweep"]}
    assert areas["shift8"] < areas["vlsi"]  # an exact /255 costs more than >> 8
    best = res["cheapest"].get("hemisphere by area")
    if best is not None:
        assert best["area"]["gate_equivalents"] == min(a for n, a in areas.items() if n in ("vlsi", "shift8"))
    index = (tmp_path / "r" / "index.md").read_text()
    assert "area (GE)" in index and res["synthesis"]["configs"] == 3
    assert set(res["synthesis"]["presets"]) == set(rtl_model.PRESETS)
    assert all(p["ice40"]["luts"] > 0 for p in res["synthesis"]["presets"].values())


def test_a_host_engine_predicted_slow_at_a_larger_size_is_timed_on_one_frame_there(monkeypatch):
    """The report's 4096^2 numpy frames (1-6 s each) are timed once (marked single_frame): the prediction from
    the last size (frame time scaled by texels) passes one_frame_above; at the first size the same engine is
    fast and gets its rounds; without one_frame_above every engine gets its rounds."""
    import time

    from reports import _bench

    def engines_for(p, opencl, storage):  # 0.15 ms per texel: 10 ms at 8^2, 150 ms at 32^2
        return [_bench.Engine("grows", 9, lambda i: time.sleep(1.5e-4 * p.width * p.height))], {}

    monkeypatch.setattr(_bench, "engines_for", engines_for)
    small, large = _bench.run_bench([8, 32], 0.07, opencl=False, one_frame_above=0.05)["figures"]
    assert not small.single_frame and small.repeats > 1
    assert large.single_frame and large.repeats == 1 and len(large.round_seconds) == 1
    assert large.as_dict()["single_frame"] is True
    plain = _bench.run_bench([8, 32], 0.07, opencl=False)["figures"]
    assert not any(f.single_frame for f in plain)


def test_an_engine_whose_first_frame_is_slow_is_timed_once_at_the_first_size(monkeypatch):
    """At the first size nothing was measured before: a host engine whose first frame took longer than
    FIRST_FRAME_FACTOR x one_frame_above (the palettiser's 3.5 s at 256^2) is timed on that frame; a frame
    between one and two times the limit (cold page faults could put it there) and a fast one get their rounds."""
    import time

    from reports import _bench

    def engines_for(p, opencl, storage):
        return [_bench.Engine("slow", 9, lambda i: time.sleep(0.12)),
                _bench.Engine("near", 9, lambda i: time.sleep(0.07)),
                _bench.Engine("fast", 9, lambda i: None)], {}

    monkeypatch.setattr(_bench, "engines_for", engines_for)
    figures = {f.engine: f for f in _bench.run_bench([8], 0.07, opencl=False, one_frame_above=0.05)["figures"]}
    assert figures["slow"].single_frame and figures["slow"].repeats == 1 and figures["slow"].seconds_per_frame >= 0.12
    assert not figures["near"].single_frame and figures["near"].repeats == _bench.SLOW_ROUNDS
    assert not figures["fast"].single_frame and len(figures["fast"].round_seconds) == _bench.ROUNDS


def test_a_quick_look_times_a_slow_engine_with_a_probe_once(monkeypatch):
    """slow_rounds=1 (the quick report): a slow engine measured against a probe gets one round, its fraction
    from the probe's round beside it; in the full benchmark it keeps every round."""
    import time

    from reports import _bench

    def engines_for(p, opencl, storage):  # a device engine: it has a sync, as every kernel does
        return [_bench.Engine("probe", 9, lambda i: time.sleep(0.001), sync=lambda: None),
                _bench.Engine("slow kernel", 9, lambda i: time.sleep(0.03), "probe", lambda: None)], {}

    monkeypatch.setattr(_bench, "engines_for", engines_for)
    for slow_rounds, rounds in ((1, 1), (_bench.SLOW_ROUNDS, _bench.ROUNDS)):
        figures = {f.engine: f for f in _bench.run_bench([8], 0.07, opencl=False, slow_rounds=slow_rounds)["figures"]}
        slow = figures["slow kernel"]
        assert len(slow.round_seconds) == len(slow.round_fractions) == rounds
        assert len(figures["probe"].round_seconds) == _bench.ROUNDS and 0 < slow.roofline_fraction < 0.5
