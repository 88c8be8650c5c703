"""Normals, diffuse gain and specular enhancement in float64 (ptm._reflectance)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ptm
from ptm import _reflectance as refl
from tests.helpers import examples, random_ptm


def _ptm_of(a: np.ndarray) -> ptm.Ptm:
    """An LRGB PTM whose dequantised coefficients are exactly ``a`` (k, 6) small integers in -127..127."""
    k = a.shape[0]
    coeffs = (np.asarray(a, dtype=np.int64) + 128).astype(np.uint8).reshape(1, k, 6)
    return ptm.Ptm(coeffs, np.full((1, k, 3), 200, np.uint8), np.ones(6), np.full(6, 128))


def _brute_max(a: np.ndarray, n: int = 100_000) -> tuple[float, float, float]:
    """The largest L over the closed disk by brute force: the rim at n angles and, where L is
    concave, its stationary point if inside; returns (L max, lu, lv)."""
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    u, v = np.cos(th), np.sin(th)
    L = a[0] * u * u + a[1] * v * v + a[2] * u * v + a[3] * u + a[4] * v + a[5]
    i = int(np.argmax(L))
    best = (float(L[i]), float(u[i]), float(v[i]))
    det = 4 * a[0] * a[1] - a[2] ** 2
    if det > 0 and a[0] < 0:
        u0 = (a[2] * a[4] - 2 * a[1] * a[3]) / det
        v0 = (a[2] * a[3] - 2 * a[0] * a[4]) / det
        if u0 * u0 + v0 * v0 <= 1:
            L0 = a[0] * u0 * u0 + a[1] * v0 * v0 + a[2] * u0 * v0 + a[3] * u0 + a[4] * v0 + a[5]
            if L0 >= best[0]:
                best = (float(L0), float(u0), float(v0))
    return best


def _value(a, u, v):
    return a[0] * u * u + a[1] * v * v + a[2] * u * v + a[3] * u + a[4] * v + a[5]


def test_every_path_against_brute_force():
    cases = np.array([
        [-60, -60, 0, 30, -20, 100],  # concave, stationary point inside: interior
        [-10, -10, 0, 90, 0, 50],  # concave, stationary point at lu = 4.5: rim
        [40, -40, 0, 10, 10, 0],  # saddle: rim
        [30, 30, 0, 0, 0, 0],  # minimum at the centre: the rim, anywhere on it (all equal)
        [0, 0, 0, 50, 50, 0],  # a plane: the rim at 45 degrees
        [0, 0, 0, 0, 0, 90],  # flat
        [-50, 0, 0, 20, 0, 0],  # parabolic cylinder (det = 0): rim
    ])
    nrm = refl.normals(_ptm_of(cases))
    assert nrm.path[0].tolist() == [0, 1, 2, 2, 2, 3, 2]
    assert nrm.counts == {refl.NORMAL_PATHS[0]: 1, refl.NORMAL_PATHS[1]: 1, refl.NORMAL_PATHS[2]: 4,
                          refl.NORMAL_PATHS[3]: 1}
    for k, a in enumerate(cases.astype(float)):
        lmax, _, _ = _brute_max(a)
        u, v = nrm.maximum[0, k]
        assert _value(a, u, v) >= lmax - 1e-9 * max(1.0, abs(lmax))
    assert np.allclose(nrm.maximum[0, 0], [(-20 * 0 - 2 * -60 * 30) / (4 * 3600), (0 - 2 * -60 * -20) / (4 * 3600)])
    assert np.allclose(nrm.maximum[0, 4], [math.sqrt(0.5)] * 2, atol=1e-9)
    assert nrm.normals[0, 5].tolist() == [0.0, 0.0, 1.0]
    assert np.allclose(np.linalg.norm(nrm.normals, axis=-1), 1.0)


@settings(max_examples=examples(60), deadline=None)
@given(a=st.lists(st.integers(-127, 127), min_size=6, max_size=6))
def test_drawn_polynomials_reach_the_brute_force_maximum(a):
    a = np.array(a, dtype=float)
    nrm = refl.normals(_ptm_of(a[None, :]))
    u, v = nrm.maximum[0, 0]
    assert u * u + v * v <= 1 + 1e-12
    lmax, _, _ = _brute_max(a)
    # 10^5 rim samples miss the true rim maximum by at most |L''| (2 pi / 10^5)^2 / 8
    assert _value(a, u, v) >= lmax - 1e-9 * max(1.0, abs(lmax))
    assert np.all(np.isfinite(nrm.normals))


def test_rgb_ptms_use_the_mean_of_their_channels(rng):
    p = random_ptm(rng, 5, 4, "RGB")
    a = refl.luminance_coefficients(p)
    assert np.allclose(a, p.dequantised().mean(axis=2))
    from ptm._reflectance import _maximum
    point, path = _maximum(a.reshape(-1, 6))
    nrm = refl.normals(p)
    assert np.array_equal(nrm.maximum.reshape(-1, 2), point) and np.array_equal(nrm.path.reshape(-1), path)


def test_degenerate_everywhere_is_nan_free():
    p = ptm.Ptm(np.full((6, 7, 6), 128, np.uint8), np.zeros((6, 7, 3), np.uint8), np.ones(6), np.full(6, 128))
    nrm = refl.normals(p)
    assert np.array_equal(nrm.normals, np.broadcast_to([0.0, 0.0, 1.0], (6, 7, 3)))
    assert nrm.counts["flat"] == 42


def test_normal_map_encoding():
    n = np.array([[[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]])
    assert refl.normal_map_bytes(n).tolist() == [[[128, 128, 255], [255, 128, 128], [0, 128, 128]]]
    assert refl.normal_map_bytes(n, 16)[0, 0].tolist() == [32768, 32768, 65535]
    with pytest.raises(ptm.PtmError, match="8 or 16"):
        refl.normal_map_bytes(n, 12)


def test_synthetic_surface_normals_are_recovered():
    """On the synthetic capture: the fitted PTM's normals and photometric stereo against the
    surface's ground truth (the capture has shadows, specular and noise: neither is exact)."""
    cap, surface = ptm.synth_capture(96, 72, 50, seed=3)
    p = ptm.fit_ptm(cap, "LRGB")
    err_ptm = refl.angular_error(refl.normals(p).normals, surface.normals)
    err_ps = refl.angular_error(refl.photometric_stereo(cap), surface.normals)
    # measured 0.39 and 3.1 degrees (median): photometric stereo fits the Lambertian model the
    # capture was rendered with; the PTM's biquadratic smooths the wedges' edges
    assert np.median(err_ps) < 0.8, np.median(err_ps)
    assert np.median(err_ptm) < 6.0, np.median(err_ptm)
    assert np.median(err_ps) < np.median(err_ptm)


