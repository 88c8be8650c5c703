"""The float reference and the viewer profiles, pinned on texels computed by hand."""

from fractions import Fraction

import numpy as np
import pytest

from hypothesis import given, settings
from hypothesis import strategies as st

import ptm
from tests.helpers import examples, random_ptm
from tests.oracle import rtiviewer as rtiviewer_oracle
from tests.strategies import small_ptms

RAW = [200, 100, 128, 150, 90, 255]
BIAS = [128, 128, 128, 128, 128, 0]


def _texel(scale, rgb=(100, 200, 255)):
    return ptm.Ptm(np.array(RAW, np.uint8).reshape(1, 1, 6), np.array(rgb, np.uint8).reshape(1, 1, 3),
                   np.full(6, scale), np.array(BIAS))


def test_canonical_by_hand():
    # a = 72, -28, 0, 22, -38, 255; m(0.5, -0.25) = .25, .0625, -.125, .5, -.25, 1 -> L = 291.75
    r = ptm.relight(_texel(1.0), (0.5, -0.25))
    assert r.luminance[0, 0] == 291.75
    # R 114.41 -> 114, G 228.82 -> 229, B 291.75 -> clipped to 255 (L is not clamped first)
    assert r.image[0, 0].tolist() == [114, 229, 255]


def test_canonical_rounds_half_up():
    p = ptm.Ptm(np.array([0, 0, 0, 0, 0, 1], np.uint8).reshape(1, 1, 6), np.array([[[255, 1, 0]]], np.uint8),
                np.array([1, 1, 1, 1, 1, 127.5]), np.zeros(6, int))
    assert ptm.relight(p, (0, 0)).image[0, 0].tolist() == [128, 1, 0]  # 127.5 -> 128, 0.5 -> 1


def test_canonical_scale_07_by_hand():
    # a = 50.4, -19.6, 0, 15.4, -26.6, 178.5 -> L = 204.225; R 80.09, G 160.18, B 204.225
    r = ptm.relight(_texel(0.7), (0.5, -0.25))
    assert abs(r.luminance[0, 0] - 204.225) < 1e-12
    assert r.image[0, 0].tolist() == [80, 160, 204]


def _one(raw, bias, scale, rgb=(255, 255, 255)):
    return ptm.Ptm(np.array(raw, np.uint8).reshape(1, 1, 6), np.array(rgb, np.uint8).reshape(1, 1, 3),
                   np.array(scale, float), np.array(bias))


def test_rtiviewer_coefficients_are_float32_products_truncated():
    # scale 0.7 is stored as float32 11744051 / 2^24 = 0.699999988...; (218 - 128) * that = 62.99999952
    # rounds to the float32 63.0 (half an ulp at 63 is 1.9e-6), truncated 63, where float64 gives
    # 62.99999999999999 -> 62. At light (0, 0) the light is (0, 0, 1) and L = a5 = 63; colour 255 * 63/255.
    p = _one([0, 0, 0, 0, 0, 218], [0, 0, 0, 0, 0, 128], [0.7] * 6)
    assert np.trunc((218 - 128) * 0.7) == 62
    r = ptm.relight(p, (0.0, 0.0), "rtiviewer")
    assert r.luminance[0, 0] == 63.0
    assert r.image[0, 0].tolist() == [63, 63, 63]


@pytest.mark.slow
def test_rtiviewer_coefficients_for_every_byte_and_bias_at_scale_07():
    """All 65,536 (c, bias) pairs at scale 0.7 against the rational oracle; 656 of them truncate
    differently from float64, the count the issue measured against RTIViewer's own build."""
    c = np.arange(256, dtype=np.uint8).reshape(1, 256, 1).repeat(6, axis=2)
    differ = 0
    for bias in range(256):
        got = ptm._rtiviewer.rtiviewer_coefficients(ptm.Ptm(c, np.zeros((1, 256, 3), np.uint8),
                                                             np.full(6, 0.7), np.full(6, bias)))[0, :, 0]
        want = [rtiviewer_oracle.coefficient(v, bias, 0.7) for v in range(256)]
        assert got.tolist() == want, bias
        differ += int(np.sum(got != np.trunc((np.arange(256) - bias) * 0.7)))
    assert differ == 656


def test_rtiviewer_colour_is_rgb_times_float32_l_over_255():
    # L = (119 - 0) * 5 = 595 at light (0, 0); L / 255 = 7/3 rounds down to the float32 2.33333325;
    # 51 * that = 118.99999595 rounds to 118.99999237 (ulp 2^-17 at 119), truncated 118, though
    # 51 * 595 / 255 is exactly 119. 27 * 7/3 = 63 likewise lands on 62; 255 saturates.
    p = _one([0, 0, 0, 0, 0, 119], [0] * 6, [5.0] * 6, rgb=(51, 27, 255))
    assert 51 * 595 // 255 == 119
    assert ptm.relight(p, (0.0, 0.0), "rtiviewer").image[0, 0].tolist() == [118, 62, 255]


