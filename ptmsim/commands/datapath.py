"""`ptmsim datapath list | show`: the presets, and a config's wire table and error bound."""

from __future__ import annotations

import json

import ptm
import rtl_model

from .._args import EXIT_OK, Parser, config, datapath_args

NAME = "datapath"
HELP = "list the datapath presets, or show one's wire table and error bound"
DESCRIPTION = "The datapaths rtl_model simulates: fixed point (docs/datapath.md) and float wires (docs/shader.md)."


def add_arguments(s) -> None:
    dsub = s.add_subparsers(dest="datapath_command", metavar="ACTION", required=True, parser_class=Parser)
    d = dsub.add_parser("list", help="the presets by name")
    d.set_defaults(run=run_list)
    d = dsub.add_parser("show", help="a config's wire table (width, signedness, rounding, overflow of every wire) "
                                     "and its error bound",
                        description="Print the wire table of a preset (with any --set changes) and its error bound "
                                    "against the float64 reference: the worst over a hemisphere light grid and an "
                                    "extrapolated ring, on --ptm or the embedded synthetic PTM.")
    d.add_argument("preset", metavar="PRESET", nargs="?", default=None)
    datapath_args(d, preset_flag=False)
    d.add_argument("--ptm", metavar="FILE.ptm", help="PTM for the error bound (default: the synthetic capture's)")
    d.add_argument("--domain", choices=["disk", "square"], default="disk",
                   help="where the bound's lights lie: disk (a grid in the unit disk and a ring at |l| = 1.5, for "
                        "light PTMs; the default) or square (a grid over the parameter square [-1, 1]^2 and its "
                        "border scaled by 1.5, for parametric PTMs: docs/parametric.md)")
    d.add_argument("--json", action="store_true", help="print the config, wire table and bound as one JSON document")
    d.set_defaults(run=run_show)


def run(a) -> int:
    return {"list": run_list, "show": run_show}[a.datapath_command](a)


def run_list(a) -> int:
    for name, text in rtl_model.preset_names():
        print(f"{name:<14} {text}")
    for name, cfg in rtl_model.lookup.LOOKUP_PRESETS.items():
        print(f"{name:<14} palette lookup on {cfg.base.name}: the table's entries evaluated once per frame, one "
              "lookup per texel (PTM_LUT / PTM_C_LUT; docs/palettes.md)")
    for name, cfg in rtl_model.shader.SHADER_PRESETS.items():
        print(f"{name:<14} shader datapath, float wires: vertex {rtl_model.float_format_spec(cfg.vertex_fmt)}, fragment "
              f"{rtl_model.float_format_spec(cfg.fragment_fmt)} (the seed's programmable-hardware path; docs/shader.md)")
    return EXIT_OK


def run_show(a) -> int:
    if a.preset is None:
        raise ptm.PtmError(f"name a preset: {', '.join(rtl_model.PRESETS)}")
    if a.preset in rtl_model.lookup.LOOKUP_PRESETS:
        return _show_lookup(a)
    if a.preset in rtl_model.shader.SHADER_PRESETS:
        return _show_shader(a)
    cfg = config(a.preset, a.settings)
    wires = rtl_model.wire_table(cfg)
    p, source = _bound_ptm(a)
    import reports

    lights = [l for l in _bound_lights(a, reports) if not (cfg.texel_light and max(map(abs, l)) >= 2)]
    b, worst = _worst_bound(lights, lambda light: rtl_model.error_bound(cfg, p, light))
    if a.json:
        print(json.dumps({"datapath": cfg.name, "arch": cfg.arch, "config": cfg.as_dict(),
                          "config_hash": cfg.config_hash(), "wires": [w.as_dict() for w in wires],
                          "bound": {"lsb": b.lsb, "lum_error": b.lum_error, "lum_max": b.lum_max,
                                    "parts": b.parts, "light": list(lights[worst]), "lights": len(lights),
                                    "domain": a.domain, "on": source}}, indent=2))
        return EXIT_OK
    print(f"datapath {cfg.name} (arch {cfg.arch}, config hash {cfg.config_hash()})")
    print_wires(wires)
    print(_bound_line(a, source, b, lights, worst, f"for texels with reference L <= {b.lum_max:g}"))
    return EXIT_OK


