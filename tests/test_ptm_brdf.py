"""BRDFs as PTMs (ptm/_brdf.py, docs/bumpmaps.md): the models against values derived by hand from their
papers' formulas, the conductor Fresnel against the dielectric equations, the table, the command line."""

import math

import numpy as np
import pytest
from PIL import Image

import ptm
from ptmsim.cli import main

UP = np.array([[0.0, 0.0, 1.0]])


def test_conductor_fresnel_at_its_ends_and_as_a_dielectric():
    # normal incidence: ((n - 1)^2 + k^2) / ((n + 1)^2 + k^2); the seed's copper 0.741
    f0 = ptm.conductor_fresnel(np.array(1.0), 0.617, 2.630)
    assert abs(f0 - ((0.617 - 1) ** 2 + 2.63 ** 2) / ((0.617 + 1) ** 2 + 2.63 ** 2)) < 1e-12
    assert abs(f0 - 0.741) < 5e-4
    assert ptm.conductor_fresnel(np.array(1e-9), 0.617, 2.630) > 0.999999  # grazing: a mirror
    # k = 0: glass, against Fresnel's equations for a dielectric (Snell's law for the refracted angle)
    n = 1.5
    for ci in np.linspace(0.05, 1.0, 12):
        si = math.sqrt(1 - ci * ci)
        ct = math.sqrt(1 - (si / n) ** 2)
        rs = ((ci - n * ct) / (ci + n * ct)) ** 2
        rp = ((n * ci - ct) / (n * ci + ct)) ** 2
        assert abs(float(ptm.conductor_fresnel(np.array(ci), n, 0.0)) - (rs + rp) / 2) < 1e-12, ci


def test_cook_torrance_at_the_mirror_by_hand():
    # N = L = V = H = z: tan a = 0, D = 1 / m^2, G = 1, F = F0: I = 255 (kd + ks F0 / (pi m^2))
    b = ptm.Brdf(model="cook-torrance", kd=0.3, ks=0.7, roughness=0.4)
    f0 = ((0.617 - 1) ** 2 + 2.63 ** 2) / ((0.617 + 1) ** 2 + 2.63 ** 2)
    want = 255 * (0.3 + 0.7 * f0 / (math.pi * 0.16))
    assert abs(float(ptm.brdf_shade(b, UP, np.array([0.0, 0.0, 1.0]))[0]) - want) < 1e-9
    # a light below the surface: no light
    assert float(ptm.brdf_shade(b, UP, np.array([1.0, 0.0, -0.1]) / np.hypot(1, 0.1))[0]) == 0.0


def test_ward_is_anisotropic():
    b = ptm.Brdf(model="ward", kd=0.0, ks=1.0, ax=0.1, ay=0.4)
    # at the mirror: exp(0) / (4 pi ax ay): I = 255 / (4 pi 0.04)
    assert abs(float(ptm.brdf_shade(b, UP, np.array([0.0, 0.0, 1.0]))[0]) - 255 / (4 * math.pi * 0.04)) < 1e-9
    e = math.radians(70)
    along_x = float(ptm.brdf_shade(b, UP, np.array([math.cos(e), 0.0, math.sin(e)]))[0])
    along_y = float(ptm.brdf_shade(b, UP, np.array([0.0, math.cos(e), math.sin(e)]))[0])
    assert along_y > 5 * along_x  # the highlight is 4x wider along y


def test_the_lafortune_lobe_below_one_is_off_specular():
    """A tilted normal N at 20 degrees: Phong's lobe (Cz = 1) peaks at the mirror of V, 40 degrees from
    V; Cz = 0.6 moves the peak further toward grazing."""
    t = math.radians(20)
    n = np.array([[math.sin(t), 0.0, math.cos(t)]])

    def peak(cz):
        angles = np.radians(np.linspace(0.0, 89.0, 891))
        vals = [float(ptm.brdf_shade(ptm.Brdf(model="lafortune", kd=0, ks=1, cz=cz, exponent=20), n,
                                     np.array([math.sin(a), 0.0, math.cos(a)]))[0]) for a in angles]
        return math.degrees(angles[int(np.argmax(vals))])

    phong, off = peak(1.0), peak(0.6)
    assert 38.0 <= phong <= 40.0  # the mirror at 40 degrees, pulled about one toward N by the N.L factor
    assert off > phong + 5.0  # measured 49.6


def test_a_ptm_holds_the_table_entries_of_its_normals():
    surf = ptm.synth_surface(48, 32, 1)
    nb = ptm.normal_map_bytes(surf.normals)
    b = ptm.Brdf(model="cook-torrance", roughness=0.6)  # the cheapest model's whole table: ~5 s
    p = ptm.brdf_ptm(nb, b)
    full = ptm.brdf_table(b)[nb[..., 0], nb[..., 1]]
    want = ptm.quantise(ptm.FloatPtm(full, np.full(nb.shape[:2] + (3,), 255.0)))
    assert np.array_equal(p.coeffs, want.coeffs) and np.array_equal(p.scale, want.scale)
    e = ptm.brdf_fit_error(p, nb, b)
    assert e["lights"] == len(ptm.bump_lights()) and e["mean"] < 20.0  # docs: 13.7 at m = 0.5, 128x96
    lobe = ptm.Brdf(model="lafortune")
    assert ptm.brdf_fit_error(ptm.brdf_ptm(nb, lobe), nb, lobe)["mean"] < 6.0  # docs: 4.06 at 128x96


def test_bad_parameters_are_refused_by_name():
    for kw, field in (({"model": "phong"}, "model"), ({"roughness": 0.0}, "roughness"), ({"ax": 5.0}, "ax"),
                      ({"ks": -1.0}, "ks")):
        with pytest.raises(ptm.PtmError) as e:
            ptm.Brdf(**kw)
        assert e.value.field == field


def test_command_line(tmp_path, capsys):
    surf = ptm.synth_surface(40, 30, 2)
    src = tmp_path / "n.png"
    ptm.write_png(ptm.normal_map_bytes(surf.normals), src)
    out, cmp_png = tmp_path / "b.ptm", tmp_path / "c.png"
    assert main(["brdf2ptm", str(src), "-o", str(out), "--model", "ward", "--alpha", "0.2", "0.5",
                 "--compare", str(cmp_png), "--light", "0.4", "0.2"]) == 0
    said = capsys.readouterr().out
    assert "Ward anisotropic (ax 0.2, ay 0.5" in said and "fit error against direct shading over" in said
    p = ptm.read_ptm(out)
    b = ptm.Brdf(model="ward", ax=0.2, ay=0.5)
    assert np.array_equal(p.coeffs, ptm.brdf_ptm(ptm.normal_map_bytes(surf.normals), b).coeffs)
    img = np.asarray(Image.open(cmp_png))
    assert img.shape == (60, 80, 3)
    assert main(["brdf2ptm", str(src), "-o", str(tmp_path / "x.ptm"), "--light", "0.9", "0.9", "--compare",
                 str(tmp_path / "x.png")]) == 1
    assert "outside the unit disk" in capsys.readouterr().err