def test_rtiviewer_clamps_the_light_to_the_unit_disk():
    # a = 1, 2, 4, 8, 16, 32 (bias 0, scale 1). At (2, 0) the control clamps to (1, 0, 0):
    # L = a0 + a3 + a5 = 41, where the canonical polynomial at (2, 0) is 4 + 16 + 32 = 52.
    # At (0, -3): (0, -1): L = a1 - a4 + a5 = 18.
    p = _one([1, 2, 4, 8, 16, 32], [0] * 6, [1.0] * 6)
    assert ptm.relight(p, (2.0, 0.0), "rtiviewer").luminance[0, 0] == 41
    assert ptm.relight(p, (2.0, 0.0)).luminance[0, 0] == 52
    assert ptm.relight(p, (0.0, -3.0), "rtiviewer").luminance[0, 0] == 18
    # the colour: 255 * (41 / 255) -> 41 exactly? 41/255 in float32 times 255 rounds back to 41.0
    assert ptm.relight(p, (2.0, 0.0), "rtiviewer").image[0, 0].tolist() == [41, 41, 41]


def test_rtiviewer_light_keeps_a_direction_inside_the_disk():
    # (0.6, 0): z = sqrt(1 - 0.36) = 0.8 in float32, the norm rounds to 1 and x stays float32(0.6).
    x, y = ptm._rtiviewer.rtiviewer_light(0.6, 0.0)
    assert (x, y) == (np.float32(0.6), 0.0)
    x, y = ptm._rtiviewer.rtiviewer_light(3.0, -4.0)  # outside: onto the circle, (0.6, -0.8)
    assert abs(float(x) - 0.6) < 1e-7 and abs(float(y) + 0.8) < 1e-7 and float(x * x + y * y) <= 1.0000002


@settings(max_examples=examples(300), deadline=None)
@given(lu=st.one_of(st.floats(-3, 3, allow_nan=False), st.sampled_from([0.6, 0.8, 1.0, -1.0, 0.7071067811865476])),
       lv=st.one_of(st.floats(-3, 3, allow_nan=False), st.sampled_from([0.6, 0.8, 0.0, -0.7071067811865476])))
def test_rtiviewer_light_is_its_source_in_float32(lu, lv):
    """Every bit of the light: small ulp differences in the clamp or the normalisation rarely change a byte."""
    x, y = ptm._rtiviewer.rtiviewer_light(lu, lv)
    assert (Fraction(float(x)), Fraction(float(y))) == rtiviewer_oracle.light(lu, lv)


@settings(max_examples=examples(60), deadline=None)
@given(p=small_ptms(h=2, w=3), lu=st.floats(-3, 3, allow_nan=False), lv=st.floats(-3, 3, allow_nan=False),
       scale_pick=st.sampled_from([None, 0.7, 0.1, 1 / 3, 2.9]))
def test_rtiviewer_matches_an_exact_rational_reading_of_its_source(p, lu, lv, scale_pick):
    """numpy float32 against Fractions rounded to float32 by hand (tests/oracle/rtiviewer.py)."""
    if scale_pick is not None:
        p = ptm.Ptm(p.coeffs, p.rgb, np.full(6, scale_pick), p.bias)
    got = ptm.relight(p, (lu, lv), "rtiviewer").image
    for y in range(p.height):
        for x in range(p.width):
            if p.kind == "LRGB":
                want = rtiviewer_oracle.texel_lrgb(p.coeffs[y, x], p.rgb[y, x], p.scale, p.bias, lu, lv)
            else:
                want = rtiviewer_oracle.texel_rgb(p.coeffs[y, x], p.scale, p.bias, lu, lv)
            assert got[y, x].tolist() == want, (y, x)


def test_rtiviewer_refuses_what_its_int_arithmetic_cannot_hold():
    p = _one([255] * 6, [0] * 6, [1e9] * 6)  # 255e9 does not fit static_cast<int>
    with pytest.raises(ptm.PtmError, match="2\\^31") as e:
        ptm.relight(p, (0, 0), "rtiviewer")
    assert e.value.field == "scale"