def _show_shader(a) -> int:
    """datapath show for the shader datapath: its wire table (float formats) and its bound, the worst over the
    study's lights on --ptm or the embedded synthetic PTM (frames whose run overflows are outside it)."""
    stage = rtl_model.STAGES["shader"]
    cfg = stage.configure(a.preset, a.settings)
    wires = stage.wires(cfg)
    p, source = _bound_ptm(a)
    import reports

    lights = _bound_lights(a, reports)
    r_max = int(p.rgb.max()) if p.kind == "LRGB" else None
    b, worst = _worst_bound(lights, lambda light: rtl_model.shader.shader_bound(cfg, p.scale, p.bias, *light, r_max))
    if a.json:
        print(json.dumps({"datapath": cfg.name, "stage": "shader", "config": stage.config_dict(cfg),
                          "wires": [w.as_dict() for w in wires],
                          "bound": {"lsb": b.lsb, "lum_error": b.lum_error, "parts": b.parts,
                                    "light": list(lights[worst]), "lights": len(lights), "domain": a.domain,
                                    "on": source}}, indent=2))
        return EXIT_OK
    print(f"datapath {cfg.name}: shader datapath, every wire a float format (docs/shader.md)")
    print_wires(wires)
    print(_bound_line(a, source, b, lights, worst, "for frames whose run counts no overflow"))
    return EXIT_OK


def _worst_bound(lights, bound_of):
    """The largest of the bounds at ``lights`` (``bound_of(light)``, any bound with ``lsb``) and its index."""
    bounds = [bound_of(light) for light in lights]
    worst = max(range(len(bounds)), key=lambda i: bounds[i].lsb)
    return bounds[worst], worst


def _bound_line(a, source: str, b, lights, worst: int, domain: str) -> str:
    where = "parameter points (the square)" if a.domain == "square" else "lights"
    return (f"error bound on {source}: {b.lsb} output LSB (worst of {len(lights)} {where}, at "
            f"({lights[worst][0]:+.2f}, {lights[worst][1]:+.2f}); luminance error {b.lum_error:.4g}), {domain}")


def _bound_lights(a, reports) -> list[tuple[float, float]]:
    return reports.square_points() if a.domain == "square" else reports.dense_lights(quick=False)


def _bound_ptm(a):
    if a.ptm:
        return ptm.read_ptm(a.ptm), a.ptm
    capture, _ = ptm.synth_capture(128, 96, 50, 0)
    return ptm.fit_ptm(capture), "the embedded synthetic PTM"


def _show_lookup(a) -> int:
    """datapath show for a palette lookup: its wire tables with the colour per texel and in the table, of an
    LRGB PTM's palette and of an RGB PTM's."""
    stage = rtl_model.STAGES["lookup"]
    cfg = stage.configure(a.preset, a.settings)
    tables = {kind + form: stage.wires(cfg, form == "C_LUT", kind == "RGB ")
              for kind in ("", "RGB ") for form in ("LUT", "C_LUT")}
    if a.json:
        print(json.dumps({"datapath": cfg.name, "base": cfg.base.name, "config": cfg.base.as_dict(),
                          "config_hash": cfg.base.config_hash(),
                          "wires": {f: [w.as_dict() for w in ws] for f, ws in tables.items()}}, indent=2))
        return EXIT_OK
    print(f"datapath {cfg.name}: palette lookup on {cfg.base.name} (config hash {cfg.base.config_hash()}); its image "
          f"is {cfg.base.name}'s on the expanded PTM, bit for bit, so its error bound is {cfg.base.name}'s")
    for form, wires in tables.items():
        what = {"LUT": "colour per texel", "C_LUT": "colour in the table",
                "RGB LUT": "an RGB PTM: a table of polynomials, an index per channel",
                "RGB C_LUT": "an RGB PTM: entries of three polynomials, an index per texel"}[form]
        print(f"\nPTM_{form.split()[-1]} ({what}):")
        print_wires(wires)
    return EXIT_OK


def print_wires(wires) -> None:
    """A wire table as `datapath show` prints it: stage, when, width, signedness, format, rounding, overflow."""
    fmt = [w.text + (f" x{w.lanes}" if w.lanes > 1 else "") for w in wires]
    fw = max(len(t) for t in fmt + ["format"])
    rw = max(len(w.rounding) for w in wires)
    print(f"{'stage':<15} {'when':<6} {'bits':>4}  {'sign':<8} {'format':<{fw}} {'rounding':<{rw}} overflow")
    for w, text in zip(wires, fmt):
        sign = "float" if w.float_format else ("signed" if w.signed else "unsigned")  # a float wire: its bit pattern
        print(f"{w.stage:<15} {w.when:<6} {w.bits:>4}  {sign:<8} "
              f"{text:<{fw}} {w.rounding:<{rw}} {w.overflow}")
