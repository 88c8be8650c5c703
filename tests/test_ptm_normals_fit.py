"""Normals fitted to a PTM's samples over the hemisphere: least squares and its robust variant
(ptm._normals_fit)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import ptm
from ptm import _normals_fit as nf
from ptm._errors import PtmError
from tests.helpers import random_ptm


def _ptm_of(raw: np.ndarray, scale) -> ptm.Ptm:
    """An LRGB PTM (1, k) whose dequantised coefficients are exactly ``raw * scale``, raw (k, 6) in -128..127."""
    k = raw.shape[0]
    coeffs = (np.asarray(raw, dtype=np.int64) + 128).astype(np.uint8).reshape(1, k, 6)
    return ptm.Ptm(coeffs, np.full((1, k, 3), 200, np.uint8), np.asarray(scale, dtype=np.float64), np.full(6, 128))


def _quadruples(limit: int = 40) -> np.ndarray:
    """Integer (x, y, z) with x^2 + y^2 + z^2 a perfect square d^2 <= limit^2, z > 0, every sign of x, y:
    rho N with N an exact rational unit vector, tilts from 0 to about 80 degrees."""
    out = set()
    for x, y, z in itertools.product(range(limit), range(limit), range(1, limit)):
        d = math.isqrt(x * x + y * y + z * z)
        if d * d == x * x + y * y + z * z and d <= limit:
            for sx, sy in itertools.product((1, -1), repeat=2):
                out.add((sx * x, sy * y, z))
    return np.array(sorted(out), dtype=np.int64)


def _lambertian_ptm(g: np.ndarray, c: float) -> ptm.Ptm:
    """L = g . (lu, lv, 1 - c r^2): a0 = a1 = -c g_z (raw -g_z, scale c), a2 = 0, a3 = g_x, a4 = g_y,
    a5 = g_z, all exact; 1 - c r^2 stands for sqrt(1 - r^2) (the 'small term' is radial)."""
    raw = np.zeros((len(g), 6), np.int64)
    raw[:, 0] = raw[:, 1] = -g[:, 2]
    raw[:, 3:6] = g
    assert np.abs(raw).max() <= 127
    return _ptm_of(raw, [c, c, 1, 1, 1, 1])


@pytest.mark.parametrize("c", [0.5, 0.75, 1.0])
def test_lstsq_on_an_analytic_lambertian_ptm(c):
    """L(l) = rho (nx lu + ny lv + nz q(r)), q(r) = 1 - c r^2 in place of z = sqrt(1 - r^2).

    Derivation: the default light set is rings of >= 3 equally spaced azimuths, so sum lu z = sum lv z =
    sum lu lv = 0 and sum lu^2 = sum lv^2 over it; the normal equations are diagonal and the fit is
    g = rho (nx, ny, kappa nz) exactly, kappa = sum z_k q(r_k) / sum z_k^2. The azimuth is exact and
    tan(tilt') = tan(tilt) / kappa, so the angular error is at most
    |atan(1 / sqrt(kappa)) - atan(sqrt(kappa))|, attained at tan(tilt) = sqrt(kappa)."""
    g = _quadruples(40)
    d = nf.hemisphere_lights()
    z = d[:, 2]
    kappa = float((z * (1 - c * (1 - z * z))).sum() / (z * z).sum())
    bound = math.degrees(abs(math.atan(1 / math.sqrt(kappa)) - math.atan(math.sqrt(kappa))))
    n = nf.normals_lstsq(_lambertian_ptm(g, c))[0]
    truth = g / np.linalg.norm(g, axis=1, keepdims=True)
    predicted = g * np.array([1.0, 1.0, kappa])
    predicted /= np.linalg.norm(predicted, axis=1, keepdims=True)
    assert np.abs(n - predicted).max() < 1e-12
    err = ptm.angular_error(n, truth)
    assert err.max() <= bound + 1e-9
    assert err.max() >= 0.97 * bound  # tight: the quadruples include tilts near atan(sqrt(kappa))
    # c = 0.75 is near the best quadratic for the default set: within 2 degrees for every tilt
    if c == 0.75:
        assert bound < 2.0


def test_lstsq_is_one_matrix_and_scale_free():
    """normals_lstsq is G = pinv(Lmat) T applied per texel: the same as solving each texel's samples, and
    scaling the PTM (rho) does not move the normal; a light set of our own is used when given."""
    g = _quadruples(20)
    p = _lambertian_ptm(g, 0.75)
    d = nf.hemisphere_lights(20.0, 4)
    a = ptm.luminance_coefficients(p).reshape(-1, 6)
    samples = a @ ptm.light_terms(d[:, 0], d[:, 1]).T
    per_texel = np.array([np.linalg.lstsq(d, s, rcond=None)[0] for s in samples])
    per_texel /= np.linalg.norm(per_texel, axis=1, keepdims=True)
    assert np.abs(nf.normals_lstsq(p, d)[0] - per_texel).max() < 1e-12
    assert np.abs(nf.fit_samples(samples, d, robust=False) - per_texel).max() < 1e-12
    scaled = p.replace(scale=p.scale * 3.0)
    assert np.abs(nf.normals_lstsq(scaled, d) - nf.normals_lstsq(p, d)).max() < 1e-12
    assert nf.lambertian_matrix(d).shape == (3, 6)


def test_default_lights_are_the_documented_rings():
    d = nf.hemisphere_lights()
    assert d.shape == (80, 3)
    assert np.abs(np.linalg.norm(d, axis=1) - 1).max() < 1e-15
    el = np.degrees(np.arcsin(d[:, 2]))
    assert el.min() == pytest.approx(15.0) and el.max() == pytest.approx(90.0)
    sums = [d[:, 0].sum(), d[:, 1].sum(), (d[:, 0] * d[:, 1]).sum(), (d[:, 0] * d[:, 2]).sum(),
            (d[:, 1] * d[:, 2]).sum(), (d[:, 0] ** 2 - d[:, 1] ** 2).sum()]
    assert np.abs(sums).max() < 1e-12
    rings = np.round(el[1:]).astype(int)  # the zenith first, then 6, 12, 17, 21, 23 at 75 .. 15 degrees
    assert el[0] == pytest.approx(90.0)
    assert [int((rings == e).sum()) for e in (75, 60, 45, 30, 15)] == [6, 12, 17, 21, 23]


@pytest.mark.parametrize("kind", ["LRGB", "RGB"])
def test_every_method_gives_unit_finite_normals(kind, fitted, rng):
    for p in (fitted[kind], random_ptm(rng, 9, 11, kind)):
        for method in nf.NORMAL_METHODS:
            n = nf.normals_by(p, method)
            assert n.shape == (p.height, p.width, 3) and n.dtype == np.float64, method
            assert np.all(np.isfinite(n)), method
            assert np.abs(np.linalg.norm(n, axis=2) - 1).max() < 1e-12, method
            assert n[..., 2].min() >= 0.0, method


def test_seed_method_is_ptm_normals(fitted):
    p = fitted["LRGB"]
    assert np.array_equal(nf.normals_by(p, "seed"), ptm.normals(p).normals)
    assert np.array_equal(nf.normals_by(p, "lstsq"), nf.normals_lstsq(p))
    assert np.array_equal(nf.normals_by(p, "robust"), nf.normals_robust(p))


def test_robust_beats_seed_and_lstsq_on_the_synthetic_truth(synthetic, fitted):
    """The 96x72 synthetic capture (seed 0), LRGB, against its ground truth. Measured (mean / median / p95
    degrees): seed 4.14 / 2.90 / 12.8, lstsq 1.43 / 0.37 / 7.76, robust 1.06 / 0.23 / 7.54; photometric
    stereo from the photographs 0.63 / 0.26 / 2.5."""
    truth = synthetic[1].normals
    err = {m: ptm.angular_error(nf.normals_by(fitted["LRGB"], m), truth).ravel() for m in nf.NORMAL_METHODS}
    mean = {m: e.mean() for m, e in err.items()}
    med = {m: np.median(e) for m, e in err.items()}
    p95 = {m: np.percentile(e, 95) for m, e in err.items()}
    assert mean["robust"] < 0.85 * mean["lstsq"] and mean["lstsq"] < 0.5 * mean["seed"], mean
    assert med["robust"] < 0.8 * med["lstsq"] and med["lstsq"] < 0.2 * med["seed"], med
    assert p95["robust"] <= p95["lstsq"] < 0.7 * p95["seed"], p95
    assert mean["robust"] < 1.3 and p95["robust"] < 8.5, (mean, p95)


def test_a_ptm_fitted_to_a_clamped_lambertian_capture():
    """Normals of tilt 0..70 degrees in 8 azimuths photographed as 200 max(0, N . l) (no ambient, shadow
    or highlight) under the synthetic dome's 50 lights, fitted and quantised to 8 bits. The biquadratic
    cannot hold the clamp: least squares over the hemisphere tilts steep normals toward the viewer
    (measured 16.6 degrees at 60), the terminator test removes most of it (measured at most 2.93 up to
    60 degrees, 5.5 at 70; without it, min_cos = -1, 7.7)."""
    lights = ptm.dome_lights(50, 0)
    tilt, az = np.meshgrid(np.radians(np.arange(0, 75, 5)), np.radians(np.arange(0, 360, 45)), indexing="ij")
    normals = np.stack([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), np.cos(tilt)], axis=-1)
    shade = 200.0 * np.clip(np.einsum("hwc,kc->khw", normals, lights.directions), 0.0, None)
    p = ptm.quantise(ptm.fit(np.repeat(shade[..., None], 3, axis=3), lights))
    upto60 = np.degrees(tilt[:, 0]) <= 60
    robust = ptm.angular_error(nf.normals_robust(p), normals).max(axis=1)
    lstsq = ptm.angular_error(nf.normals_lstsq(p), normals).max(axis=1)
    assert robust[upto60].max() < 3.5 and robust.max() < 6.5, robust
    assert lstsq[upto60].max() > 15.0, lstsq
    assert lstsq[np.degrees(tilt[:, 0]) <= 15].max() < 1.0, lstsq  # near-flat texels: both close
    assert (robust[upto60] <= lstsq[upto60] + 0.5).all()


def _half_shadowed(ambient: float):
    """Samples of rho max(0, N . l) + ambient at the default lights, for normals of tilt 0..40 degrees in
    every direction, with every light on the -x side (lu < 0) cast into shadow: L = 0 there."""
    d = nf.hemisphere_lights()
    normals = []
    for tilt, az in itertools.product(range(0, 45, 5), range(0, 360, 30)):
        t, a = math.radians(tilt), math.radians(az)
        normals.append([math.sin(t) * math.cos(a), math.sin(t) * math.sin(a), math.cos(t)])
    normals = np.array(normals)
    v = 100.0 * np.clip(normals @ d.T, 0.0, None) + ambient
    v[:, d[:, 0] < 0] = 0.0
    return d, normals, v


def test_robust_recovers_a_half_shadowed_texel_where_lstsq_is_biased():
    """Without ambient light every sample the robust fit keeps is exactly rho N . l (it drops the zeros,
    the bottom 10% of the range, and keeps >= 6 lit samples), so N comes back exactly; least squares
    takes the zeros as light and tilts the normals toward +x (measured: 6.4 to 59 degrees, median 37)."""
    d, normals, v = _half_shadowed(0.0)
    robust = nf.fit_samples(v, d)
    plain = nf.fit_samples(v, d, robust=False)
    assert np.abs(robust - normals).max() < 1e-12
    plain_err = ptm.angular_error(plain, normals)
    assert plain_err.min() > 5.0 and np.median(plain_err) > 30.0
    # an ambient 5% of rho biases the Lambertian model itself (it has no constant term): by under 3 degrees
    # (measured 2.86); least squares as before
    d, normals, v = _half_shadowed(5.0)
    assert ptm.angular_error(nf.fit_samples(v, d), normals).max() < 3.0
    assert np.median(ptm.angular_error(nf.fit_samples(v, d, robust=False), normals)) > 30.0
    # without the shadow step the terminator iteration keeps the zeros and runs away (median 81 degrees)
    assert np.median(ptm.angular_error(nf.fit_samples(v, d, shadow=0.0), normals)) > 45.0


def test_robust_drops_a_highlight():
    """A Lambertian texel with a highlight (+60% of rho on the lights within 20 degrees of the mirror
    direction of the viewer) is recovered exactly by the robust fit; least squares leans toward it."""
    d = nf.hemisphere_lights()
    n = np.array([[math.sin(0.5), 0.0, math.cos(0.5)]])
    mirror = 2 * n[0, 2] * n[0] - np.array([0.0, 0.0, 1.0])
    v = 100.0 * np.clip(n @ d.T, 0.0, None)
    v[0, d @ mirror > math.cos(math.radians(20))] += 60.0
    assert np.abs(nf.fit_samples(v, d) - n).max() < 1e-12
    assert ptm.angular_error(nf.fit_samples(v, d, robust=False), n).max() > 2.0  # measured 2.6


def test_fallbacks():
    """g_z <= 0: the grazing (g_x, g_y, 0) / |.|; g = 0, or g_z <= 0 with nothing sideways: (0, 0, 1).
    A robust fit that keeps too few samples keeps the plain fit."""
    raw = np.array([
        [8, 8, 0, 0, 0, -8],  # L = -(1 - r^2): g straight down
        [8, 8, 0, 40, 0, -8],  # the same and strongly toward +x: grazing +x
        [0, 0, 0, 0, 0, 0],  # flat zero
    ])
    p = _ptm_of(raw, np.ones(6))
    for n in (nf.normals_lstsq(p)[0], nf.normals_robust(p)[0]):
        assert np.allclose(n, [[0, 0, 1], [1, 0, 0], [0, 0, 1]], atol=1e-12)
    d = nf.hemisphere_lights()
    v = np.zeros((1, len(d)))
    v[0, :2] = 50.0  # two lit samples: the robust fit cannot run, the plain one stands
    assert np.array_equal(nf.fit_samples(v, d), nf.fit_samples(v, d, robust=False))


def test_unknown_method_names_the_methods(fitted):
    with pytest.raises(PtmError) as e:
        nf.normals_by(fitted["LRGB"], "maximum")
    assert e.value.field == "method"
    assert "'maximum'" in str(e.value)
    for m in nf.NORMAL_METHODS:
        assert m in str(e.value)
    assert nf.NORMAL_METHODS == ("seed", "lstsq", "robust")


@pytest.mark.parametrize("lights, match", [
    (np.array([[0.0, 0.0, 1.0], [0.5, 0.0, 0.8]]), "k >= 3"),
    (np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]), "above the horizon"),
    (np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 2.0], [0.0, 0.0, 0.5]]), "span"),
    (np.array([[0.0, 0.0, 1.0], [np.nan, 0.0, 1.0], [0.0, 1.0, 1.0]]), "finite"),
])
def test_bad_lights_are_refused(lights, match, fitted):
    with pytest.raises(PtmError, match=match):
        nf.normals_lstsq(fitted["LRGB"], lights)


@pytest.mark.parametrize("kw, field", [
    ({"shadow": 1.0}, "shadow"), ({"min_cos": 1.0}, "min_cos"), ({"highlight": 0.0}, "highlight"),
    ({"iterations": -1}, "iterations"), ({"min_samples": 2}, "min_samples"),
])
def test_bad_robust_parameters_are_refused(kw, field, fitted):
    with pytest.raises(PtmError) as e:
        nf.normals_robust(fitted["LRGB"], **kw)
    assert e.value.field == field


def test_robust_is_nearer_photometric_stereo_than_the_seed_on_the_real_capture():
    """docs/reflectance.md's real column (240 photographs, 64x43): against photometric stereo from the photographs,
    robust 3.42 / 1.63 / 12.3 degrees, lstsq 6.58 / 5.56 / 16.3, the seed 9.93 / 5.83 / 41.1 (mean / median / p95)."""
    from tests.helpers import require_real_capture
    capture = ptm.load_capture(require_real_capture())
    p = ptm.fit_ptm(capture)
    ps = ptm.photometric_stereo(capture)
    err = {m: ptm.angular_error(nf.normals_by(p, m), ps) for m in nf.NORMAL_METHODS}
    stats = {m: (e.mean(), np.median(e), np.percentile(e, 95)) for m, e in err.items()}
    assert stats["robust"][0] < 4.0 and stats["robust"][2] < 13.5, stats
    for i in range(3):
        assert stats["robust"][i] < stats["lstsq"][i] < stats["seed"][i], (i, stats)
    assert stats["seed"][2] > 3 * stats["robust"][2]  # the rim texels: grazing normals
