"""jpview's normals, diffuse gain, specular enhancement and normal map (ptm._jpview): hand-derived
texels and properties from the source's formulas (docs/reflectance.md, "jpview's operations"), and the
independent scalar reading of the Java source (tests/oracle/jpview.py) on drawn and fitted PTMs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ptm
from tests.helpers import examples, random_ptm
from tests.oracle import jpview as oracle

F32 = np.float32


def _one(raw, bias, scale=1.0, rgb=(200, 100, 50)):
    return ptm.Ptm(np.array(raw, np.uint8).reshape(1, 1, 6), np.array(rgb, np.uint8).reshape(1, 1, 3),
                   np.full(6, scale), np.array(bias))


def _f32(x: float) -> float:
    return float(F32(x))


def test_an_interior_maximum_on_the_axis_by_hand():
    # a = (-64, -64, 0, 32, 0, 200): a/256 = -0.25, -0.25, 0, 0.125, 0; |a2| < 1e-5, so the axis formula:
    # n0 = (-1.0 x 0.125) / (2 x -0.25) = 0.25, n1 = (-1.0 x 0) / -0.5 = -0 / -0.5 = +0; concave, length2d
    # 0.0625: interior.
    # n2 = (float) sqrt(1 - 0.0625), then the vector normalised in double and stored as floats.
    p = _one([0, 0, 0, 32, 0, 200], [64, 64, 0, 0, 0, 0])
    assert ptm.jpview_coefficients(p)[0, 0].tolist() == [-64, -64, 0, 32, 0, 200]
    n2 = _f32(math.sqrt(0.9375))
    length = math.sqrt(0.0625 + n2 * n2)
    want = [_f32(0.25 / length), 0.0, _f32(n2 / length)]
    got = ptm.jpview_normals(p)[0][0, 0]
    assert got.tolist() == want and math.copysign(1, got[1]) == 1
    # toPixel: Math.round(((x + 1f) / 2f) * 255f), each step a float
    assert ptm.jpview_normal_map(got).tolist() == [math.floor(_f32(_f32(_f32(x + 1) / 2) * 255) + 0.5) for x in want]


def test_length2d_is_n0_n0_plus_n1_n0_as_jpview_writes_it():
    """A concave polynomial whose stationary point (n0, n1) lies outside the unit disk, with
    n0^2 + n1 n0 < 1: jpview keeps the point (its length test is not the radius), so the normal is the
    point's direction made horizontal (z = 0), not the rim maximum every other method finds."""
    p = _one([0, 0, 16, 83, 0, 200], [64, 64, 0, 0, 162, 0])  # a = -64, -64, 16, 83, -162, 200
    a0, a1, a2, a3, a4 = (-64 / 256, -64 / 256, 16 / 256, 83 / 256, -162 / 256)
    n0 = (2.0 * a1 * a3 - a2 * a4) / (a2 * a2 - 4.0 * a1 * a0)
    n1 = (-2.0 * a0 * n0 - a3) / a2
    assert n0 * n0 + n1 * n1 > 1 and n0 * n0 + n1 * n0 < 1 - 1e-5 and 4 * a0 * a1 - a2 * a2 > 1e-5
    length = math.sqrt(n0 * n0 + n1 * n1)  # disc < 0: n2 = 0
    normals, path = ptm.jpview_normals(p)
    assert normals[0, 0].tolist() == [_f32(n0 / length), _f32(n1 / length), 0.0]
    assert ptm.JPVIEW_NORMAL_PATHS[path[0, 0]].startswith("interior outside the disk")
    rim = ptm.normals(p).normals[0, 0]  # the seed's method takes the rim maximum instead
    assert np.degrees(np.arccos(np.clip(np.dot(rim, [n0 / length, n1 / length, 0]), -1, 1))) > 1


def test_flat_and_the_normal_map_by_hand():
    p = _one([10, 20, 30, 40, 50, 60], [10, 20, 30, 40, 50, 0])  # a0..a4 = 0
    normals, path = ptm.jpview_normals(p)
    assert normals[0, 0].tolist() == [0.0, 0.0, 1.0] and ptm.JPVIEW_NORMAL_PATHS[path[0, 0]] == "flat"
    # ((0 + 1) / 2) 255 = 127.5: Math.round takes the tie up (RTIViewer's truncation gives 127)
    assert ptm.jpview_normal_map(np.array([0.0, 0.0, 1.0], np.float32)).tolist() == [128, 128, 255]
    assert ptm.jpview_normal_map(np.array([-1.0, 1.0, np.nan], np.float32)).tolist() == [0, 255, 0]


