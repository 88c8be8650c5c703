"""The stages' thresholds (`Stage.thresholds`, the cocotb boards' coverage bins for a stage's design) mean what
their names say, checked on each stage's golden set against the set's own wires: a rounding tie's 0 is where
the dropped part is exactly half (by exact fractions), a saturation's value is the wire before its clamp."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

import golden
from rtl_model.stage import STAGES
from tests.helpers import stage_set_wires


@pytest.fixture(scope="module")
def sets(tmp_path_factory):
    out = {}
    for name, preset in (("mip", "mip"), ("specular", "specular"), ("specular", "specular-squaring"),
                         ("gain", "gain"), ("normals", "normals"), ("normals", "normals-rgb")):
        stage = STAGES[name]
        cfg = stage.preset(preset)
        d = tmp_path_factory.mktemp(preset.replace("-", "_"))
        golden.generate_stage_set(name, cfg, d, seed=8, count=400)
        out[preset] = (stage, cfg, stage_set_wires(stage, cfg, d))
    return out


def _hits(values, points) -> dict:
    v = np.asarray(values).reshape(-1)
    return {p: int(np.count_nonzero(v == p)) for p in points}


def test_the_mip_tie_is_a_mean_of_exactly_one_half(sets):
    stage, cfg, st = sets["mip"]
    (name, (values, points)), = stage.thresholds(cfg, st).items()
    assert "tie" in name and points == [-1, 0, 1]
    for s, v in zip(st["sum"], values):
        assert (Fraction(int(s), 4) % 1 == Fraction(1, 2)) == (v == 0)
    assert all(n > 0 for n in _hits(values, points).values())  # random blocks reach every quarter


@pytest.mark.parametrize("preset", ["specular", "specular-squaring"])
def test_the_specular_thresholds_are_its_wires_before_their_clamps(sets, preset):
    stage, cfg, st = sets[preset]
    th = stage.thresholds(cfg, st)
    d = cfg.dot_frac
    nd = th["ndoth clamp at 0"][0]
    assert np.array_equal(np.clip(nd, 0, 1 << d), st["ndoth"])  # the pre-clamp N.H is the wire's source
    assert np.array_equal(th["ndoth saturation at 1"][0], nd)
    drop = stage.formats(cfg)["dot"].frac_bits - d
    tie = th["ndoth rounding tie, LSBs from it"][0]
    for x, v in zip(st["dot"][:200], tie[:200]):
        assert (Fraction(int(x), 1 << drop) % 1 == Fraction(1, 2)) == (v == 0)
    q = th["out saturation at 255"][0]
    valid = st["in_valid"] == 1  # a texel with a normal: its bytes are the rounded mix, clamped at 255
    assert np.array_equal(np.minimum(q, 255)[valid], st["out"][valid]) and valid.any() and (~valid).any()


def test_the_gain_saturation_values_are_the_words_before_out_clamps_them(sets):
    stage, cfg, st = sets["gain"]
    th = stage.thresholds(cfg, st)
    fmt = stage.formats(cfg)
    o = fmt["out"]
    k = st["out"].shape[0]
    words = np.concatenate([th["out saturation from curv"][0], th["out saturation from lin3"][0][:, None],
                            th["out saturation from lin4"][0][:, None], th["out saturation from const5"][0][:, None]],
                           axis=1)
    assert words.shape == st["out"].shape == (k, 6)
    clamped = np.clip(words, o.min_raw, o.max_raw)
    gained = st["in_valid"] == 1  # a texel with a normal takes the gained words; one without its coefficients
    assert np.array_equal(clamped[gained], st["out"][gained]) and gained.any() and (~gained).any()
    for term, rounded in (("p3", "p3r"), ("p4", "p4r"), ("q", "qr")):
        values, points = th[f"{rounded} rounding tie, LSBs from it"]
        drop = fmt[term].frac_bits - fmt[rounded].frac_bits
        for x, v in zip(st[term][:200], values[:200]):
            assert (Fraction(int(x), 1 << drop) % 1 == Fraction(1, 2)) == (v == 0)


@pytest.mark.parametrize("preset", ["normals", "normals-rgb"])
def test_the_normals_quotient_thresholds_are_the_dividers_own(sets, preset):
    stage, cfg, st = sets[preset]
    th = stage.thresholds(cfg, st)
    f = cfg.quot_frac
    concave = st["concave"].astype(bool)
    raw = th["quot saturation"][0]
    assert raw.shape == (int(concave.sum()), 2)
    qmax, qmin = (1 << (f + 1)) - 1, -(1 << (f + 1))
    assert np.array_equal(np.clip(raw, qmin, qmax), st["quot"][concave])  # the wire is the clamped quotient
    tie = th["quot rounding tie, half-LSBs from it"][0]
    num, det = st["num"][concave], st["det"][concave]
    for i in range(min(100, len(det))):
        for lane in range(2):
            exact = Fraction(int(num[i, lane]) << f, int(det[i]))
            assert (exact % 1 == Fraction(1, 2)) == (tie[i, lane] == 0)
            assert abs(Fraction(int(tie[i, lane]), 2 * int(det[i])) - (exact % 1 - Fraction(1, 2))) == 0
    assert np.array_equal(th["r2 at 1 (the unit disk's edge)"][0], st["r2"][concave])
