"""`ptmsim verify`: the float reference, the model and the OpenCL kernel side by side, per preset."""

from __future__ import annotations

import json

import engines
import ptm
import rtl_model

from .._args import EXIT_BAD_INPUT, EXIT_OK, bounded_int, config, datapath_args

NAME = "verify"
HELP = "float reference, model and OpenCL kernel side by side, per preset"
DESCRIPTION = ("Evaluate each datapath with the bit-accurate model and the OpenCL kernel under a set of lights "
               "(inside the unit disk, on its rim and extrapolated), report whether they agree bit for bit (or the "
               "first mismatching texel and stage), and the error of each against the float64 reference with its "
               "bound. Exit status 1 if any engine disagrees.")


def add_arguments(s) -> None:
    s.add_argument("--ptm", metavar="FILE.ptm", help="PTM to verify on (default: the embedded synthetic PTM)")
    s.add_argument("--datapath", nargs="+", default=list(rtl_model.PRESETS), metavar="PRESET",
                   help=f"presets to verify (default all: {' '.join(rtl_model.PRESETS)})")
    datapath_args(s, preset_flag=False)
    s.add_argument("--lights", type=bounded_int("--lights", 1, 1000), default=12, metavar="N",
                   help="number of lights, 1..1000 (default 12)")
    s.add_argument("--json", action="store_true", help="print the result as one JSON document")


def run(a) -> int:
    import kernels

    if a.ptm:
        p, source = ptm.read_ptm(a.ptm), a.ptm
    else:
        capture, _ = ptm.synth_capture(128, 96, 50, 0)
        p, source = ptm.fit_ptm(capture), "the embedded synthetic PTM"
    lights = engines.verify_lights(a.lights)
    session = kernels.Session(p)
    say = (lambda *x, **k: None) if a.json else print
    device = kernels.device_label(session.ctx.devices[0])
    say(f"verifying on {source} ({p.kind} {p.width}x{p.height}), {len(lights)} lights, the kernels on {device}")
    say(f"{'datapath':<12} {'model = kernel':<16} {'max err':>8} {'mean err':>9} {'exact':>8} {'in domain':>10} "
        f"{'bound':>6}")
    rows = []
    for name in a.datapath:
        row = engines.verify_datapath(p, config(name, a.settings), lights, session)
        stats, mismatches = row["errors"], row["mismatches"]
        agree = "bit-exact" if not mismatches else f"{len(mismatches)} of {row['lights']} differ"
        say(f"{row['datapath']:<12} {agree:<16} {stats.max_abs:>8} {stats.mean:>+9.3f} "
            f"{100 * stats.exact_fraction:>7.2f}% {row['worst_in_domain']:>10} {row['bound_lsb']:>6}")
        for r in mismatches[:1]:
            say(f"  {r}")
        rows.append(dict(row, errors=stats.as_dict()))
    if a.json:
        print(json.dumps({"ptm": source, "device": device, "kind": p.kind, "width": p.width, "height": p.height,
                          "lights": [list(l) for l in lights], "datapaths": rows}, indent=2))
    else:
        say("errors: output - float64 reference in LSBs, over all texels; 'in domain' is the worst error where "
            "the bound applies (reference L within the luminance wire, no overflow before it)")
    return EXIT_BAD_INPUT if any(not r["bit_exact"] for r in rows) else EXIT_OK
