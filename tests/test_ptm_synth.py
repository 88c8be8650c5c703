import hashlib

import numpy as np
import pytest

import ptm


def _digest(directory):
    return {p.relative_to(directory).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(directory.rglob("*")) if p.is_file()}


def test_same_seed_same_bytes_other_seed_differs(tmp_path):
    a = ptm.write_capture(ptm.synth_capture(48, 32, 20, seed=4)[0], tmp_path / "a").parent
    b = ptm.write_capture(ptm.synth_capture(48, 32, 20, seed=4)[0], tmp_path / "b").parent
    c = ptm.write_capture(ptm.synth_capture(48, 32, 20, seed=5)[0], tmp_path / "c").parent
    assert _digest(a) == _digest(b)
    assert _digest(a) != _digest(c)
    assert len(_digest(a)) == 22  # 20 images, the .lp and the output marker
    assert (a / ptm.OUTPUT_MARKER).exists()


def test_dome_has_rings_down_to_grazing():
    ls = ptm.dome_lights(50)
    assert len(ls) == 50
    assert np.allclose(np.linalg.norm(ls.directions, axis=1), 1)
    elev = np.degrees(np.arcsin(ls.directions[:, 2]))
    assert elev.max() == pytest.approx(90) and elev.min() < 10
    assert len(np.unique(np.round(elev, 6))) == 6  # zenith and five rings


def test_capture_has_shadows_and_detail(synthetic):
    capture, surface = synthetic
    grazing = int(np.argmin(capture.lights.directions[:, 2]))
    lit = ptm.shadow_mask(surface.height, capture.lights.directions[grazing])
    assert 0.01 < 1 - lit.mean() < 0.5  # cast shadows exist at grazing light
    overhead = capture.images[0].astype(float)
    assert 100 < overhead.mean() < 230 and overhead.std() > 5


def test_written_capture_loads_back(tmp_path, synthetic):
    capture, _ = synthetic
    lp = ptm.write_capture(capture, tmp_path / "cap")
    back = ptm.load_capture(lp)
    assert np.array_equal(back.images, capture.images)
    assert np.allclose(back.lights.directions, capture.lights.directions, atol=1e-8)


def _lights_with_ties():
    """Directions whose steps land on rounding ties (k d_x = 0.5, 1.5, ...), axis-aligned and
    diagonal ones, grazing and steep, and the zenith."""
    out = []
    for dxy in [(0.5, np.sqrt(3) / 2), (1.0, 0.0), (0.0, -1.0), (np.sqrt(0.5), np.sqrt(0.5)), (-0.5, -np.sqrt(3) / 2),
                (0.6, 0.8), (-0.28, 0.96)]:
        for elev in (3.0, 9.0, 40.0):
            z = np.sin(np.radians(elev))
            out.append(np.array([dxy[0] * np.cos(np.radians(elev)), dxy[1] * np.cos(np.radians(elev)), z]))
    out.append(np.array([0.0, 0.0, 1.0]))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("size,seed", [((256, 192), 0), ((61, 37), 3), ((40, 90), 8)])
def test_shadow_mask_equals_every_step_of_every_march(size, seed):
    from tests.oracle.shadow_march import shadow_mask_every_step

    surface = ptm.synth_surface(*size, seed=seed)
    lights = list(ptm.dome_lights(50, seed).directions) + _lights_with_ties()
    rng = np.random.default_rng(seed)
    rough = rng.normal(0, 3, surface.height.shape)  # a rougher field: more shadow edges
    for hmap in (surface.height, rough, np.zeros_like(rough)):
        for light in lights:
            assert np.array_equal(ptm.shadow_mask(hmap, light), shadow_mask_every_step(hmap, light)), light


def test_default_capture_bytes_unchanged():
    """The pixels of the embedded default capture, and of the report's quick one, as the first
    implementation (full-image wedges, every march step, one core) made them: digests recorded
    from it before the shadow test was pruned and the rendering spread over the cores."""
    import hashlib

    for (w, h), digest in [((256, 192), "89e05426b5a3270ce99b3c2c3dbf8342016766f22af48b2e7ce4b802600cfa0a"),
                           ((128, 96), "777ec095a11fc500dc259ad31f4eee760939080feec418a3b266f0b69b077b8c")]:
        capture, _ = ptm.synth_capture(w, h, 50, 0)
        assert hashlib.sha256(capture.images.tobytes()).hexdigest() == digest


def test_rendering_does_not_depend_on_the_number_of_cores(monkeypatch):
    lights = ptm.dome_lights(12, 2)
    surface = ptm.synth_surface(70, 50, 2)
    many = ptm.render_capture(surface, lights, 2)
    monkeypatch.setattr("os.cpu_count", lambda: 1)
    assert np.array_equal(ptm.render_capture(surface, lights, 2), many)
    monkeypatch.setattr("os.cpu_count", lambda: 7)
    assert np.array_equal(ptm.render_capture(surface, lights, 2), many)


def test_shadow_mask_lights_below_the_horizon_and_bad_heights():
    """Lights below the horizon (an .lp file may hold z < 0) take the same test; heights or
    lights that are not finite are refused by name (a NaN made every bound test false)."""
    from tests.oracle.shadow_march import shadow_mask_every_step

    rng = np.random.default_rng(21)
    for _ in range(40):
        h = rng.normal(0, 4, (int(rng.integers(1, 30)), int(rng.integers(1, 30))))
        az, elev = rng.uniform(0, 2 * np.pi), np.radians(rng.uniform(-30, -0.5))
        light = np.array([np.cos(az) * np.cos(elev), np.sin(az) * np.cos(elev), np.sin(elev)])
        assert np.array_equal(ptm.shadow_mask(h, light), shadow_mask_every_step(h, light))
    bad = np.zeros((4, 10))
    bad[0, 9] = np.nan
    with pytest.raises(ptm.PtmError, match="non-finite"):
        ptm.shadow_mask(bad, np.array([1.0, 0.0, 0.01]))
    with pytest.raises(ptm.PtmError, match="non-finite"):
        ptm.shadow_mask(np.zeros((4, 4)), np.array([np.inf, 0.0, 0.5]))


@pytest.mark.parametrize("shape", [(1, 1), (1, 7), (6, 1), (5, 9), (9, 4)])
def test_clamped_shifts_and_dilation_against_index_arithmetic(shape):
    """The shadow bound's building blocks, written with slices and broadcast edges, against the
    definition written with clipped indices, for every shift up to two past each side."""
    from ptm import _synth

    h, w = shape
    rng = np.random.default_rng(h * 31 + w)
    a = rng.normal(size=shape).astype(np.float32)
    rows, cols = np.arange(h)[:, None], np.arange(w)[None, :]
    for dr in range(-h - 2, h + 3):
        for dc in range(-w - 2, w + 3):
            want = a[np.clip(rows + dr, 0, h - 1), np.clip(cols + dc, 0, w - 1)]
            assert np.array_equal(_synth._shift_clamped(a, dr, dc), want), (dr, dc)
            f = rng.normal(size=shape).astype(np.float32)
            expect = np.maximum(f, want)
            _synth._shift_into(f, a, dr, dc, np.maximum)
            assert np.array_equal(f, expect), (dr, dc)
    neighbours = [a[np.clip(rows + i, 0, h - 1), np.clip(cols + j, 0, w - 1)] for i in (-1, 0, 1) for j in (-1, 0, 1)]
    assert np.array_equal(_synth._dilate1(a), np.max(neighbours, axis=0))
