"""Synthesised area for a precision sweep: Yosys on what the area Pareto front needs, a calibrated
linear model for the rest.

Synthesising every swept config is most of a first report's run time (87 configs, about 5 s of
Yosys each). The report uses area in three places: the Pareto front of worst error against area,
the cheapest config by area that meets the accuracy bar, and a column of the sweep table. Only the
first two need exact figures, and only for configs that can be on the front or cheapest, so:

1. synthesise the configs that must be exact (the presets, every config meeting the accuracy bar)
   and a calibration spread of `CALIBRATION_PER_ARCH` per architecture, evenly over total bits;
2. per architecture, fit a ridge regression of gate equivalents on the config's wire widths (bits x
   lanes of every wire) and its texel wires' rounding modes (one indicator each), and measure its
   leave-one-out relative error on the synthesised points; the margin is the larger of
   `MARGIN_FLOOR` and `MARGIN_LOO_FACTOR` times the worst leave-one-out error;
3. a config not yet synthesised is a candidate when its estimate, lowered by the margin, is below the
   smallest synthesised area among configs with no larger worst error (it could be on the front);
   synthesise the most promising candidates, three per core at a time, refit, and repeat until none is left.

So the front and the cheapest are made of synthesised points whenever every estimate is within its
margin; every other row's area is an estimate, marked as one. Measured on the report's sweep (87
configs, Yosys 0.23; replayed by tests/test_reports_area_model.py): 31 synthesised, every other
estimate within 13.5% of its synthesised area, the front unchanged.
"""

from __future__ import annotations

import os
from typing import Callable

import numpy as np

import rtl_model

__all__ = ["MODEL_TEXT", "CALIBRATION_PER_ARCH", "MARGIN_FLOOR", "MARGIN_LOO_FACTOR", "AreaPlan", "calibration", "features",
           "plan_areas"]

CALIBRATION_PER_ARCH = 4
MARGIN_FLOOR = 0.15
MARGIN_LOO_FACTOR = 1.5
MODEL_TEXT = ("ridge regression per architecture of gate equivalents on every wire's bits x lanes and its "
              "texel wires' rounding modes, calibrated on the synthesised configs of that architecture")


def features(cfg: rtl_model.DatapathConfig) -> dict[str, float]:
    """What the model reads: every wire's bits x lanes, and an indicator per texel wire rounding mode."""
    f: dict[str, float] = {}
    for w in rtl_model.wire_table(cfg):
        f[f"{w.stage} bits"] = float(w.bits * w.lanes)
        if w.when == "texel":
            f[f"{w.stage} {w.rounding}"] = 1.0
    return f


class AreaPlan:
    """The outcome: ``areas[i]`` (gate equivalents) for every config, ``synthesised`` (indices),
    ``margin`` and ``loo`` per architecture estimated from (absent for an architecture synthesised whole)."""

    def __init__(self):
        self.areas: dict[int, float] = {}
        self.synthesised: set[int] = set()
        self.margin: dict[str, float] = {}
        self.loo: dict[str, float] = {}

    @property
    def estimated(self) -> set[int]:
        return set(self.areas) - self.synthesised


def _fit(x: np.ndarray, y: np.ndarray):
    from sklearn.linear_model import RidgeCV

    return RidgeCV(alphas=np.logspace(-3, 3, 13)).fit(x, y)


def _loo(x: np.ndarray, y: np.ndarray) -> float:
    """Worst relative leave-one-out error of the fit on (x, y)."""
    worst = 0.0
    for i in range(len(y)):
        keep = np.arange(len(y)) != i
        worst = max(worst, abs(float(_fit(x[keep], y[keep]).predict(x[i:i + 1])[0]) - y[i]) / y[i])
    return float(worst)


def _by_arch(configs: list) -> dict[str, list[int]]:
    by_arch: dict[str, list[int]] = {}
    for i, c in enumerate(configs):
        by_arch.setdefault(c.arch, []).append(i)
    return by_arch


def calibration(configs: list) -> list[int]:
    """The calibration spread: per architecture, `CALIBRATION_PER_ARCH` configs evenly over total bits
    (what `plan_areas` synthesises first beside ``must``; it needs no errors, so it can start early)."""
    first: set[int] = set()
    for idx in _by_arch(configs).values():
        spread = sorted(idx, key=lambda i: (rtl_model.datapath_bits(configs[i]), i))
        k = min(len(spread), CALIBRATION_PER_ARCH)
        first.update(spread[j] for j in np.linspace(0, len(spread) - 1, k).round().astype(int))
    return sorted(first)


def plan_areas(configs: list, errors: list, must: set[int], synthesise: Callable[[list[int]], list[float]],
               batch: int | None = None) -> AreaPlan:
    """Areas for ``configs``: ``errors[i]`` is config i's worst error (None: refused, on no front),
    ``must`` the indices synthesised whatever the model says, ``synthesise(indices)`` the gate
    equivalents of those configs (called first with the calibration list, then with a batch of
    candidates at a time, ``batch`` = three per core by default)."""
    # Three per core, not one: each batch ends when its slowest design does, with the other cores idle, and
    # a refit between batches. On the recorded sweep (tests/data/sweep_areas.json) a batch of 2 took 9 rounds
    # of candidates, a batch of 6 three, and both synthesised the same 31 configs.
    batch = batch or 3 * (os.cpu_count() or 1)
    plan = AreaPlan()
    by_arch = _by_arch(configs)
    todo = sorted(set(must) | set(calibration(configs)))
    feats = [features(c) for c in configs]
    while todo:  # the first list whole (the synthesiser spreads it over the cores), then a batch at a time
        for i, a in zip(todo, synthesise(todo)):
            plan.areas[i] = float(a)
            plan.synthesised.add(i)
        whole: list[int] = []
        for arch, idx in by_arch.items():
            done = [i for i in idx if i in plan.synthesised]
            rest = [i for i in idx if i not in plan.synthesised]
            if not rest:
                plan.margin.pop(arch, None)
                plan.loo.pop(arch, None)
                continue
            keys = sorted(set().union(*(feats[i] for i in idx)))
            x = np.array([[feats[i].get(k, 0.0) for k in keys] for i in idx])
            row = {i: n for n, i in enumerate(idx)}
            xd, yd = x[[row[i] for i in done]], np.array([plan.areas[i] for i in done])
            if len(done) < 3:  # too few to fit and validate (not after calibration): synthesise the rest
                whole.extend(rest)
                continue
            plan.loo[arch] = _loo(xd, yd)
            plan.margin[arch] = max(MARGIN_FLOOR, MARGIN_LOO_FACTOR * plan.loo[arch])
            for i, est in zip(rest, _fit(xd, yd).predict(x[[row[i] for i in rest]])):
                plan.areas[i] = max(float(est), 0.0)
        if whole:
            todo = whole
            continue
        candidates = []
        for i in plan.estimated:
            if errors[i] is None:
                continue
            beaten_by = [plan.areas[j] for j in plan.synthesised if errors[j] is not None and errors[j] <= errors[i]]
            low = plan.areas[i] * (1 - plan.margin[configs[i].arch])
            if not beaten_by or low < min(beaten_by):
                candidates.append((low / min(beaten_by) if beaten_by else 0.0, i))
        todo = [i for _, i in sorted(candidates)[:batch]]
    return plan
