"""Fitting: known polynomials come back, the quantiser keeps its half-step promise, real data fits."""

import numpy as np
import pytest

import ptm


def _known_rgb_capture(rng, h=6, w=5):
    lights = ptm.dome_lights(40, seed=3)
    coeffs = rng.uniform(-60, 60, (h, w, 3, 6))
    coeffs[..., 5] += 150
    m = ptm.light_terms(lights.lu, lights.lv)  # (N, 6)
    images = np.einsum("hwck,nk->nhwc", coeffs, m)
    return images, lights, coeffs


def test_rgb_fit_recovers_known_polynomials(rng):
    images, lights, coeffs = _known_rgb_capture(rng)
    f = ptm.fit(images, lights, "RGB")
    assert f.kind == "RGB"
    assert np.max(np.abs(f.coeffs - coeffs)) < 1e-9


def test_lrgb_fit_reproduces_colour_times_luminance(rng):
    lights = ptm.dome_lights(40, seed=3)
    lum = rng.uniform(-40, 40, (6, 5, 6))
    lum[..., 5] = rng.uniform(80, 200, (6, 5))
    colour = rng.uniform(0.3, 1.0, (6, 5, 3))
    y = lum @ ptm.light_terms(lights.lu, lights.lv).T  # (h, w, N)
    images = np.moveaxis(colour[..., None] * y[:, :, None, :], -1, 0)  # (N, h, w, 3)
    f = ptm.fit(images, lights, "LRGB")
    recon = np.einsum("hwc,hwk,nk->nhwc", f.rgb, f.coeffs, ptm.light_terms(lights.lu, lights.lv)) / 255
    assert np.max(np.abs(recon - images)) < 1e-9
    # The convention: L(0, 0) = 255 where the colour stays inside 0..255 and no light
    # makes the texel more than twice as bright as overhead ...
    y0 = lum[..., 5] * colour.mean(axis=2)
    ymax = (colour.mean(axis=2)[..., None] * y).max(axis=-1)
    inside = (f.rgb.max(axis=2) < 255 - 1e-9) & (y0 > 1) & (y0 >= ymax / 2)
    assert inside.any() and np.allclose(f.coeffs[..., 5][inside], 255)
    # ... and L stays within 510 under every capture light.
    lum_at_lights = f.coeffs @ ptm.light_terms(lights.lu, lights.lv).T
    assert lum_at_lights.max() <= 510 + 1e-6


@pytest.mark.parametrize("pow2", [False, True])
def test_quantiser_within_half_a_step(rng, pow2):
    images, lights, _ = _known_rgb_capture(rng, 9, 11)
    f = ptm.fit(images, lights, "RGB")
    p = ptm.quantise(f, pow2_scale=pow2)
    err = np.abs(p.dequantised() - f.coeffs)
    assert np.all(err <= p.scale / 2 * (1 + 1e-9))
    # Not vacuous: rounding really is to the nearest step, errors spread up to half.
    assert np.max(err / p.scale) > 0.4
    if pow2:
        assert np.all(np.log2(p.scale) == np.round(np.log2(p.scale)))


def test_quantiser_tight_range_uses_the_whole_byte(rng):
    images, lights, _ = _known_rgb_capture(rng, 9, 11)
    p = ptm.quantise(ptm.fit(images, lights, "RGB"), include_zero=False)
    flat = p.coeffs.reshape(-1, 6)
    assert flat.min(axis=0).tolist() == [0] * 6 and flat.max(axis=0).tolist() == [255] * 6


def test_quantiser_default_keeps_biases_in_a_byte(rng):
    images, lights, coeffs = _known_rgb_capture(rng, 9, 11)  # a5 is all positive: its tight bias is negative
    f = ptm.fit(images, lights, "RGB")
    assert ptm.quantise(f, include_zero=False).bias[5] < 0
    p = ptm.quantise(f)
    assert all(0 <= b <= 255 for b in p.bias)
    assert np.all(np.abs(p.dequantised() - f.coeffs) <= p.scale / 2 * (1 + 1e-9))


@pytest.mark.parametrize("value", [0.0, 255.0, -3.5])
def test_constant_plane(value):
    c = np.zeros((3, 4, 6))
    c[..., 2] = value
    c[..., 0] = np.linspace(0, 1, 12).reshape(3, 4)
    p = ptm.quantise(ptm.FloatPtm(c, np.full((3, 4, 3), 100.0)))
    assert np.all(np.isfinite(p.scale))
    assert np.allclose(p.dequantised()[..., 2], value, rtol=1e-12, atol=0)