def test_a_gain_of_one_is_the_default_view_and_rgb_swaps_green_and_blue(rng):
    """g = 1: a0'..a2' = (int)(1 a) = a, and every (1 - g) term is 0, so the coefficients are unchanged and
    the image is the default view's; for an RGB PTM with its channels' levels in R, B, G order."""
    for kind in ("LRGB", "RGB"):
        p = random_ptm(rng, 7, 9, kind)
        for light in ((0.3, -0.2), (0.9, 0.6)):
            view = ptm.relight(p, light, "jpview").image
            gained = ptm.jpview_diffuse_gain(p, *light, 1.0)
            assert np.array_equal(gained, view if kind == "LRGB" else view[..., [0, 2, 1]]), (kind, light)


def test_specular_extremes_by_hand(rng):
    p = random_ptm(rng, 6, 8)
    light = (0.2, 0.4)
    level = ptm.relight(p, light, "jpview").luminance.astype(np.int64)
    c = p.rgb.astype(np.int64)
    # kd = ks = 0: Math.round(0 + 0) = 0
    assert not ptm.jpview_specular(p, *light, 0.0, 0.0, 75).any()
    # kd 1 (KD = 256), ks 0: ((c L 256) >> 8) = c L, (c L 255) >> 8, then (x 256) >> 8 >> 8
    want = np.clip((((c * level[..., None]) * 255) >> 8) >> 8, 0, 255)
    assert np.array_equal(ptm.jpview_specular(p, *light, 1.0, 0.0, 75), want)
    # kd 0, ks 1, exponent 0: k = 1 everywhere, each channel round(255 L), then >> 8: white, times L
    white = np.clip((np.floor(F32(255) * level.astype(F32) + 0.5).astype(np.int64) * 256 >> 8) >> 8, 0, 255)
    got = ptm.jpview_specular(p, *light, 0.0, 1.0, 0)
    assert np.array_equal(got, np.repeat(white[..., None], 3, axis=2))
    # RGB: kd 0, ks 0.5 (times 3: 1.5), exponent 0: each channel round(1.5 L_c), (x 256) >> 8, clamped
    q = random_ptm(rng, 6, 8, "RGB")
    lc = ptm.relight(q, light, "jpview").luminance
    want = np.clip(np.floor(F32(1.5) * lc.astype(F32) + F32(0.5)), 0, 255)
    assert np.array_equal(ptm.jpview_specular(q, *light, 0.0, 0.5, 0), want)


def test_the_sliders_are_refused_off_their_steps(rng):
    p = random_ptm(rng, 3, 3)
    for bad, field in ((0.3, "diffuse_gain"), (13.0, "diffuse_gain"), (0.5, "diffuse_gain"), (2.3, "diffuse_gain")):
        with pytest.raises(ptm.PtmError) as e:
            ptm.jpview_diffuse_gain(p, 0, 0, bad)
        assert e.value.field == field
    ptm.jpview_diffuse_gain(random_ptm(rng, 3, 3, "RGB"), 0, 0, 0.5)  # an RGB PTM's gain is not clamped to 1
    for kd, ks, n in ((0.405, 0.7, 20), (0.4, 1.2, 20), (0.4, 0.7, 101), (0.4, 0.7, 7.5), (0.4, 0.7, float("nan"))):
        with pytest.raises(ptm.PtmError) as e:
            ptm.jpview_specular(p, 0, 0, kd, ks, n)
        assert e.value.field == "specular"


# -- against the independent reading (tests/oracle/jpview.py) ---------------------------------------------------

_LIGHTS = st.tuples(st.floats(-3, 3, width=32), st.floats(-3, 3, width=32))
_SCALES = st.one_of(st.sampled_from([0.7, 1.3, 2.0, 0.954352, 1.358224, 1e-3, 40.0]), st.floats(1e-4, 50))


def _drawn(seed: int, kind: str, scale: float, h: int = 3, w: int = 4) -> ptm.Ptm:
    rng = np.random.default_rng(seed)
    p = random_ptm(rng, h, w, kind)
    return p.replace(scale=np.full(6, scale) * rng.choice([1.0, -1.0], 6), bias=rng.integers(-300, 400, 6))