def test_jpview_by_hand():
    # a = (int)((raw - bias) * 0.7f): 50.399999 -> 50, -19.59 -> -19, 0, 15.39 -> 15, -26.59 -> -26, 178.49 -> 178.
    # u = 0.5f, v = -0.3f = -0.300000011920929; jpview's terms are Math.round(256 x) of the float u^2, v^2, uv,
    # u, v: 64, round(23.04) = 23, round(-38.4) = -38, 128, round(-76.8) = -77 (ties and negatives round,
    # never truncate); (a t) >> 8: 12, floor(-1.7) = -2, 0, 7, floor(7.82) = 7, then + a5 178 -> L = 202;
    # colour (c (256 L)) >> 16: 78, 157, 201
    r = ptm.relight(_texel(0.7), (0.5, -0.3), "jpview")
    assert r.luminance[0, 0] == 202
    assert r.image[0, 0].tolist() == [78, 157, 201]
    # where rounding the terms matters: a4 = (0 - 128) * 2 = -256 alone gives L = -_v = 77 (a truncated Q8
    # light would give 76); a1 = (255 - 127) * 2 = 256 alone gives L = _vv = 23 (a Q8 square, 76^2 >> 8, 22)
    for raw, bias, want in (([128, 128, 128, 128, 0, 0], [128, 128, 128, 128, 128, 0], 77),
                            ([0, 255, 0, 0, 0, 0], [0, 127, 0, 0, 0, 0], 23)):
        p = ptm.Ptm(np.array(raw, np.uint8).reshape(1, 1, 6), np.array([255, 128, 0], np.uint8).reshape(1, 1, 3),
                    np.full(6, 2.0), np.array(bias))
        r = ptm.relight(p, (0.5, -0.3), "jpview")
        assert r.luminance[0, 0] == want
        # (255 (256 L)) >> 16 and (128 (256 L)) >> 16
        assert r.image[0, 0].tolist() == [(255 * 256 * want) >> 16, (128 * 256 * want) >> 16, 0]


def test_rgb_ptm_profiles_by_hand():
    # Per channel a = (raw - bias) * scale, bias 0: R (10, 0, 0, 20, 0, 100) * 1.5 = 15, 0, 0, 30, 0, 150;
    # G (0, 40, 0, 0, 10, 50) * 1.5 = 0, 60, 0, 0, 15, 75; B all 200 * 1.5 = 300 each.
    # Light (0.5, -0.5): m = .25, .25, -.25, .5, -.5, 1.
    # canonical: R 3.75 + 15 + 150 = 168.75 -> 169; G 15 - 7.5 + 75 = 82.5 -> 83 (half up);
    #            B 300 * (.25 + .25 - .25 + .5 - .5 + 1) = 375 -> 255.
    # rtiviewer: (0.5, -0.5) is inside the disk; z = sqrt(0.5), the norm is 1 within an ulp and x, y stay
    #            +-0.5 or move by an ulp, which the oracle test covers; here L_c truncates: 168, 82, 255.
    coeffs = np.array([[10, 0, 0, 20, 0, 100], [0, 40, 0, 0, 10, 50], [200] * 6], np.uint8).reshape(1, 1, 3, 6)
    p = ptm.Ptm(coeffs, None, np.full(6, 1.5), np.zeros(6, int))
    r = ptm.relight(p, (0.5, -0.5))
    assert r.luminance.shape == (1, 1, 3)
    assert r.luminance[0, 0].tolist() == [168.75, 82.5, 375.0]
    assert r.image[0, 0].tolist() == [169, 83, 255]
    assert ptm.relight(p, (0.5, -0.5), "rtiviewer").image[0, 0].tolist() == [168, 82, 255]
    # jpview: u = 0.5, v = -0.5 exactly; Math.round(256 x) of u^2, v^2, uv, u, v: 64, 64, -64, 128, -128;
    # R (15*64 >> 8) + (30*128 >> 8) + (150*256 >> 8) = 3 + 15 + 150 = 168;
    # G (60*64 >> 8) + (15*-128 >> 8) + 75 = 15 - 8 + 75 = 82; B 300 * 320 / 256 -> 375 -> 255.
    assert ptm.relight(p, (0.5, -0.5), "jpview").image[0, 0].tolist() == [168, 82, 255]


@pytest.mark.parametrize("profile", ptm.PROFILES)
@pytest.mark.parametrize("kind", ["LRGB", "RGB"])
def test_per_texel_light_equals_frame_light(rng, profile, kind):
    p = random_ptm(rng, 4, 6, kind)
    frame = ptm.relight(p, (0.3, -1.7), profile)
    texel = ptm.relight(p, (np.full((4, 6), 0.3), np.full((4, 6), -1.7)), profile)
    assert np.array_equal(frame.image, texel.image)


