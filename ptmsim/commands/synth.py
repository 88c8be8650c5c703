"""`ptmsim synth`: the deterministic synthetic capture."""

from __future__ import annotations

import ptm

from .._args import BARS, EXIT_OK, bounded_int, force_arg

NAME = "synth"
HELP = "write the deterministic synthetic capture (PNG images + .lp)"
DESCRIPTION = ("A procedural clay tablet with wedge impressions, albedo variation, cast shadows and a little "
               "specular, under a dome of lights in rings down to grazing. The same seed gives the same bytes.")


def add_arguments(s) -> None:
    s.add_argument("-o", "--output", required=True, metavar="DIR")
    s.add_argument("--seed", type=bounded_int("--seed", 0, 2**63 - 1), default=0, help="0..2^63-1 (default 0)")
    lo, hi = ptm.SYNTH_SIZES
    s.add_argument("--size", nargs=2, type=bounded_int("--size", lo, hi), default=(256, 192), metavar=("W", "H"),
                   help=f"image size, each side {lo}..{hi} (default 256 192)")
    s.add_argument("--lights", type=bounded_int("--lights", 6, 1000), default=50,
                   help="number of lights, 6..1000 (default 50)")
    force_arg(s)


def run(a) -> int:
    capture, surface = ptm.synth_capture(a.size[0], a.size[1], a.lights, a.seed, progress=BARS)
    lp = ptm.write_capture(capture, a.output, force=a.force, progress=BARS, normals=surface.normals)
    print(f"wrote {lp}, {len(capture.lights)} images of {a.size[0]}x{a.size[1]} and the surface's normals "
          "(normals.npy, normals.png)")
    return EXIT_OK
