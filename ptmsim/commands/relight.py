"""`ptmsim relight`: a PTM relit by any engine, written as a PNG."""

from __future__ import annotations

import engines
import ptm
import rtl_model

from .._args import EXIT_OK, bounded_float, config, datapath_args, file_force_arg

NAME = "relight"
HELP = "relight a PTM under a light and write a PNG"
DESCRIPTION = ("Evaluate the PTM under light (lu, lv) with the float64 reference or a viewer's compatibility "
               "profile, and write an 8-bit RGB PNG.")


def add_arguments(s) -> None:
    s.add_argument("file", metavar="FILE.ptm")
    where = s.add_mutually_exclusive_group(required=True)
    where.add_argument("--light", nargs=2, type=bounded_float("--light", -ptm.MAX_LIGHT, ptm.MAX_LIGHT),
                       metavar=("LU", "LV"), help=f"light projection, each within +-{ptm.MAX_LIGHT:g} (outside the "
                                                  "unit disk extrapolates); any float spelling, -1e-3 included")
    where.add_argument("--param", nargs=2, type=bounded_float("--param", -ptm.MAX_LIGHT, ptm.MAX_LIGHT),
                       metavar=("U", "V"), help="a parametric PTM's point (ptmsim fit on a parameter file: focus and "
                                                "aperture, time and 0), fitted on -1..1 (beyond extrapolates); "
                                                "evaluated as --light is, canonical profile or a datapath")
    s.add_argument("-o", "--output", required=True, metavar="OUT.png")
    s.add_argument("--profile", default="canonical", choices=list(ptm.PROFILES),
                   help="reference engine: canonical float64, rounded (default); rtiviewer: RTIViewer's float32 "
                        "rendering byte for byte (it clamps the light to the unit disk); jpview: the HP Java "
                        "viewer's default view byte for byte (its float and int arithmetic; no clamp)")
    s.add_argument("--engine", default="reference", choices=list(engines.ENGINES),
                   help="reference: the float64 reference (default); model: the bit-accurate datapath model; "
                        "opencl: the same datapath as an OpenCL kernel (PoCL)")
    s.add_argument("--diffuse-gain", type=float, metavar="G",
                   help=f"the seed's diffuse gain, 0 < G <= {ptm.MAX_DIFFUSE_GAIN:g}: curvature scaled by G about "
                        "each texel's normal (docs/reflectance.md); the reference evaluates it in float64, "
                        "the datapath engines on the coefficients re-quantised to 8 bits; with --profile "
                        "rtiviewer, RTIViewer's own in float32 about its normals, G in 1..10 (its default 2); with "
                        "--profile jpview, jpview's own about its normals, G on its slider's 1/8 steps in 1..12.5 "
                        "(0..12.5 for RGB PTMs; its default 3.5)")
    s.add_argument("--gain-datapath", default=None, choices=list(rtl_model.gain.GAIN_PRESETS),
                   help="with --diffuse-gain and --engine model or opencl: transform the coefficients by the "
                        "fixed-point diffuse-gain stage after the normals datapath (docs/reflectance.md; texels "
                        "without an interior maximum from float64), instead of in float64")
    s.add_argument("--specular", nargs=3, metavar=("KD", "KS", "N"),
                   help="specular enhancement: KD x the relit colour + 255 KS (N.H)^N. KD and KS are fractions "
                        "0..1 (0.4) or percentages (40%%) as RTIViewer's sliders show them; a bare number above 1 "
                        "is refused. 0 < N <= 10000 (with --profile rtiviewer, RTIViewer's own in float32: KD, KS "
                        "on its sliders' 1%% steps, N an integer 1..150; its defaults 40%% 70%% 75; with --profile "
                        "jpview, jpview's own: KD, KS in 1%% steps, N an integer 0..100; its defaults 40%% (25%% for "
                        "RGB PTMs) 78%% 75). With --engine "
                        "model or opencl the datapath's image is the colour and the fixed-point specular unit adds "
                        "the highlight (docs/reflectance.md)")
    s.add_argument("--specular-model", default="additive", choices=list(ptm.SPECULAR_MODELS),
                   help="the reference's highlight: additive, the seed's shading equation (default); modulated, "
                        "RTIViewer's (the highlight times the texel's luminance)")
    s.add_argument("--rtiviewer-pow", default="double", choices=list(ptm.POW_MODES),
                   help="--profile rtiviewer --specular: the build's pow(float, int): double, C++11's pow on "
                        "doubles (default); powi, a C++98 build's float square-and-multiply")
    s.add_argument("--specular-datapath", default=None, choices=list(rtl_model.specular.SPECULAR_PRESETS),
                   help="the specular unit's preset for --specular on a datapath engine (default specular: a power "
                        "table; specular-squaring: repeated squaring, integer N)")
    datapath_args(s)
    file_force_arg(s)


def strength(option: str, text: str) -> float:
    """A specular KD or KS: a fraction 0..1 ("0.4") or a percentage ("40%"), as RTIViewer's sliders
    show it. A bare number above 1 is refused: it is most likely a percentage typed without its sign,
    which would give 100 times the intended strength."""
    t = text.strip()
    percent = t.endswith("%")
    try:
        v = float(t[:-1] if percent else t)
    except ValueError:
        raise ptm.PtmError(f"{option} must be a fraction 0..1 or a percentage such as 40%, got {text!r}",
                           field="specular") from None
    if percent:
        v /= 100.0
    elif v > 1.0:
        raise ptm.PtmError(f"{option} {text} is above 1: KD and KS are fractions of full strength (RTIViewer's "
                           f"slider shows percent: its {t} is {v / 100:g}, or write {t}%)", field="specular")
    if not (0.0 <= v <= 1.0):
        raise ptm.PtmError(f"{option} must lie in 0..1 (0%..100%), got {text}", field="specular")
    return v


