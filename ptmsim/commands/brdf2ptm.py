"""`ptmsim brdf2ptm`: an analytic BRDF over a bump map (normal map or height map) as a PTM."""

from __future__ import annotations

import ptm

from .._args import EXIT_OK, bounded_float, file_force_arg

NAME = "brdf2ptm"
HELP = "an analytic BRDF (Cook-Torrance with Fresnel, Ward, an off-specular lobe) over a bump map, as a PTM"
DESCRIPTION = ("The seed's complex shading as PTMs (docs/bumpmaps.md, 'BRDFs as PTMs'): every quantised normal's "
               "shading by the model, kd N.L + ks N.L f_s, fitted by the biquadratic over the bump table's dense "
               "hemisphere of lights, looked up per texel. Models: cook-torrance (Beckmann roughness, the exact "
               "Fresnel of a conductor n + ik: the seed's copper 0.617 + 2.630i by default), ward (anisotropic, "
               "widths along the image's x and y), lafortune (a generalised cosine lobe; Cz below 1 is "
               "off-specular). Prints the fit error against the model's direct shading; --compare writes the PTM "
               "relit beside the direct shading.")


def add_arguments(s) -> None:
    s.add_argument("file", metavar="NORMALS.png|HEIGHT.png")
    s.add_argument("-o", "--output", required=True, metavar="OUT.ptm")
    s.add_argument("--model", default="cook-torrance", choices=list(ptm.BRDF_MODELS))
    d = ptm.Brdf()
    s.add_argument("--kd", type=bounded_float("--kd", 0.0, 10.0), default=d.kd, help=f"diffuse weight (default {d.kd})")
    s.add_argument("--ks", type=bounded_float("--ks", 0.0, 100.0), default=d.ks, help=f"specular weight (default {d.ks})")
    s.add_argument("--roughness", type=bounded_float("--roughness", 0.01, 2.0), default=d.roughness, metavar="M",
                   help=f"cook-torrance: Beckmann's m (default {d.roughness})")
    s.add_argument("--ior", nargs=2, type=bounded_float("--ior", 0.0, 100.0), default=(d.n, d.k), metavar=("N", "K"),
                   help=f"cook-torrance: complex index of refraction n + ik (default copper, {d.n} {d.k})")
    s.add_argument("--alpha", nargs=2, type=bounded_float("--alpha", 0.01, 2.0), default=(d.ax, d.ay),
                   metavar=("AX", "AY"), help=f"ward: the highlight's widths along x and y (default {d.ax} {d.ay})")
    s.add_argument("--lobe", nargs=2, type=bounded_float("--lobe", -2.0, 1000.0), default=(d.cz, d.exponent),
                   metavar=("CZ", "N"), help=f"lafortune: Cz and the exponent (default {d.cz} {d.exponent:g}; Cx = Cy = -1)")
    s.add_argument("--height-scale", type=bounded_float("--height-scale", 1e-6, 1e6), default=1.0, metavar="S",
                   help="a height map's units per grey level, relative to a pixel (default 1)")
    s.add_argument("--compare", metavar="OUT.png", help="also write the PTM relit at --light beside the model's direct "
                                                        "shading (left, right) and their difference x4 (below)")
    s.add_argument("--light", nargs=2, type=bounded_float("--light", -1.0, 1.0), default=(0.5, 0.3),
                   metavar=("LU", "LV"), help="--compare's light, inside the unit disk (default 0.5 0.3)")
    file_force_arg(s)


def run(a) -> int:
    ptm.check_output(a.output, "ptm", [a.file], a.force)
    if a.compare:
        ptm.check_output(a.compare, "png", [a.file, a.output], a.force)
    lu, lv = a.light
    if lu * lu + lv * lv > 1.0:
        raise ptm.PtmError(f"--light ({lu:g}, {lv:g}) lies outside the unit disk: the shading has no light there")
    b = ptm.Brdf(model=a.model, kd=a.kd, ks=a.ks, roughness=a.roughness, n=a.ior[0], k=a.ior[1], ax=a.alpha[0],
                 ay=a.alpha[1], cz=a.lobe[0], exponent=a.lobe[1])
    nb, what = ptm.read_bump_map(a.file, a.height_scale)
    p = ptm.brdf_ptm(nb, b)
    ptm.write_ptm(p, a.output, force=a.force)
    e = ptm.brdf_fit_error(p, nb, b)
    print(f"wrote {a.output}: {p.width}x{p.height} from a {what}, {b.describe()}; fit error against direct shading "
          f"over {e['lights']} lights: mean {e['mean']:.2f}, max {e['max']:.2f} grey levels (lights 30 degrees and "
          f"higher: mean {e['mean_high']:.2f}, max {e['max_high']:.2f})")
    if a.compare:
        ptm.write_png(ptm.brdf_compare(p, nb, b, lu, lv), a.compare, force=a.force)
        print(f"wrote {a.compare}: at light ({lu:g}, {lv:g}) the PTM (left) and the model (right); below, 4 x their "
              "difference")
    return EXIT_OK
