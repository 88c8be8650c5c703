"""`ptmsim fit`: a PTM fitted to a capture by SVD."""

from __future__ import annotations

from pathlib import Path

import ptm

from .._args import BARS, EXIT_OK, bounded_int, file_force_arg

NAME = "fit"
HELP = "fit a PTM to a capture (images + .lp light file) by SVD"
DESCRIPTION = ("Least-squares fit of the biquadratic PTM to every texel of a capture (SVD pseudo-inverse computed "
               "once per light set), quantised to 8 bits with per-coefficient scale and bias.")


def add_arguments(s) -> None:
    s.add_argument("capture", metavar="CAPTURE.lp", help="light file; image paths are relative to its folder")
    s.add_argument("-o", "--output", required=True, metavar="OUT.ptm")
    s.add_argument("--format", default="LRGB", choices=["LRGB", "RGB", "LUM", "JPEG_LRGB", "JPEG_RGB", "JPEGLS_LRGB",
                                                        "JPEGLS_RGB"],
                   help="file format (default LRGB: luminance polynomial plus colour; LUM: the grey level's "
                        "polynomial alone, no colour)")
    s.add_argument("--version-tag", default="PTM_1.2", choices=list(ptm.VERSIONS),
                   help="file version (PTM_1.1 and 1.0 interleave LRGB texels; default PTM_1.2)")
    s.add_argument("--pow2-scale", action="store_true", help="round scales up to powers of two, as HP's files do")
    s.add_argument("--quality", type=bounded_int("--quality", 1, 100), default=95,
                   help="JPEG quality for the JPEG formats, 1..100 (default 95)")
    s.add_argument("--near", type=bounded_int("--near", 0, 32), default=0,
                   help="JPEG-LS formats: NEAR, the largest error per byte, 0..32 (default 0: lossless)")
    s.add_argument("--max-error", type=bounded_int("--max-error", 0, 255), default=8,
                   help="JPEG formats: texels decoded more than this many LSB off are stored exactly (default 8)")
    s.add_argument("--no-predict", action="store_true", help="JPEG formats: do not code planes against each other")
    file_force_arg(s)


def run(a) -> int:
    lights = ptm.read_lp(a.capture)  # the capture's files are inputs: never the output
    images = [Path(a.capture).parent / p for p in lights.paths or ()]
    ptm.check_output(a.output, "ptm", [a.capture, *images], a.force)
    capture = ptm.load_capture(a.capture, progress=BARS)
    kind = "RGB" if a.format in ("RGB", "JPEG_RGB", "JPEGLS_RGB") else "LUM" if a.format == "LUM" else "LRGB"
    try:
        p = ptm.fit_ptm(capture, kind, pow2_scale=a.pow2_scale, progress=BARS)
    except ptm.PtmError as e:  # a problem of the capture: name its file
        raise (e if e.file else e.with_file(a.capture)) from None
    options = {}
    if a.format.startswith("JPEGLS"):
        options = {"near": a.near, "max_error": a.max_error, "predict": not a.no_predict}
    elif a.format.startswith("JPEG"):
        options = {"quality": a.quality, "max_error": a.max_error, "predict": not a.no_predict}
    ptm.write_ptm(p, a.output, a.format, a.version_tag, force=a.force, **options)
    print(f"wrote {a.output}: {a.format} {p.width}x{p.height} from {len(capture.lights)} lights")
    return EXIT_OK
