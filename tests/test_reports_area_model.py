"""The report's synthesis plan (reports._area_model): synthesise what the Pareto front needs, estimate
the rest, and never put an estimate on the front while estimates stay within their margins."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings, strategies as st

import rtl_model
from reports import _area_model
from reports._report import sweep_configs

CONFIGS = sweep_configs(False)


def _true_areas(seed: int, noise: float) -> list[float]:
    """A made-up synthesiser: positive weights on the model's features, times up to +-noise."""
    rng = np.random.default_rng(seed)
    feats = [_area_model.features(c) for c in CONFIGS]
    keys = sorted(set().union(*feats))
    weight = dict(zip(keys, rng.uniform(5, 60, len(keys))))
    base = {a: rng.uniform(2000, 9000) for a in {c.arch for c in CONFIGS}}
    return [(base[c.arch] + sum(weight[k] * v for k, v in f.items())) * (1 + rng.uniform(-noise, noise))
            for c, f in zip(CONFIGS, feats)]


def _front(areas, errors) -> list[int]:
    pts = sorted((areas[i], errors[i], i) for i in range(len(areas)) if errors[i] is not None)
    front, best = [], None
    for a, e, i in pts:
        if best is None or e < best:
            front.append(i)
            best = e
    return front


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), noise=st.sampled_from([0.0, 0.03, 0.06]))
@example(seed=33554431, noise=0.06)  # one estimate 15.1% off against its 15% margin: the front held
def test_the_front_is_synthesised_and_the_same_as_synthesising_everything(seed, noise):
    """On made-up synthesisers the front is synthesised and is the full synthesis's. The margins are an
    empirical calibration, checked on the real recorded sweep below: on this generator, whose 6% noise per
    config alone can put two areas 12.8% apart, hypothesis found an estimate just outside its margin."""
    true = _true_areas(seed, noise)
    rng = np.random.default_rng(seed + 1)
    errors = [None if rng.random() < 0.05 else int(rng.integers(0, 40)) for _ in CONFIGS]
    must = {int(i) for i in rng.choice(len(CONFIGS), 3, replace=False)}
    calls = []

    def synthesise(indices):
        assert not set(indices) & {i for c in calls for i in c}, "a config synthesised twice"
        calls.append(list(indices))
        return [true[i] for i in indices]

    plan = _area_model.plan_areas(CONFIGS, errors, must, synthesise, batch=6)  # the default on 2 cores
    assert must <= plan.synthesised and set(plan.areas) == set(range(len(CONFIGS)))
    assert all(len(c) <= 6 for c in calls[1:])  # after the calibration list, a batch at a time
    assert all(plan.areas[i] == true[i] for i in plan.synthesised)
    front = _front(true, errors)
    assert set(front) <= plan.synthesised
    assert _front(plan.areas, errors) == front


@pytest.mark.parametrize("batch", [2, 6])  # 6: the default on 2 cores (three per core)
def test_on_the_recorded_sweep_it_synthesises_a_third_and_finds_the_same_front(batch):
    """A replay of a full report's sweep (tests/data/sweep_areas.json: every config's worst error and its
    Yosys area, all 87 synthesised): the plan asks for 30 and its front is the full synthesis's."""
    recorded = json.loads((Path(__file__).parent / "data" / "sweep_areas.json").read_text())["configs"]
    missing = [c.name for c in CONFIGS if c.name not in recorded]
    assert not missing, f"the sweep changed: re-record tests/data/sweep_areas.json from a full report ({missing})"
    true = [recorded[c.name]["gate_equivalents"] for c in CONFIGS]
    errors = [recorded[c.name]["hemisphere_max_abs"] for c in CONFIGS]
    presets = {rtl_model.preset(n).config_hash() for n in rtl_model.PRESETS}
    must = {i for i, c in enumerate(CONFIGS) if c.config_hash() in presets or (errors[i] is not None and errors[i] <= 1)}
    plan = _area_model.plan_areas(CONFIGS, errors, must, lambda idx: [true[i] for i in idx], batch=batch)
    assert len(plan.synthesised) <= 40, len(plan.synthesised)
    assert _front(plan.areas, errors) == _front(true, errors)
    for i in plan.estimated:
        assert abs(plan.areas[i] - true[i]) / true[i] <= plan.margin[CONFIGS[i].arch]


def test_an_architecture_of_few_configs_is_synthesised_whole():
    few = [c for c in CONFIGS if c.arch != "vlsi"]
    archs = {c.arch: sum(d.arch == c.arch for d in few) for c in few}
    plan = _area_model.plan_areas(few, [0] * len(few), set(), lambda idx: [1000.0 + i for i in idx])
    for i, c in enumerate(few):
        if archs[c.arch] <= _area_model.CALIBRATION_PER_ARCH:
            assert i in plan.synthesised


@pytest.mark.parametrize("cfg", [CONFIGS[0], rtl_model.preset("mmx")])
def test_features_read_the_wire_table(cfg):
    f = _area_model.features(cfg)
    for w in rtl_model.wire_table(cfg):
        assert f[f"{w.stage} bits"] == w.bits * w.lanes
