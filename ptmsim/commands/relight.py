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
    s.add_argument("--light", nargs=2, type=bounded_float("--light", -ptm.MAX_LIGHT, ptm.MAX_LIGHT), required=True,
                   metavar=("LU", "LV"), help=f"light projection, each within +-{ptm.MAX_LIGHT:g} (outside the unit "
                                              "disk extrapolates); any float spelling, -1e-3 included")
    s.add_argument("-o", "--output", required=True, metavar="OUT.png")
    s.add_argument("--profile", default="canonical", choices=list(ptm.PROFILES),
                   help="reference engine: canonical float64, rounded (default); rtiviewer: RTIViewer's float32 "
                        "rendering byte for byte (it clamps the light to the unit disk); jpview: the HP Java "
                        "viewer's integer arithmetic")
    s.add_argument("--engine", default="reference", choices=list(engines.ENGINES),
                   help="reference: the float64 reference (default); model: the bit-accurate datapath model; "
                        "opencl: the same datapath as an OpenCL kernel (PoCL)")
    s.add_argument("--diffuse-gain", type=float, metavar="G",
                   help=f"the seed's diffuse gain, 0 < G <= {ptm.MAX_DIFFUSE_GAIN:g}: curvature scaled by G about "
                        "each texel's normal (docs/reflectance.md); the reference evaluates it in float64, "
                        "the datapath engines on the coefficients re-quantised to 8 bits")
    s.add_argument("--gain-datapath", default=None, choices=list(rtl_model.gain.GAIN_PRESETS),
                   help="with --diffuse-gain and --engine model or opencl: transform the coefficients by the "
                        "fixed-point diffuse-gain stage after the normals datapath (docs/reflectance.md; texels "
                        "without an interior maximum from float64), instead of in float64")
    s.add_argument("--specular", nargs=3, type=float, metavar=("KD", "KS", "N"),
                   help="specular enhancement: KD x the relit colour + 255 KS (N.H)^N, RTIViewer's parameters "
                        "(KD, KS in 0..100, 0 < N <= 10000); with --engine model or opencl the datapath's image is "
                        "the colour and the fixed-point specular unit adds the highlight (docs/reflectance.md)")
    s.add_argument("--specular-datapath", default=None, choices=list(rtl_model.specular.SPECULAR_PRESETS),
                   help="the specular unit's preset for --specular on a datapath engine (default specular: a power "
                        "table; specular-squaring: repeated squaring, integer N)")
    datapath_args(s)
    file_force_arg(s)


def _refuse_combinations(a) -> None:
    """Options that do not go together, refused before the PTM is read further."""
    if a.diffuse_gain is not None and a.specular:
        raise ptm.PtmError("choose one of --diffuse-gain and --specular")
    if (a.diffuse_gain is not None or a.specular) and a.profile != "canonical":
        raise ptm.PtmError(f"--{'specular' if a.specular else 'diffuse-gain'} renders with the canonical float64 "
                           f"reference, not the {a.profile} profile")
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
    p = ptm.read_ptm(a.file)
    _refuse_combinations(a)
    ptm.check_output(a.output, "png", [a.file], a.force)
    cfg = gain_cfg = specular_cfg = None
    if a.engine != "reference":
        lookup = rtl_model.STAGES["lookup"]
        if a.datapath in lookup.presets and not a.specular:
            cfg = lookup.configure(a.datapath, a.settings)
            if p.palette is None:
                raise ptm.PtmError(f"{cfg.name} looks up a palette and {a.file} has none: palettise it first (ptmsim "
                                   "palettise), or use the base datapath " + cfg.base.name, field="palette")
            if a.diffuse_gain is not None:
                raise ptm.PtmError("--diffuse-gain re-quantises every texel's coefficients, which leaves no palette "
                                   f"to look up: use the base datapath {cfg.base.name}")
        else:
            cfg = config(a.datapath, a.settings)
        if a.specular:
            specular_cfg = rtl_model.STAGES["specular"].preset(a.specular_datapath or "specular")
        if a.gain_datapath:
            gain_cfg = rtl_model.STAGES["gain"].preset(a.gain_datapath)
    r = engines.relight(p, tuple(a.light), a.engine, cfg, a.profile, a.diffuse_gain, gain_cfg, a.specular,
                        specular_cfg)
    ptm.write_png(r.image, a.output, force=a.force)
    print(f"wrote {a.output}: {r.ptm.width}x{r.ptm.height}, light ({a.light[0]:g}, {a.light[1]:g}), {r.how}")
    return EXIT_OK