def _texels(p: ptm.Ptm):
    """(y, x, the oracle's coefficients: six ints, or three lists for an RGB PTM) for every texel."""
    scale, bias = [float(s) for s in p.scale], [int(b) for b in p.bias]
    for y in range(p.height):
        for x in range(p.width):
            if p.kind == "LRGB":
                yield y, x, oracle.coefficients(p.coeffs[y, x].tolist(), scale, bias)
            else:
                yield y, x, [oracle.coefficients(p.coeffs[y, x, c].tolist(), scale, bias) for c in range(3)]


@settings(max_examples=examples(60), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31), kind=st.sampled_from(["LRGB", "RGB"]), scale=_SCALES, light=_LIGHTS)
def test_the_default_view_equals_the_oracle(seed, kind, scale, light):
    p = _drawn(seed, kind, scale)
    image = ptm.relight(p, light, "jpview").image
    a = ptm.jpview_coefficients(p)
    for y, x, want_a in _texels(p):
        assert a[y, x].tolist() == want_a
        want = (oracle.relight_lrgb(want_a, p.rgb[y, x].tolist(), *light) if kind == "LRGB"
                else oracle.relight_rgb(want_a, *light))
        assert image[y, x].tolist() == want, (y, x)


#: Polynomials that reach every path of HPNormals: interior (axis and general), degenerate, flat, the
#: rim by quartic, cubic (db0 = a2 - a3 = 0) and quadric (db0 = db1 = 0, db2 = 0 included), the 260..280
#: degree search (a maximum at (0, -1)), a point outside the disk that n0 n0 + n1 n0 keeps, and a kept one.
_PATHS = [[-64, -64, 0, 32, 0, 200], [-64, -64, 16, 83, -162, 200], [-64, -64, 16, 10, -12, 50],
          [0, 0, 0, 0, 0, 90], [3, 5, 0, 0, 0, 0], [50, -20, 30, 30, 7, 10], [0, 1, 0, 0, 2, 0],
          [0, 0, 0, 0, -100, 0], [10, 10, 0, 0, -200, 0], [-164, -127, -130, 251, -82, 0], [-40, -40, 0, 0, 0, 0],
          [7, 7, 14, 0, 0, 0], [-3, 8, 40, 40, 9, 1], [0, 0, 5, 5, 0, 0], [100, 100, 200, 0, 0, 0]]


def _solver(a) -> str:
    """Which of HPNormals' root solvers a rim polynomial meets (computeMaximumOnCircle's db0, db1)."""
    a0, a1, a2, a3, a4 = (x / 256 for x in a[:5])
    return "quartic" if a2 - a3 != 0 else "cubic" if 4 * a1 - 2 * a4 - 4 * a0 != 0 else "quadric"


def test_normals_equal_the_oracle_on_every_path():
    from ptm._jpview import _hp_normals

    c = np.array(_PATHS, np.int64)
    got, path = _hp_normals(c)
    for i, a in enumerate(_PATHS):
        assert got[i].tolist() == list(oracle.normal(a)), a
    assert set(path.tolist()) == set(range(len(ptm.JPVIEW_NORMAL_PATHS)))  # every path is among them
    rim = [a for a, k in zip(_PATHS, path) if ptm.JPVIEW_NORMAL_PATHS[k].startswith("rim")]
    assert {_solver(a) for a in rim} == {"quartic", "cubic", "quadric"}


@settings(max_examples=examples(300), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(a=st.lists(st.one_of(st.integers(-300, 300), st.integers(-2**20, 2**20)), min_size=6, max_size=6))
def test_drawn_normals_equal_the_oracle(a):
    from ptm._jpview import _hp_normals

    assert _hp_normals(np.array([a], np.int64))[0][0].tolist() == list(oracle.normal(a))


def test_fitted_normals_and_normal_map_equal_the_oracle(fitted):
    """Every texel of a band of the fitted synthetic PTM (interior and rim normals of a real surface)."""
    p = fitted["LRGB"]
    band = p.replace(coeffs=np.ascontiguousarray(p.coeffs[40:56]), rgb=np.ascontiguousarray(p.rgb[40:56]))
    n, _ = ptm.jpview_normals(band)
    image = ptm.jpview_normal_map(n)
    for y, x, a in _texels(band):
        want = oracle.normal(a)
        assert n[y, x].tolist() == list(want), (y, x)
        assert image[y, x].tolist() == oracle.normal_map(want)


@settings(max_examples=examples(40), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31), kind=st.sampled_from(["LRGB", "RGB"]), scale=_SCALES, light=_LIGHTS,
       eighths=st.integers(8, 100))
