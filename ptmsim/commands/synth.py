"""`ptmsim synth`: the deterministic synthetic capture."""

from __future__ import annotations

import ptm

from .._args import BARS, EXIT_OK, bounded_int, force_arg

NAME = "synth"
HELP = "write the deterministic synthetic capture (PNG images + .lp), or a parametric one"
DESCRIPTION = ("--kind light (default): a procedural clay tablet with wedge impressions, albedo variation, cast "
               "shadows and a little specular, under a dome of lights in rings down to grazing. --kind focus: a "
               "focus stack, three textured layers at three depths through a thin lens over focus x aperture; "
               "--kind time: a short sequence, a highlight crossing a brightening scene (docs/parametric.md). "
               "Parametric kinds write params.lp (a parameter file ptmsim fit takes) and heldout.lp, the frames "
               "midway between (for ptmsim fit --fit-error --holdout). The same seed gives the same bytes.")


def add_arguments(s) -> None:
    s.add_argument("-o", "--output", required=True, metavar="DIR")
    s.add_argument("--seed", type=bounded_int("--seed", 0, 2**63 - 1), default=0, help="0..2^63-1 (default 0)")
    lo, hi = ptm.SYNTH_SIZES
    s.add_argument("--size", nargs=2, type=bounded_int("--size", lo, hi), default=(256, 192), metavar=("W", "H"),
                   help=f"image size, each side {lo}..{hi} (default 256 192)")
    s.add_argument("--lights", type=bounded_int("--lights", 6, 1000), default=None,
                   help="number of lights, 6..1000 (default 50; --kind light)")
    s.add_argument("--kind", default="light", choices=["light"] + list(ptm.PARAM_KINDS),
                   help="light: the tablet under a dome of lights (default); focus: a focus stack over (focus, "
                        "aperture); time: an image sequence over time")
    s.add_argument("--frames", type=bounded_int("--frames", 3, 64), default=None,
                   help="--kind focus or time: points per parameter over -1..1, 3..64 (default 7 for focus, an n x "
                        "n grid; 15 for time)")
    force_arg(s)


def run(a) -> int:
    if a.kind != "light":
        if a.lights is not None:
            raise ptm.PtmError(f"--lights is for --kind light; --kind {a.kind} takes --frames")
        lp = ptm.write_param_capture(a.kind, a.output, a.size[0], a.size[1], a.frames, a.seed, force=a.force,
                                     progress=BARS)
        params = ptm.read_params(lp)
        held = ptm.read_params(lp.parent / "heldout.lp")
        print(f"wrote {lp}, {len(params)} frames of {a.size[0]}x{a.size[1]} over {params.describe()}, and "
              f"heldout.lp, {len(held)} frames between them")
        return EXIT_OK
    if a.frames is not None:
        raise ptm.PtmError("--frames is for --kind focus or time")
    capture, surface = ptm.synth_capture(a.size[0], a.size[1], a.lights or 50, a.seed, progress=BARS)
    lp = ptm.write_capture(capture, a.output, force=a.force, progress=BARS, normals=surface.normals)
    print(f"wrote {lp}, {len(capture.lights)} images of {a.size[0]}x{a.size[1]} and the surface's normals "
          "(normals.npy, normals.png)")
    return EXIT_OK