def test_bands_and_memmap_give_the_same_fit(synthetic, tmp_path):
    capture, _ = synthetic
    whole = ptm.fit(capture.images, capture.lights)
    banded = ptm.fit(capture.images, capture.lights, band_rows=7)
    assert np.allclose(whole.coeffs, banded.coeffs, rtol=1e-12, atol=1e-9)
    lp = ptm.write_capture(capture, tmp_path / "cap")
    mapped = ptm.load_capture(lp, memmap_above=0)
    assert isinstance(mapped.images, np.memmap)
    assert np.array_equal(np.asarray(mapped.images), capture.images)  # PNG is lossless


def test_too_few_lights():
    ls = ptm.LightSet(np.tile([[0.0, 0.0, 1.0]], (5, 1)))
    with pytest.raises(ptm.PtmError, match="at least 6"):
        ptm.fit(np.zeros((5, 2, 2, 3), np.uint8), ls)


def test_rank_deficient_lights_name_the_condition_number():
    az = np.linspace(0, np.pi, 12)
    dirs = np.stack([0.5 * np.cos(az), np.zeros_like(az), np.ones_like(az)], axis=1)  # all on lv = 0
    ls = ptm.LightSet(dirs / np.linalg.norm(dirs, axis=1, keepdims=True))
    with pytest.raises(ptm.PtmError, match="condition number") as e:
        ptm.fit(np.zeros((12, 2, 2, 3), np.uint8), ls)
    assert e.value.field == "lights"


def test_real_capture_fit_is_the_least_squares_optimum(real_capture):
    """loewenkopf_klein, 240 lights, properties instead of a measured PSNR: on 300 drawn texels the
    RGB fit equals numpy's lstsq solution of the same 240 equations (an independent solver), its
    residual is orthogonal to the six light terms, and it explains the data no worse than the
    per-texel mean (the constant model nested in the biquadratic); the 8-bit PTM then stays within
    the half-step bound of the float fit under every capture light."""
    images, lights = real_capture.images, real_capture.lights
    f = ptm.fit(images, lights, "RGB")
    a = ptm.light_terms(lights.lu, lights.lv)  # (240, 6)
    rng = np.random.default_rng(11)
    h, w = images.shape[1:3]
    ys, xs = rng.integers(0, h, 300), rng.integers(0, w, 300)
    obs = np.asarray(images[:, ys, xs, :], dtype=np.float64)  # (240, 300, 3)
    for c in range(3):
        want, *_ = np.linalg.lstsq(a, obs[:, :, c], rcond=None)  # (6, 300)
        got = f.coeffs[ys, xs, c, :].T
        assert np.allclose(got, want, rtol=1e-9, atol=1e-7)
        residual = obs[:, :, c] - a @ got
        assert np.max(np.abs(a.T @ residual)) < 1e-6 * np.max(np.abs(a.T @ obs[:, :, c]))
        flat = obs[:, :, c] - obs[:, :, c].mean(axis=0)
        assert np.all((residual ** 2).sum(axis=0) <= (flat ** 2).sum(axis=0) * (1 + 1e-12))
    p = ptm.quantise(f)
    for lu, lv in zip(lights.lu[::24], lights.lv[::24]):
        bound = (p.scale / 2 * np.abs(ptm.light_terms(lu, lv))).sum() * (1 + 1e-9)
        l8 = ptm.relight(p, (lu, lv)).luminance
        assert np.max(np.abs(l8 - ptm.evaluate_polynomial(f.coeffs, lu, lv))) <= bound


def test_fit_memory_is_bounded_by_a_band_not_the_capture():
    """50 images of 512x256: in float64 the capture would be 157 MB; the fit must not hold it."""
    import tracemalloc

    lights = ptm.dome_lights(50)
    images = np.random.default_rng(0).integers(0, 256, (50, 256, 512, 3), dtype=np.uint8)
    tracemalloc.start()
    try:
        f = ptm.fit(images, lights, "LRGB", band_rows=8)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    output = f.coeffs.nbytes + f.rgb.nbytes  # 9.4 MB
    band = 50 * 8 * 512 * 3 * 8  # 4.9 MB of float64 images
    assert peak < output + 4 * band, peak
    assert peak < images.size * 8 / 4
