"""The float reference and the viewer profiles, pinned on texels computed by hand."""

import numpy as np
import pytest

import ptm
from tests.helpers import random_ptm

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


def test_rtiviewer_by_hand():
    # a truncated: 50, -19, 0, 15, -26, 178 -> L = 203.3125; R 79.73 -> 79, G 159.46 -> 159, B 203
    r = ptm.relight(_texel(0.7), (0.5, -0.25), "rtiviewer")
    assert r.luminance[0, 0] == 203.3125
    assert r.image[0, 0].tolist() == [79, 159, 203]


def test_jpview_by_hand():
    # lu8 = 128, lv8 = trunc(-76.8) = -76; terms 64, 22, -38, 128, -76, 256
    # (a*t) >> 8: 12, -2, 0, 7, 7, 178 -> L = 202; colour (R*L*256) >> 16: 78, 157, 201
    r = ptm.relight(_texel(0.7), (0.5, -0.3), "jpview")
    assert r.luminance[0, 0] == 202
    assert r.image[0, 0].tolist() == [78, 157, 201]


def test_rgb_ptm_profiles(rng):
    p = random_ptm(rng, 4, 3, "RGB")
    lum = ptm.evaluate_polynomial(p.dequantised(), 0.2, -0.4)
    r = ptm.relight(p, (0.2, -0.4))
    assert r.luminance.shape == (4, 3, 3)
    assert np.array_equal(r.image, np.clip(np.floor(lum + 0.5), 0, 255).astype(np.uint8))
    assert np.array_equal(ptm.relight(p, (0.2, -0.4), "rtiviewer").image,
                          np.clip(np.trunc(ptm.evaluate_polynomial(np.trunc(p.dequantised()), 0.2, -0.4)), 0, 255))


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
