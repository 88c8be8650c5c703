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
