"""`ptmsim fit`: a PTM fitted to a capture by SVD."""

from __future__ import annotations

from pathlib import Path

import ptm

from .._args import BARS, EXIT_OK, bounded_int, file_force_arg

NAME = "fit"
HELP = "fit a PTM to a capture (images + .lp light file, or a parameter file) by SVD"
DESCRIPTION = ("Least-squares fit of the biquadratic PTM to every texel of a capture (SVD pseudo-inverse computed "
               "once per light set), quantised to 8 bits with per-coefficient scale and bias. The capture may be a "
               "parameter file (docs/parametric.md: '# ptmsim parameters: U V' then 'path u v' lines, e.g. focus "
               "and aperture from ptmsim synth --kind focus): the polynomial is then over those two parameters "
               "(over u alone when the second is '-').")


def add_arguments(s) -> None:
    s.add_argument("capture", metavar="CAPTURE.lp", help="light file or parameter file; image paths are relative to "
                                                         "its folder")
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
    s.add_argument("--fit-error", action="store_true",
                   help="print how far the written PTM, relit at each image's light or parameters (the canonical "
                        "reference, rounded), is from that image: RMS and largest error in grey levels per frame "
                        "(--format LUM: from the image's grey level)")
    s.add_argument("--holdout", metavar="HELDOUT.lp",
                   help="with --fit-error, also the frames of this file (the same kind of capture, images the fit "
                        "never saw: ptmsim synth --kind focus|time writes heldout.lp)")
    file_force_arg(s)


def run(a) -> int:
    if a.holdout and not a.fit_error:
        raise ptm.PtmError("--holdout is measured by --fit-error: add it")
    inputs = []
    for f in filter(None, (a.capture, a.holdout)):  # the captures' files are inputs: never the output
        lights = ptm.read_lights_or_params(f)
        inputs += [f] + [Path(f).parent / p for p in lights.paths or ()]
    ptm.check_output(a.output, "ptm", inputs, a.force)
    holdout = ptm.load_capture(a.holdout, progress=BARS, params=True) if a.holdout else None
    capture = ptm.load_capture(a.capture, progress=BARS, params=True)
    if holdout is not None:
        _same_kind(capture, holdout, a.holdout)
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
    points = (f"{len(capture.lights)} parameter points, {capture.lights.describe()}"
              if isinstance(capture.lights, ptm.ParamSet) else f"{len(capture.lights)} lights")
    print(f"wrote {a.output}: {a.format} {p.width}x{p.height} from {points}")
    if a.fit_error:
        written = ptm.read_ptm(a.output)  # what the file holds (a JPEG format's decoding included)
        for label, cap in (("fitted frames", capture), ("held-out frames", holdout)):
            if cap is not None:
                _print_fit_error(label, ptm.fit_error(written, cap, grey=a.format == "LUM"))
    return EXIT_OK


def _same_kind(capture, holdout, name) -> None:
    a, b = capture.lights, holdout.lights
    if isinstance(a, ptm.ParamSet) != isinstance(b, ptm.ParamSet) or (
            isinstance(a, ptm.ParamSet) and a.names != b.names):
        raise ptm.PtmError("is not the same kind of capture as the fitted one (lights against parameters, or other "
                           "parameters)", file=name)
    if holdout.images.shape[1:] != capture.images.shape[1:]:
        raise ptm.PtmError(f"its images are {holdout.images.shape[2]}x{holdout.images.shape[1]}, the capture's "
                           f"{capture.images.shape[2]}x{capture.images.shape[1]}", file=name)


def _print_fit_error(label: str, err) -> None:
    rms, worst = err["rms"], err["max"]
    print(f"{label}: RMS over frames mean {rms.mean():.2f}, worst {rms.max():.2f} grey levels (frame "
          f"{int(rms.argmax()) + 1}); largest error {int(worst.max())}")
    if len(rms) <= 30:
        for i, (u, v) in enumerate(err["points"]):
            print(f"  frame {i + 1:3d} ({u:+.3f}, {v:+.3f}): RMS {rms[i]:6.2f}, max {int(worst[i]):3d}")