# -- diffuse gain ------------------------------------------------------------------


def test_gain_one_is_the_identity(rng):
    p = random_ptm(rng, 9, 8)
    f = refl.diffuse_gain(p, 1.0)
    assert np.array_equal(f.coeffs, p.dequantised())


@pytest.mark.parametrize("g", [0.5, 2.0, 7.5])
def test_gain_keeps_an_interior_maximum_and_scales_curvature(g):
    a = np.array([[-60, -60, 10, 30, -20, 100], [-40, -70, -20, -10, 25, 60]], dtype=float)
    p = _ptm_of(a)
    before = refl.normals(p)
    assert before.path[0].tolist() == [0, 0]
    f = refl.diffuse_gain(p, g, before)
    assert np.allclose(f.coeffs[..., :3], g * a[None, :, :3])
    after = refl.normals(ptm.Ptm(p.coeffs, p.rgb, p.scale, p.bias))  # the operation does not touch p
    assert np.array_equal(after.normals, before.normals)
    # the maximum of the transformed polynomial, found afresh, is where it was
    from ptm._reflectance import _maximum
    point, path = _maximum(f.coeffs.reshape(-1, 6))
    assert path.tolist() == [0, 0] and np.allclose(point, before.maximum.reshape(-1, 2), atol=1e-12)
    # and L keeps its value there
    for k in range(2):
        u, v = before.maximum[0, k]
        assert _value(f.coeffs[0, k], u, v) == pytest.approx(_value(a[k], u, v), rel=1e-12)


@pytest.mark.parametrize("g", [0, -1, 101, float("nan"), float("inf")])
def test_gain_outside_its_range_is_refused(rng, g):
    with pytest.raises(ptm.PtmError, match="diffuse gain") as e:
        refl.diffuse_gain(random_ptm(rng), g)
    assert e.value.field == "diffuse_gain"


def test_gain_requantised_clips_nothing(rng):
    p = random_ptm(rng, 12, 10)
    f = refl.diffuse_gain(p, 3.0)
    q = refl.diffuse_gain_ptm(p, 3.0)
    err = np.abs(q.dequantised() - f.coeffs)
    assert np.all(err <= q.scale / 2 * (1 + 1e-9))


# -- specular -----------------------------------------------------------------------


def test_specular_without_highlight_is_the_relight(rng):
    p = random_ptm(rng, 10, 9)
    for light in [(0.3, -0.2), (0.0, 0.0)]:
        assert np.array_equal(refl.specular(p, light, 1.0, 0.0, 10), ptm.relight(p, light).image)


def test_specular_highlight_peaks_where_n_meets_h():
    """A flat-topped dome: the highlight is brightest where the normal is the half vector."""
    a = np.array([[-60, -60, 0, 60 * 2 * u, 60 * 2 * v, 0] for u, v in [(0.0, 0.0), (0.3, 0.0), (0.6, 0.0)]])
    p = _ptm_of(np.round(a))
    out = refl.specular(p, (0.6, 0.0), 0.0, 1.0, 50)
    # light at lu = 0.6: H is tilted half way, toward lu ~ 0.32
    assert int(np.argmax(out[0, :, 0])) == 1
    assert out[0, 1, 0] > 200


def test_light_outside_the_disk_is_taken_to_its_rim():
    assert np.allclose(refl.light_vector(3.0, 4.0), [0.6, 0.8, 0.0])
    assert np.allclose(refl.light_vector(0.6, 0.0), [0.6, 0.0, 0.8])


@pytest.mark.parametrize("kd, ks, n", [(-1, 0, 10), (1, -0.5, 10), (1, 1, 0), (1, 1, float("nan")), (101, 0, 1)])
def test_specular_parameters_are_checked(rng, kd, ks, n):
    with pytest.raises(ptm.PtmError) as e:
        refl.specular(random_ptm(rng), (0, 0), kd, ks, n)
    assert e.value.field == "specular"