def test_per_texel_light_varies_per_texel(rng):
    p = random_ptm(rng, 2, 2)
    lu = np.array([[0.0, 1.0], [-1.0, 2.0]])
    lv = np.array([[0.5, 0.0], [0.3, -2.0]])
    r = ptm.relight(p, (lu, lv))
    for y in range(2):
        for x in range(2):
            assert r.luminance[y, x] == ptm.relight(p, (lu[y, x], lv[y, x])).luminance[y, x]


@pytest.mark.parametrize("light", [(np.nan, 0), (0, np.inf), (1, 2, 3), (np.zeros((2, 2)), 0), "ab"])
def test_bad_lights(rng, light):
    with pytest.raises(ptm.PtmError) as e:
        ptm.relight(random_ptm(rng), light)
    assert e.value.field == "light"


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, 1001.0])
def test_bad_light_maps(rng, bad):
    """One bad texel anywhere in a light map is refused, the map's last texel included."""
    p = random_ptm(rng)
    for where in [(0, 0), (p.height // 2, p.width // 2), (p.height - 1, p.width - 1)]:
        lu, lv = np.full((p.height, p.width), 0.2), np.full((p.height, p.width), -0.3)
        (lu if where[0] % 2 else lv)[where] = bad
        with pytest.raises(ptm.PtmError, match="finite" if np.isnan(bad) or np.isinf(bad) else "at most") as e:
            ptm.relight(p, (lu, lv))
        assert e.value.field == "light"


def test_unknown_profile(rng):
    with pytest.raises(ptm.PtmError, match="profile"):
        ptm.relight(random_ptm(rng), (0, 0), "webgl")


def _dome_surface(h=48, w=48):
    """A spherical bump: normals on the top half point up (+lv), on the bottom half down."""
    yy, xx = np.mgrid[0:h, 0:w].astype(float)
    x = (xx - (w - 1) / 2) / (w / 2)
    y_up = -(yy - (h - 1) / 2) / (h / 2)
    r2 = np.clip(x * x + y_up * y_up, 0, 0.9)
    z = np.sqrt(1 - r2)
    normals = np.stack([x, y_up, z], axis=-1) * (x * x + y_up * y_up <= 0.9)[..., None]
    normals[..., 2] = np.where(x * x + y_up * y_up <= 0.9, z, 1.0)
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    return ptm.Surface(np.zeros((h, w)), normals, np.full((h, w, 3), 0.7), np.zeros((h, w)))


@pytest.mark.parametrize("fmt, version", [("LRGB", "PTM_1.2"), ("LRGB", "PTM_1.1"), ("RGB", "PTM_1.2"),
                                          ("JPEG_LRGB", "PTM_1.2"), ("JPEG_RGB", "PTM_1.2")])
def test_orientation_light_from_plus_lv_brightens_the_top(tmp_path, fmt, version):
    surface = _dome_surface()
    lights = ptm.dome_lights(30)
    capture = ptm.Capture(ptm.render_capture(surface, lights, noise=0.0), lights)
    p = ptm.fit_ptm(capture, "RGB" if fmt.endswith("_RGB") or fmt == "RGB" else "LRGB")
    ptm.write_ptm(p, tmp_path / "o.ptm", fmt, version)
    q = ptm.read_ptm(tmp_path / "o.ptm")
    for lv, sign in ((0.7, 1), (-0.7, -1)):
        img = ptm.relight(q, (0.0, lv)).image.astype(float).mean(axis=2)
        top, bottom = img[:20].mean(), img[-20:].mean()
        assert sign * (top - bottom) > 20, (fmt, lv, top, bottom)
    # and +lu brightens the right-hand columns
    img = ptm.relight(q, (0.7, 0.0)).image.astype(float).mean(axis=2)
    assert img[:, -20:].mean() - img[:, :20].mean() > 20


@pytest.mark.parametrize("profile", ["canonical", "rtiviewer", "jpview"])
@pytest.mark.parametrize("kind", ["LRGB", "RGB"])
def test_relighting_in_bands_is_relighting_whole(monkeypatch, profile, kind):
    """Large PTMs are relit a band of rows at a time (issue 28: 8192 x 16384 texels needed some 20 GB at
    once); every band is the same operations, so the same bytes and luminance."""
    import ptm._relight as R
    from tests.helpers import random_ptm

    p = random_ptm(np.random.default_rng(7), 23, 9, kind)
    rng = np.random.default_rng(8)
    for light in ((0.3, -0.4), (rng.uniform(-1, 1, (23, 9)), rng.uniform(-1, 1, (23, 9)))):
        whole = ptm.relight(p, light, profile)
        monkeypatch.setattr(R, "BAND_TEXELS", 20)  # bands of 2 rows, the last of 1
        banded = ptm.relight(p, light, profile)
        monkeypatch.undo()
        assert np.array_equal(banded.image, whole.image) and np.array_equal(banded.luminance, whole.luminance)
