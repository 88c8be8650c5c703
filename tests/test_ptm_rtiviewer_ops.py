"""RTIViewer's normals, diffuse gain, specular enhancement and normal map (ptm/_rtiviewer_ops.py):
texels derived by hand from its source, and the model against an independent exact-rational reading
of that source (tests/oracle/rtiviewer_ops.py)."""

from fractions import Fraction

import numpy as np
import pytest

from hypothesis import given, settings
from hypothesis import strategies as st

import ptm
from ptm import _rtiviewer_ops as ops
from tests.helpers import examples
from tests.oracle import rtiviewer_ops as oracle

F32 = np.float32


def _normal(a):
    n, path = ops._calculate_normal(np.array([a], np.int64))
    return n[0], ops.NORMAL_PATHS[path[0]]


def _ptm(a_int, rgb=(200, 100, 3)):
    """A 1x1 LRGB PTM whose RTIViewer int coefficients are ``a_int`` (scale 8, bias 128: c = 128 + a / 8)."""
    raw = [128 + v // 8 for v in a_int]
    assert all(0 <= r <= 255 and (r - 128) * 8 == v for r, v in zip(raw, a_int))
    return ptm.Ptm(np.array(raw, np.uint8).reshape(1, 1, 6), np.array(rgb, np.uint8).reshape(1, 1, 3),
                   np.full(6, 8.0), np.full(6, 128))


# ---- normals, by hand -------------------------------------------------------------------------

def test_interior_maximum_at_the_origin():
    # a = (-1, -1, 0, 0, 0, 1): 4 a1 a0 - a2^2 = 4, a2 = 0: the axis branch, (-0 / -2, -0 / -2) = (0, 0);
    # concave, inside: no rim; disc = 1, z = 1; Normalize divides by 1
    n, path = _normal([-256, -256, 0, 0, 0, 256])
    assert n.tolist() == [0.0, 0.0, 1.0] and path == "interior"


def test_flat_texel_points_up():
    n, path = _normal([0, 0, 0, 0, 0, 200])
    assert n.tolist() == [0.0, 0.0, 1.0] and path == "flat"


def test_plane_takes_the_rim_through_the_quartic():
    # a = (0, 0, 0, 1, 0, 0): L = lu. det 0 -> (0, 0), not concave -> rim. db = (-1, 0, 0, 0, 1): the quartic
    # -t^4 + 1: A = B = C = 0, D = -1; p = q = 0, r = -1; resolvent z^3 + z: Cardano's one real root 0
    # (u + v = cbrt(s) - cbrt(s)); u = sqrt(0 + 1) = 1, v = 0; quadrics t^2 - 1 (roots 1, -1) and t^2 + 1
    # (none). t = 1 -> (1, 0), L = 1; t = -1 -> (-1, 0), L = -1. The 260..280 search peaks near 0.17.
    n, path = _normal([0, 0, 0, 256, 0, 0])
    assert n.tolist() == [1.0, 0.0, 0.0] and path == "rim"


def test_rim_maximum_of_a_parabola_by_ferrari():
    # a = (-1, 0, 0, 2, 0, 0): L = 2 lu - lu^2, largest on the rim at (1, 0). db = (-2, 4, 0, -4, 2):
    # A = -2, B = -0, C = 2, D = -1; p = -1.5, q = 1, r = -0.1875; the resolvent (z + 1/4)^3 has a triple
    # root: p and q are ~1e-17 in double, so D underflows to 0, and z = 0 - 0.25. u = sqrt(0.25) = 0.5,
    # v = sqrt(1) = 1; quadrics t^2 + t - 0.75 (0.5, -1.5) and t^2 - t + 0.25 (0.5, D = 0); minus A/4 = -0.5:
    # t = 1, -1, 1. t = 1 gives (1, 0) with L = 1.
    n, path = _normal([-256, 0, 0, 512, 0, 0])
    assert n.tolist() == [1.0, 0.0, 0.0] and path == "rim"


def test_the_260_to_280_degree_search_finds_the_bottom_of_the_rim():
    # a = (0, 0, 0, 0, -1, 0): L = -lv, largest at (0, -1), which t reaches only at infinity. db0 = 0,
    # db1 = 2: the cubic 2t^3 + 2t, one real root t = 0 -> (0, 1), L = -1. The search's k = 10 point,
    # arg = float(pi * (26/18 + float(1/18))) = float(3 pi / 2), has sinf = -1 exactly: L = 1 wins.
    n, path = _normal([0, 0, 0, 0, -256, 0])
    assert path == "rim: 260..280 degree search"
    assert n[1] == -1.0 and n[2] == 0.0 and 0 < abs(n[0]) < 1e-7


def test_normal_map_truncates():
    # toColor((0, 0, 1)) = tobyte(127.5), tobyte(127.5), tobyte(255): 127, 127, 255 (the canonical map: 128)
    assert ptm.rtiviewer_normal_map(np.array([[[0.0, 0.0, 1.0]]], F32)).tolist() == [[[127, 127, 255]]]
    assert ptm.normal_map_bytes(np.array([[[0.0, 0.0, 1.0]]])).tolist() == [[[128, 128, 255]]]
    assert ops._tobyte(np.array([np.nan], F32)).tolist() == [0]  # x86-64's cvttss2si


def test_rgb_ptm_normal_is_the_channels_mean_direction():
    # red (1, 0, 0) (L = lu), green and blue (0, 0, 1): sum (1, 0, 2), / 3, Normalize -> (1, 0, 2) / sqrt 5
    coeffs = np.zeros((1, 1, 3, 6), np.uint8)
    coeffs[..., :] = [128, 128, 128, 128, 128, 200]
    coeffs[0, 0, 0, 3] = 129  # red a3 = (129 - 128) * 256 = 256
    coeffs[0, 0, 1, :2] = 127  # green, blue: a0 = a1 = -256: an interior maximum at the origin
    coeffs[0, 0, 2, :2] = 127
    p = ptm.Ptm(coeffs, None, np.full(6, 256.0), np.full(6, 128))
    n, path = ptm.rtiviewer_normals(p)
    third = F32(1) / F32(3)
    x, z = third, F32(2) / F32(3)
    norm = np.sqrt(x * x + z * z)
    assert n[0, 0].tolist() == [x / norm, 0.0, z / norm]
    assert abs(float(n[0, 0, 0]) - 1 / 5 ** 0.5) < 1e-7


# ---- diffuse gain and specular, by hand --------------------------------------------------------

def test_diffuse_gain_keeps_the_value_at_the_normal():
    # a = (-256, 0, 0, 512, 0, 0), normal (1, 0, 0). g = 2: a0' = -512, a3t = (-256 << 1) 1 = -512,
    # a3' = (1 - 2)(-512) + 512 = 1024, a4' = 0, a5' = (-1)(-256) + (512 - 1024) 1 = -256.
    # Light (1, 0) (z = 0): L' = -512 + 1024 - 256 = 256 = L(1, 0); / 256 = 1: the colour unchanged.
    # Light (0, 0): L' = a5' = -256 < 0: black.
    p = _ptm([-256, 0, 0, 512, 0, 0])
    assert ptm.rtiviewer_diffuse_gain(p, 1.0, 0.0, 2.0)[0, 0].tolist() == [200, 100, 3]
    assert ptm.rtiviewer_diffuse_gain(p, 0.0, 0.0, 2.0)[0, 0].tolist() == [0, 0, 0]


def test_diffuse_gain_divides_by_256():
    # normal (0, 0, 1): at light (0, 0) L' = a5 = 128 for any gain; 128 / 256 = 0.5: 100, 50, 1 (1.5 truncated);
    # the default rendering divides by 255: 200 * 128/255 = 100.39 -> 100, 50.19 -> 50, 1.506 -> 1
    p = _ptm([-256, -256, 0, 0, 0, 128])
    for g in (1.0, 2.0, 10.0):
        assert ptm.rtiviewer_diffuse_gain(p, 0.0, 0.0, g)[0, 0].tolist() == [100, 50, 1]
    p = _ptm([-256, -256, 0, 0, 0, 248], rgb=(255, 255, 255))
    # 248 / 256 * 255 = 247.03 -> 247, where the default rendering gives tobyte(255 * (248 / 255.0f)): the
    # float32 quotient is 248/255 + 7/4278190080, times 255 is 248 + 1.7e-6, rounded to float32 248: a grey
    # level more than the gain's division by 256
    assert ptm.rtiviewer_diffuse_gain(p, 0.0, 0.0, 1.0)[0, 0].tolist() == [247] * 3
    assert ptm.relight(p, (0.0, 0.0), "rtiviewer").image[0, 0].tolist() == [248] * 3


def test_specular_highlight_is_modulated_by_the_luminance():
    # normal (0, 0, 1), light (0, 0): H = (0, 0, 1), nDotH = 1, pow = 1 in both builds.
    # lum = 128 / 255.0f = 0.50196..; ks 255 = float(0.7f * 255) = 178.49998; kd = 0.4f:
    # (200 kd + 178.49998) lum = 129.75 -> 129; (40 + 178.5) lum = 109.68 -> 109; (1.2 + 178.5) lum = 90.20 -> 90
    p = _ptm([-256, -256, 0, 0, 0, 128])
    for mode in ptm.POW_MODES:
        assert ptm.rtiviewer_specular(p, 0.0, 0.0, 0.4, 0.7, 75, mode)[0, 0].tolist() == [129, 109, 90]
    # ks 0: kd RGB lum: 40.16 -> 40, 20.08 -> 20, 0.60 -> 0
    assert ptm.rtiviewer_specular(p, 0.0, 0.0, 0.4, 0.0, 75)[0, 0].tolist() == [40, 20, 0]


def test_sliders():
    assert ptm.rtiviewer_slider_fraction(40) == float(F32(0.4))
    assert ptm.rtiviewer_gain_slider(11) == float(F32(1) + F32(11) * F32(9) / F32(100))  # 1.99, not 2
    assert ptm.rtiviewer_gain_slider(100) == 10.0


@pytest.mark.parametrize("call, match", [
    (lambda p: ptm.rtiviewer_diffuse_gain(p, 0, 0, 0.5), "1..10"),
    (lambda p: ptm.rtiviewer_specular(p, 0, 0, 40, 0.7, 75), "kd lies in 0..1"),
    (lambda p: ptm.rtiviewer_specular(p, 0, 0, 0.4, 0.7, 7.5), "integer in 1..150"),
    (lambda p: ptm.rtiviewer_specular(p, 0, 0, 0.4, 0.7, 151), "integer in 1..150"),
    (lambda p: ptm.rtiviewer_specular(p, 0, 0, 0.4, 0.7, 75, "fast"), "double, powi"),
])
def test_refusals(call, match):
    with pytest.raises(ptm.PtmError, match=match):
        call(_ptm([-256, -256, 0, 0, 0, 128]))


# ---- the model against the exact-rational oracle -----------------------------------------------

_PATHS = {"interior": "interior", "flat": "flat", "rim": "rim", "rim-constant": "rim",
          "rim-search": "rim: 260..280 degree search", "rim-failed": "rim: solver failed"}


def _bits(v) -> int:
    """The float32 bit pattern of an oracle value (a Fraction that is a float32, or -0.0, inf, NaN);
    every NaN as one pattern."""
    f = F32(float(v))
    return 0x7FC00000 if np.isnan(f) else int(f.view(np.uint32))


def _model_bits(x) -> int:
    f = F32(x)
    return 0x7FC00000 if np.isnan(f) else int(f.view(np.uint32))


# Coefficients as RTIViewer holds them (int (c - bias) * scale, truncated): small ones reach every branch
# (zero terms, the flat and constant-on-the-rim tests at 1e-5, the axis branch), large ones the quartic's
# wide ranges.
COEFF = st.one_of(st.integers(-300, 300), st.sampled_from([0, 0, 0, 1, -1, 256, -256, 512, -512]),
                  st.integers(-40000, 40000))
TEXELS = st.lists(st.lists(COEFF, min_size=6, max_size=6), min_size=1, max_size=24)


@settings(max_examples=examples(60), deadline=None)
@given(texels=TEXELS)
def test_normals_equal_the_oracle_bit_for_bit(texels):
    n, path = ops._calculate_normal(np.array(texels, np.int64))
    for i, a in enumerate(texels):
        try:
            want, want_path = oracle.normal_and_path(a)
        except oracle.UndefinedBehaviour:
            continue  # the source writes outside its array (a NaN discriminant): no defined answer
        assert [_model_bits(c) for c in n[i]] == [_bits(c) for c in want], a
        assert ops.NORMAL_PATHS[path[i]] == _PATHS[want_path], a


def test_every_normal_path_is_reached_by_the_oracle_comparison():
    """The branches the property test must cover, each on a texel checked against the oracle."""
    seen = set()
    rng = np.random.default_rng(5)
    texels = [[-256, -256, 0, 0, 0, 256], [0, 0, 0, 0, 0, 9], [0, 0, 0, 256, 0, 0], [0, 0, 0, 0, -256, 0]]
    texels += rng.integers(-300, 301, (200, 6)).tolist()
    n, path = ops._calculate_normal(np.array(texels, np.int64))
    for i, a in enumerate(texels):
        assert [_model_bits(c) for c in n[i]] == [_bits(c) for c in oracle.normal(a)], a
        seen.add(ops.NORMAL_PATHS[path[i]])
    assert seen >= {"interior", "flat", "rim", "rim: 260..280 degree search"}


@settings(max_examples=examples(40), deadline=None)
@given(texels=st.lists(st.lists(st.lists(st.integers(0, 255), min_size=6, max_size=6), min_size=3, max_size=3),
                       min_size=1, max_size=6),
       scale=st.lists(st.sampled_from([0.7, 1.0, 2.0, 3.1, 8.0, 0.05, 40.0]), min_size=6, max_size=6))
def test_rgb_normals_equal_the_oracle(texels, scale):
    """ptm.rtiviewer_normals on an RGB PTM (ptm.cpp: the channels' normals summed, /3, normalised)."""
    p = ptm.Ptm(np.array(texels, np.uint8).reshape(1, -1, 3, 6), None, np.array(scale, float), np.full(6, 128))
    a = ptm._rtiviewer.rtiviewer_coefficients(p)[0]  # (k, 3, 6)
    got, _ = ptm.rtiviewer_normals(p)
    for i in range(a.shape[0]):
        try:
            want = oracle.rgb_normal(*(a[i, c].tolist() for c in range(3)))
        except oracle.UndefinedBehaviour:
            continue
        assert [_model_bits(c) for c in got[0, i]] == [_bits(c) for c in want]


def test_doubling_wraps_as_a_32_bit_int():
    """applyModel's a[0] << 1 of a coefficient of 2^30 or more wraps (GCC's 32-bit shift), as the oracle's does:
    found by review (the model had doubled in int64)."""
    p = ptm.Ptm(np.array([0, 0, 0, 255, 0, 255], np.uint8).reshape(1, 1, 6), np.full((1, 1, 3), 200, np.uint8),
                np.array([5e6, 5e6, 1, 3e6, 1, 8e6]), np.array([255, 255, 0, 0, 0, 0]))
    # int coefficients (float32 products truncated): a0 = a1 = -1275000064, a3 = 765000000, a5 = 2040000000;
    # doubled in int64 the gain rendered (0, 0, 0) at (-0.9, 0), where RTIViewer's wrapped int gives 255s
    a = ptm._rtiviewer.rtiviewer_coefficients(p)[0, 0].tolist()
    assert a == [-1275000064, -1275000064, 0, 765000000, 0, 2040000000]
    n = oracle.normal(a)
    for light in ((0.5, -0.4), (-0.9, 0.0)):
        x, y, _ = oracle.light3(*light)
        want = oracle.diffuse_gain_lrgb(a, [200, 200, 200], n, (x, y), Fraction(2))
        assert ptm.rtiviewer_diffuse_gain(p, *light, 2.0)[0, 0].tolist() == want, light


LIGHTS = st.one_of(st.floats(-1.2, 1.2, allow_nan=False), st.sampled_from([0.0, 0.6, -0.8, 1.0]))


def _lrgb_ptm(texels, rgb, scale):
    """An LRGB PTM of bytes whose RTIViewer coefficients come from the file's own scale and bias."""
    c = np.array(texels, np.uint8).reshape(1, -1, 6)
    return ptm.Ptm(c, np.array(rgb, np.uint8).reshape(1, -1, 3), np.array(scale, float), np.full(6, 128))


BYTE_TEXELS = st.lists(st.tuples(st.lists(st.integers(0, 255), min_size=6, max_size=6),
                                 st.lists(st.integers(0, 255), min_size=3, max_size=3)), min_size=1, max_size=8)
SCALES = st.lists(st.sampled_from([0.7, 1.0, 2.0, 3.1, 8.0, 0.05]), min_size=6, max_size=6)


@settings(max_examples=examples(80), deadline=None)
@given(texels=BYTE_TEXELS, scale=SCALES, lu=LIGHTS, lv=LIGHTS,
       gain=st.one_of(st.sampled_from([1.0, 2.0, 10.0]), st.integers(0, 100).map(ptm.rtiviewer_gain_slider)))
def test_diffuse_gain_equals_the_oracle(texels, scale, lu, lv, gain):
    p = _lrgb_ptm([t for t, _ in texels], [c for _, c in texels], scale)
    a = ptm._rtiviewer.rtiviewer_coefficients(p)[0]
    normals, _ = ptm.rtiviewer_normals(p)
    got = ptm.rtiviewer_diffuse_gain(p, lu, lv, gain)[0]
    light = oracle.light3(lu, lv)
    for i, (_, rgb) in enumerate(texels):
        try:
            n = oracle.normal(a[i].tolist())
        except oracle.UndefinedBehaviour:
            continue
        assert [_model_bits(c) for c in normals[0, i]] == [_bits(c) for c in n]
        want = oracle.diffuse_gain_lrgb(a[i].tolist(), rgb, n, light[:2], Fraction(float(F32(gain))))
        assert got[i].tolist() == want, i


@settings(max_examples=examples(80), deadline=None)
@given(texels=BYTE_TEXELS, scale=SCALES, lu=LIGHTS, lv=LIGHTS, kd=st.integers(0, 100), ks=st.integers(0, 100),
       exp=st.one_of(st.integers(1, 150), st.sampled_from([1, 2, 75, 150])), pow_mode=st.sampled_from(ptm.POW_MODES))
def test_specular_equals_the_oracle(texels, scale, lu, lv, kd, ks, exp, pow_mode):
    p = _lrgb_ptm([t for t, _ in texels], [c for _, c in texels], scale)
    a = ptm._rtiviewer.rtiviewer_coefficients(p)[0]
    kdf, ksf = ptm.rtiviewer_slider_fraction(kd), ptm.rtiviewer_slider_fraction(ks)
    assert Fraction(kdf) == oracle.slider_fraction(kd) and Fraction(ksf) == oracle.slider_fraction(ks)
    got = ptm.rtiviewer_specular(p, lu, lv, kdf, ksf, exp, pow_mode)[0]
    light = oracle.light3(lu, lv)
    for i, (_, rgb) in enumerate(texels):
        try:
            n = oracle.normal(a[i].tolist())
        except oracle.UndefinedBehaviour:
            continue
        want = oracle.specular_lrgb(a[i].tolist(), rgb, n, light, oracle.slider_fraction(kd),
                                    oracle.slider_fraction(ks), exp, pow_mode)
        assert got[i].tolist() == want, i


@settings(max_examples=examples(40), deadline=None)
@given(texels=st.lists(st.lists(st.lists(st.integers(0, 255), min_size=6, max_size=6), min_size=3, max_size=3),
                       min_size=1, max_size=4),
       scale=SCALES, lu=LIGHTS, lv=LIGHTS, gain=st.sampled_from([1.0, 2.0, 7.3]), kd=st.integers(0, 100),
       ks=st.integers(0, 100), exp=st.integers(1, 150), pow_mode=st.sampled_from(ptm.POW_MODES))
def test_rgb_ptm_gain_and_specular_equal_the_oracle(texels, scale, lu, lv, gain, kd, ks, exp, pow_mode):
    c = np.array(texels, np.uint8).reshape(1, -1, 3, 6)
    p = ptm.Ptm(c, None, np.array(scale, float), np.full(6, 128))
    a = ptm._rtiviewer.rtiviewer_coefficients(p)[0]  # (k, 3, 6)
    kdf, ksf = ptm.rtiviewer_slider_fraction(kd), ptm.rtiviewer_slider_fraction(ks)
    gained = ptm.rtiviewer_diffuse_gain(p, lu, lv, gain)[0]
    spec = ptm.rtiviewer_specular(p, lu, lv, kdf, ksf, exp, pow_mode)[0]
    light = oracle.light3(lu, lv)
    for i in range(c.shape[1]):
        r, g, b = (a[i, k].tolist() for k in range(3))
        try:
            n = oracle.rgb_normal(r, g, b)
        except oracle.UndefinedBehaviour:
            continue
        assert gained[i].tolist() == oracle.diffuse_gain_rgb(r, g, b, n, light[:2], Fraction(float(F32(gain))))
        assert spec[i].tolist() == oracle.specular_rgb(r, g, b, n, light, oracle.slider_fraction(kd),
                                                       oracle.slider_fraction(ks), exp, pow_mode)


@settings(max_examples=examples(60), deadline=None)
@given(texels=TEXELS)
def test_normal_map_equals_the_oracle(texels):
    n, _ = ops._calculate_normal(np.array(texels, np.int64))
    got = ptm.rtiviewer_normal_map(n)
    for i, a in enumerate(texels):
        try:
            want = oracle.normal_color(oracle.normal(a))
        except oracle.UndefinedBehaviour:
            continue
        assert got[i].tolist() == want


def test_the_two_pow_builds_part_on_some_bytes():
    """C++11's double pow and C++98's float powi give other bytes on some texels (the issue's observation),
    and each equals the oracle there. The texels' maxima lie around H's projection (0.155, -0.103) for the
    light (0.3, -0.2), so nDotH is near 1 and 255 nDotH^150 large: powi's ~150 roundings move it by ~1e-5
    relative, which crosses a byte boundary on a few texels in ten thousand."""
    rng = np.random.default_rng(11)
    k = 128
    a = np.stack([rng.integers(-120, -79, (k, k)), rng.integers(-120, -79, (k, k)), rng.integers(-3, 4, (k, k)),
                  rng.integers(20, 45, (k, k)), rng.integers(-30, -10, (k, k)), rng.integers(100, 127, (k, k))], -1)
    p = ptm.Ptm((a + 128).astype(np.uint8), rng.integers(0, 256, (k, k, 3)).astype(np.uint8), np.ones(6),
                np.full(6, 128))
    normals, _ = ptm.rtiviewer_normals(p)
    images = {m: ptm.rtiviewer_specular(p, 0.3, -0.2, 0.4, 1.0, 150, m, normals) for m in ptm.POW_MODES}
    differ = np.argwhere(np.any(images["double"] != images["powi"], axis=-1))
    assert 0 < len(differ) < 50
    light = oracle.light3(0.3, -0.2)
    for y, x in differ:
        n = oracle.normal(a[y, x].tolist())
        for m in ptm.POW_MODES:
            assert images[m][y, x].tolist() == oracle.specular_lrgb(a[y, x].tolist(), p.rgb[y, x].tolist(), n, light,
                                                                    oracle.slider_fraction(40), Fraction(1), 150, m)


def test_the_sliders_set_the_specular_parameters():
    assert ptm.rtiviewer_specular_parameters(0.4, 0.7, 75.0) == (float(F32(0.4)), float(F32(0.7)), 75)
    assert ptm.rtiviewer_specular_parameters(0.0, 1.0, 1) == (0.0, 1.0, 1)
    for kd, ks, n, says in ((0.405, 0.7, 75, "steps of 1%"), (0.4, 1.2, 75, "steps of 1%"),
                            (0.4, 0.7, 7.5, "integer 1..150"), (0.4, 0.7, float("nan"), "integer 1..150"),
                            (float("inf"), 0.7, 75, "steps of 1%")):
        with pytest.raises(ptm.PtmError, match=says) as e:
            ptm.rtiviewer_specular_parameters(kd, ks, n)
        assert e.value.field == "specular"
