"""The normals datapath's C model (hdl/cmodel/stage_normals.c, written from docs/reflectance.md,
"Fixed point: the normals datapath") against the stage's golden sets: every preset, config variants
(every rounding mode of div_round, both sqrt_round modes, table sizes, quotient and scale widths, both
channel counts), and mutants of the C source that the check must catch."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

import golden
from hdl._cmodel_normals import c_params
from hdl._cmodel_stage import StageCModel, stage_c_source, stage_io
from rtl_model import ConfigError, Format, Rounding
from rtl_model.stage import stage_of

PRESETS = ("normals", "normals-table", "normals-rgb")
COUNT = 300


def preset(name):
    return stage_of(name).preset(name)


def make_set(cfg, directory, seed=1, count=COUNT):
    """The golden set of ``cfg`` in ``directory``: its manifest."""
    return golden.generate_stage_set("normals", cfg, directory, seed=seed, count=count, force=True)


@pytest.fixture(scope="module")
def build_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("normals_cmodel")


@pytest.fixture(scope="module")
def model(build_dir):
    return StageCModel("normals", build_dir)


@pytest.fixture(scope="module")
def preset_sets(tmp_path_factory):
    root = tmp_path_factory.mktemp("normals_sets")
    return {name: (root / name, make_set(preset(name), root / name)) for name in PRESETS}


@pytest.mark.parametrize("name", PRESETS)
def test_preset_sets(model, preset_sets, name):
    directory, manifest = preset_sets[name]
    n = manifest["vectors"]
    print(f"{name}: {n} vectors")
    assert n > 0
    _, outputs, _ = stage_io(directory)
    assert ("sum_0" in outputs) == (name == "normals-rgb")
    assert model.check_set(directory) == {}


def _variants():
    v = []
    for r in Rounding:  # every division rounding, on every preset's shape
        v += [("normals", dict(div_round=r)), ("normals-table", dict(div_round=r)), ("normals-rgb", dict(div_round=r))]
    v += [
        ("normals", dict(sqrt_round=Rounding.TRN)),
        ("normals-rgb", dict(sqrt_round=Rounding.TRN, div_round=Rounding.TRN_ZERO)),
        ("normals", dict(quot_frac=1)),
        ("normals", dict(quot_frac=6, div_round=Rounding.RND_CONV)),
        ("normals", dict(quot_frac=20, scale_fmt=Format.u(4, 8))),  # 2 cb + 1 + F = 63 exactly
        ("normals", dict(quot_frac=4, scale_fmt=Format.u(8, 12))),  # the widest scale registers
        ("normals", dict(scale_fmt=Format.u(2, 6), div_round=Rounding.RND_ZERO)),
        ("normals-table", dict(sqrt_table_bits=1)),
        ("normals-table", dict(sqrt_table_bits=20)),  # k = 2F: every t has its own entry
        ("normals-table", dict(sqrt_table_bits=13, div_round=Rounding.RND_INF)),
        ("normals-table", dict(quot_frac=3, sqrt_table_bits=6)),
        ("normals-table", dict(quot_frac=12, sqrt_table_bits=11, div_round=Rounding.TRN)),
        ("normals-rgb", dict(sqrt="table", sqrt_table_bits=10)),
        ("normals-rgb", dict(quot_frac=8, scale_fmt=Format.u(4, 12), div_round=Rounding.RND_MIN_INF)),
        ("normals-rgb", dict(quot_frac=4, scale_fmt=Format.u(8, 10))),
    ]
    return v


def test_variants(model, tmp_path):
    variants = _variants()
    ran, refused, bad = 0, [], {}
    for k, (base, change) in enumerate(variants):
        try:
            cfg = preset(base).replace(**change)
            manifest = make_set(cfg, tmp_path / f"v{k}", seed=10 + k)
        except ConfigError as e:
            refused.append(f"{base} {change}: {e}")
            continue
        assert manifest["vectors"] > 0
        ran += 1
        got = model.check_set(tmp_path / f"v{k}")
        if got:
            bad[f"{base} {change}"] = got
    print(f"{ran} of {len(variants)} variants ran; refused: {refused}")
    assert bad == {}
    assert ran >= len(variants) - 2, refused


@pytest.mark.parametrize("name, fragment, mutant", [
    # RND's tie goes down instead of up (RND_MIN_INF): only the set's exact division ties can tell
    ("normals", "case 2: up = (r >= other); break;", "case 2: up = (r > other); break;"),
    # the table's entries floored instead of the nearest root
    ("normals-table", "z = nearest_root(index * step);", "z = isqrt(index * step);"),
    # the RGB datapath's sum reads one channel twice and another not at all (equal-channel corners cannot tell)
    ("normals-rgb", "sum[i] = in[3 * i] + in[3 * i + 1] + in[3 * i + 2];", "sum[i] = in[3 * i + 1] + in[3 * i + 2] + in[3 * i + 2];"),
    # the normal-map byte's rounding offset dropped (a floor instead of half up)
    ("normals", "floor_div(255 * (x + one) + one, 2 * one)", "floor_div(255 * (x + one), 2 * one)"),
])
def test_mutant_caught(build_dir, preset_sets, name, fragment, mutant):
    text = stage_c_source("normals").read_text()
    assert text.count(fragment) == 1
    m = StageCModel("normals", build_dir, source=text.replace(fragment, mutant))
    got = m.check_set(preset_sets[name][0])
    print(f"{name} mutant: {got}")
    assert got


def test_refused_params(model):
    """The C model returns -1 for params outside the config's ranges."""
    p64 = ctypes.POINTER(ctypes.c_int64)
    good = c_params(preset("normals"))
    x = np.zeros(32, np.int64)
    out = np.zeros(64, np.int64)

    def call(params):
        a = np.ascontiguousarray(params, np.int64)
        return model.fn(a.ctypes.data_as(p64), x.ctypes.data_as(p64), None, out.ctypes.data_as(p64))

    assert call(good) == 22
    assert call(c_params(preset("normals-rgb"))) == 27
    for k, value in [(7, 2), (2, 0), (2, 21), (3, 7), (5, 1), (2, 13)]:  # channels, F, div_round, sqrt_round, 2cb+1+F
        bad = list(good)
        bad[k] = value
        assert call(bad) == -1, (k, value)
    table = c_params(preset("normals-table"))
    for k_bits in (0, 21):
        bad = list(table)
        bad[6] = k_bits
        assert call(bad) == -1
