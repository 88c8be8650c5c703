"""Bump maps as PTMs (ptm._bump): the table's fit, the lookup, height maps, refusals."""

from __future__ import annotations

import numpy as np
import pytest

import ptm
from ptm import _bump as B
from ptmsim.cli import main


def test_the_lights_cover_the_hemisphere():
    lights = B.bump_lights()
    assert np.allclose(np.linalg.norm(lights, axis=1), 1) and np.all(lights[:, 2] > 0)
    assert lights.shape[0] > 900 and lights[:, 2].min() < 0.1  # down to 5 degrees


def test_a_texel_is_its_table_entry():
    rng = np.random.default_rng(0)
    nb = ptm.normal_map_bytes(B.normals_from_height(rng.normal(0, 2, (12, 10))))
    table = B.bump_table()
    p = B.bump_ptm(nb)
    want = table[nb[..., 0], nb[..., 1]]
    assert np.all(np.abs(p.dequantised() - want) <= p.scale / 2 * (1 + 1e-9))  # quantise's half a step
    assert np.all(p.rgb == 255)


def test_table_entries_are_the_least_squares_fit():
    """Each entry is the least-squares biquadratic of its normal's shading over the lights, computed
    here independently (numpy's lstsq on the six light terms): and a flat map's fit errs as a
    biquadratic must on a clamped cosine over the whole hemisphere (31 grey levels overhead, 14 on
    average: measured, and printed by bump2ptm)."""
    lights = B.bump_lights()
    m = np.stack([lights[:, 0] ** 2, lights[:, 1] ** 2, lights[:, 0] * lights[:, 1], lights[:, 0], lights[:, 1],
                  np.ones(len(lights))], axis=1)
    table = B.bump_table()
    for xb, yb in [(128, 128), (200, 90), (30, 240), (255, 128)]:
        nx, ny = xb * 2 / 255 - 1, yb * 2 / 255 - 1  # the x and y bytes' normal, z implied (docs/bumpmaps.md)
        v = np.array([nx, ny, np.sqrt(max(0.0, 1 - nx * nx - ny * ny))])
        shading = np.array([B.shade(v / np.linalg.norm(v), l) for l in lights])
        want = np.linalg.lstsq(m, shading, rcond=None)[0]
        assert np.allclose(table[xb, yb], want, rtol=1e-9, atol=1e-7), (xb, yb)
    nb = np.full((4, 4, 3), [128, 128, 255], np.uint8)
    p = B.bump_ptm(nb)
    n = B.normals_from_bytes(nb)
    err = np.array([float(ptm.relight(p, (l[0], l[1])).luminance[0, 0]) - float(B.shade(n, l)[0, 0]) for l in lights])
    assert 10 < np.abs(err).mean() < 20 and np.abs(err).max() < 40


def test_specular_adds_a_highlight_where_n_meets_h():
    nb = np.full((2, 2, 3), [128, 128, 255], np.uint8)
    plain, shiny = B.bump_ptm(nb), B.bump_ptm(nb, specular=20)
    assert ptm.relight(shiny, (0, 0)).luminance[0, 0] > ptm.relight(plain, (0, 0)).luminance[0, 0] + 100


def test_height_maps_slope_the_right_way():
    h = np.tile(np.arange(8.0), (6, 1))  # rises to the right
    n = B.normals_from_height(h)
    assert np.all(n[..., 0] < 0) and np.allclose(n[..., 1], 0)  # facing left, against the rise
    v = np.tile(np.arange(6.0)[:, None], (1, 8))  # rises down the image: y (up) falls
    assert np.all(B.normals_from_height(v)[..., 1] > 0)


def test_refusals():
    with pytest.raises(ptm.PtmError, match="8-bit RGB") as e:
        B.bump_ptm(np.zeros((2, 2), np.uint8))
    assert e.value.field == "normal map"
    with pytest.raises(ptm.PtmError, match="specular"):
        B.bump_ptm(np.zeros((2, 2, 3), np.uint8), specular=0)
    with pytest.raises(ptm.PtmError, match="2x2"):
        B.normals_from_height(np.zeros((1, 5)))


def test_command_line(tmp_path, capsys):
    from PIL import Image

    rng = np.random.default_rng(1)
    height = np.clip(rng.normal(128, 20, (16, 20)), 0, 255).astype(np.uint8)
    Image.fromarray(height).save(tmp_path / "h.png")
    nb = ptm.normal_map_bytes(B.normals_from_height(height, 0.5))
    Image.fromarray(nb).save(tmp_path / "n.png")
    for src, extra in (("h.png", ["--height-scale", "0.5"]), ("n.png", ["--specular", "10"])):
        out = tmp_path / f"{src}.ptm"
        assert main(["bump2ptm", str(tmp_path / src), "-o", str(out)] + extra) == 0
        said = capsys.readouterr().out
        assert "fit error against direct shading" in said
        want = B.bump_ptm(nb, 10.0 if "--specular" in extra else None)
        assert ptm.read_ptm(out).equal(want.replace(format="PTM_FORMAT_LRGB", version="PTM_1.2"))
    (tmp_path / "bad.png").write_bytes(b"not an image")
    assert main(["bump2ptm", str(tmp_path / "bad.png"), "-o", str(tmp_path / "x.ptm")]) == 1
    assert "cannot read the image" in capsys.readouterr().err
    assert not (tmp_path / "x.ptm").exists()