def test_diffuse_gain_equals_the_oracle(seed, kind, scale, light, eighths):
    p = _drawn(seed, kind, scale)
    g = eighths / 8
    image = ptm.jpview_diffuse_gain(p, *light, g)
    for y, x, a in _texels(p):
        want = (oracle.diffuse_gain_lrgb(a, p.rgb[y, x].tolist(), *light, g) if kind == "LRGB"
                else oracle.diffuse_gain_rgb(a, *light, g))
        assert image[y, x].tolist() == want, (y, x)


@settings(max_examples=examples(40), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31), kind=st.sampled_from(["LRGB", "RGB"]), scale=_SCALES, light=_LIGHTS,
       kd=st.integers(0, 100), ks=st.integers(0, 100), exp=st.integers(0, 100))
def test_specular_equals_the_oracle(seed, kind, scale, light, kd, ks, exp):
    p = _drawn(seed, kind, scale)
    image = ptm.jpview_specular(p, *light, kd / 100, ks / 100, exp)
    kd32, ks32 = float(F32(kd) / F32(100)), float(F32(ks) / F32(100))  # the sliders' value / 100 in float
    for y, x, a in _texels(p):
        want = (oracle.specular_lrgb(a, p.rgb[y, x].tolist(), *light, kd32, ks32, exp) if kind == "LRGB"
                else oracle.specular_rgb(a, *light, kd32, ks32, exp))
        assert image[y, x].tolist() == want, (y, x)


def test_fitted_operations_equal_the_oracle(fitted):
    """The defaults on a band of both fitted PTMs, at a light inside and one outside the disk."""
    for kind in ("LRGB", "RGB"):
        p = fitted[kind]
        rows = slice(60, 68)
        band = p.replace(coeffs=np.ascontiguousarray(p.coeffs[rows]),
                         rgb=None if p.rgb is None else np.ascontiguousarray(p.rgb[rows]))
        kd = ptm.JPVIEW_SPECULAR["kd" if kind == "LRGB" else "kd_rgb"]
        for light in ((0.3, -0.45), (1.2, 0.7)):
            gain = ptm.jpview_diffuse_gain(band, *light)
            spec = ptm.jpview_specular(band, *light)
            for y, x, a in _texels(band):
                if kind == "LRGB":
                    rgb = band.rgb[y, x].tolist()
                    assert gain[y, x].tolist() == oracle.diffuse_gain_lrgb(a, rgb, *light, 3.5)
                    assert spec[y, x].tolist() == oracle.specular_lrgb(a, rgb, *light, kd, 0.78, 75)
                else:
                    assert gain[y, x].tolist() == oracle.diffuse_gain_rgb(a, *light, 3.5)
                    assert spec[y, x].tolist() == oracle.specular_rgb(a, *light, kd, 0.78, 75)


def test_per_texel_light_maps_are_the_frame_light_texel_by_texel(rng):
    """Light maps (H, W): each texel as if its own light were the frame's, for every operation and kind."""
    for kind in ("LRGB", "RGB"):
        p = random_ptm(rng, 3, 4, kind)
        lu, lv = rng.uniform(-1.5, 1.5, (3, 4)), rng.uniform(-1.5, 1.5, (3, 4))
        maps = {"view": ptm.relight(p, (lu, lv), "jpview").image, "gain": ptm.jpview_diffuse_gain(p, lu, lv, 2.5),
                "specular": ptm.jpview_specular(p, lu, lv, 0.5, 0.6, 30)}
        for y in range(3):
            for x in range(4):
                light = (float(lu[y, x]), float(lv[y, x]))
                assert maps["view"][y, x].tolist() == ptm.relight(p, light, "jpview").image[y, x].tolist()
                assert maps["gain"][y, x].tolist() == ptm.jpview_diffuse_gain(p, *light, 2.5)[y, x].tolist()
                assert maps["specular"][y, x].tolist() == ptm.jpview_specular(p, *light, 0.5, 0.6, 30)[y, x].tolist()


def test_the_operations_refuse_a_light_as_the_default_view_does(rng):
    p = random_ptm(rng, 2, 2)
    for light in ((float("nan"), 0.0), (0.0, 2000.0)):
        for op in (lambda: ptm.jpview_diffuse_gain(p, *light), lambda: ptm.jpview_specular(p, *light)):
            with pytest.raises(ptm.PtmError) as e:
                op()
            assert e.value.field == "light"