def _specular_args(a) -> tuple[float, float, float] | None:
    """--specular's (kd, ks, n) as fractions and the exponent; for --profile rtiviewer or jpview, on that
    viewer's sliders."""
    if not a.specular:
        return None
    kd, ks = strength("KD", a.specular[0]), strength("KS", a.specular[1])
    try:
        n = float(a.specular[2])
    except ValueError:
        raise ptm.PtmError(f"the specular exponent N must be a number, got {a.specular[2]!r}", field="specular") from None
    if a.profile == "jpview":
        return ptm.jpview_specular_parameters(kd, ks, n)
    if a.profile != "rtiviewer":
        return kd, ks, n
    return ptm.rtiviewer_specular_parameters(kd, ks, n)


def _refuse_combinations(a) -> None:
    """Options that do not go together, refused before the PTM is read further."""
    if a.diffuse_gain is not None and a.specular:
        raise ptm.PtmError("choose one of --diffuse-gain and --specular")
    if a.specular_model != "additive" and not (a.specular and a.profile == "canonical" and a.engine == "reference"):
        raise ptm.PtmError("--specular-model chooses the canonical reference's highlight: give --specular with "
                           "the reference engine and the canonical profile (rtiviewer's is modulated already)")
    if a.rtiviewer_pow != "double" and not (a.specular and a.profile == "rtiviewer"):
        raise ptm.PtmError("--rtiviewer-pow chooses RTIViewer's pow: give --specular with --profile rtiviewer")
    if a.specular_datapath and not (a.specular and a.engine != "reference"):
        raise ptm.PtmError("--specular-datapath selects the fixed-point specular unit: give --specular KD KS N and "
                           "--engine model or opencl")
    if a.engine == "reference":
        if a.settings or a.datapath:
            raise ptm.PtmError(f"{'--set' if a.settings else '--datapath'} configures a datapath engine; the "
                               "reference engine has none: add --engine model (or opencl), or leave it out")
        return
    if a.gain_datapath and a.diffuse_gain is None:
        raise ptm.PtmError("--gain-datapath selects how --diffuse-gain is computed: give --diffuse-gain G")
    if a.profile != "canonical":
        raise ptm.PtmError(f"--profile selects a reference profile; the {a.engine} engine takes --datapath")


def run(a) -> int:
    if a.param is not None:
        if a.profile != "canonical" or a.diffuse_gain is not None or a.specular:
            raise ptm.PtmError("--param evaluates a parametric PTM's polynomial: viewers' light clamps (--profile), "
                               "normals, gain and highlights belong to light; use --light for those")
        a.light = a.param
    p = ptm.read_ptm(a.file)
    _refuse_combinations(a)
    specular = _specular_args(a)
    ptm.check_output(a.output, "png", [a.file], a.force)
    cfg = gain_cfg = specular_cfg = None
    if a.engine != "reference":
        lookup, shader = rtl_model.STAGES["lookup"], rtl_model.STAGES["shader"]
        if a.datapath in shader.presets and (a.specular or a.diffuse_gain is not None):
            raise ptm.PtmError(f"{a.datapath} is the shader datapath (float wires), which evaluates the PTM alone: "
                               f"--{'specular' if a.specular else 'diffuse-gain'} runs after a fixed-point evaluation "
                               "datapath (mmx, vlsi, ...)")
        if a.datapath in lookup.presets and a.specular:
            raise ptm.PtmError(f"--specular runs the specular unit after an evaluation datapath, and {a.datapath} is a "
                               "palette lookup, which the chain does not take: use its base datapath "
                               f"{lookup.configure(a.datapath, []).base.name}")
        if a.datapath in lookup.presets:
            cfg = lookup.configure(a.datapath, a.settings)
            if a.diffuse_gain is not None:
                raise ptm.PtmError("--diffuse-gain re-quantises every texel's coefficients, which leaves no palette "
                                   f"to look up: use the base datapath {cfg.base.name}")
            if p.palette is None:
                raise ptm.PtmError(f"{cfg.name} looks up a palette and {a.file} has none: palettise it first (ptmsim "
                                   "palettise), or use the base datapath " + cfg.base.name, field="palette")
        elif a.datapath in shader.presets:
            cfg = shader.configure(a.datapath, a.settings)
        else:
            cfg = config(a.datapath, a.settings)
        if a.specular:
            specular_cfg = rtl_model.STAGES["specular"].preset(a.specular_datapath or "specular")
        if a.gain_datapath:
            gain_cfg = rtl_model.STAGES["gain"].preset(a.gain_datapath)
    r = engines.relight(p, tuple(a.light), a.engine, cfg, a.profile, a.diffuse_gain, gain_cfg, specular,
                        specular_cfg, specular_model=a.specular_model, pow_mode=a.rtiviewer_pow)
    ptm.write_png(r.image, a.output, force=a.force)
    where = "parameters" if a.param is not None else "light"
    print(f"wrote {a.output}: {r.ptm.width}x{r.ptm.height}, {where} ({a.light[0]:g}, {a.light[1]:g}), {r.how}")
    return EXIT_OK
