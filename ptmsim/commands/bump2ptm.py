"""`ptmsim bump2ptm`: a bump map (normal map or height map) as a PTM."""

from __future__ import annotations

import ptm

from .._args import EXIT_OK, bounded_float, file_force_arg

NAME = "bump2ptm"
HELP = "a bump map (normal map or height map) as a PTM"
DESCRIPTION = ("The seed's bump maps as PTMs (docs/bumpmaps.md): for every quantised normal the biquadratic that best "
               "fits max(N.L, 0) (plus (N.H)^N with --specular) over a dense hemisphere of lights, built once as a "
               "table over the normal map's x and y bytes, then looked up per texel. An RGB image is read as a normal "
               "map (N = 2 b / 255 - 1; x right, y up), a grey one as a height map (normals by central differences). "
               "Prints the fit error against direct shading.")


def add_arguments(s) -> None:
    s.add_argument("file", metavar="NORMALS.png|HEIGHT.png")
    s.add_argument("-o", "--output", required=True, metavar="OUT.ptm")
    s.add_argument("--specular", type=bounded_float("--specular", 1e-3, 1000.0), default=None, metavar="N",
                   help="add a Blinn highlight (N.H)^N, 0 < N <= 1000")
    s.add_argument("--height-scale", type=bounded_float("--height-scale", 1e-6, 1e6), default=1.0, metavar="S",
                   help="a height map's units per grey level, relative to a pixel (default 1)")
    file_force_arg(s)


def run(a) -> int:
    ptm.check_output(a.output, "ptm", [a.file], a.force)
    nb, what = ptm.read_bump_map(a.file, a.height_scale)
    p = ptm.bump_ptm(nb, a.specular)
    ptm.write_ptm(p, a.output, force=a.force)
    e = ptm.bump_fit_error(p, nb, a.specular)
    print(f"wrote {a.output}: {p.width}x{p.height} from a {what}; fit error against direct shading over "
          f"{e['lights']} lights: mean {e['mean']:.2f}, max {e['max']:.2f} grey levels (lights 30 degrees and higher: "
          f"mean {e['mean_high']:.2f}, max {e['max_high']:.2f})")
    return EXIT_OK
