"""`ptmsim report`: the main job: error budget, precision sweep, throughput; writes a report."""

from __future__ import annotations

from pathlib import Path

import ptm

from .._args import BARS, EXIT_OK, bounded_int, force_arg

NAME = "report"
HELP = "the main job: error budget, precision sweep, throughput; writes a report"
DESCRIPTION = ('Fit each capture, then for every input: the error budget (fit, 8-bit quantisation, each datapath, the '
               'float32 kernel, the viewers), a precision sweep with its Pareto front and cheapest config, error against'
               " light direction, throughput of every engine, and the seed's claims measured. Writes index.md, "
               'results.json and PNG plots. With no --capture or --ptm, uses the embedded synthetic capture.')


def add_arguments(s) -> None:
    s.add_argument("--capture", action="append", default=[], metavar="FILE.lp",
                   help="a capture to fit and include (repeatable)")
    s.add_argument("--ptm", action="append", default=[], metavar="FILE.ptm", help="a PTM to include (repeatable)")
    s.add_argument("--out", default="reports/latest", metavar="DIR", help="output folder (default reports/latest)")
    s.add_argument("--seed", type=bounded_int("--seed", 0, 2**63 - 1), default=0, help="seed of the synthetic capture, 0..2^63-1")
    s.add_argument("--quick", action="store_true", help="smaller capture, light sets, sweep and benchmark, slow engines timed once (about 30 s)")
    s.add_argument("--no-synthetic", action="store_true", help="leave out the synthetic capture")
    area = s.add_mutually_exclusive_group()
    area.add_argument("--area", dest="area", action="store_true", default=None,
                      help="synthesise with Yosys the swept configs the area Pareto front can need and estimate "
                           "the rest (the default without --quick, when Yosys is installed; cached, so only the "
                           "first report pays for it: 31 of 87 configs, under 2 minutes here)")
    area.add_argument("--no-area", dest="area", action="store_false", help="skip synthesis")
    import hdl

    # the ECP5 parts: vlsi-texel fits no iCE40 (and one preset that does not fit would end the report)
    s.add_argument("--timing", choices=[k for k, p in hdl.PARTS.items() if p.family == "ecp5"], default=None,
                   metavar="PART",
                   help="also place and route every evaluation preset on this FPGA part (one of %(choices)s) at the "
                        "fewest pipeline cuts that meet 100 MHz, for a hardware-throughput section: Fmax x texels "
                        "per clock against area, the seed's 6.5 Mpixel/s and the OpenCL kernels (nextpnr from "
                        "YoWASP; several minutes the first time, cached)")
    force_arg(s)


def run(a) -> int:
    import reports

    ptm.refuse_inputs_inside(Path(a.out), a.capture + a.ptm)
    def from_capture(name, capture, surface=None):
        fitted = ptm.fit(capture.images, capture.lights, "LRGB", progress=BARS)
        return reports.ReportInput(name, ptm.quantise(fitted), fitted, reports.FitInput(name, capture, surface))

    inputs = []
    if not a.no_synthetic and not (a.capture or a.ptm):
        w, h = (128, 96) if a.quick else (256, 192)
        capture, surface = ptm.synth_capture(w, h, 50, a.seed)
        inputs.append(from_capture("synthetic", capture, surface))
    elif not a.no_synthetic:
        capture, surface = ptm.synth_capture(128, 96, 50, a.seed)
        inputs.append(from_capture("synthetic", capture, surface))
    for lp in a.capture:
        inputs.append(from_capture(Path(lp).parent.name or Path(lp).stem, ptm.load_capture(lp, progress=BARS)))
    for f in a.ptm:
        inputs.append(reports.ReportInput(Path(f).stem, ptm.read_ptm(f)))
    if not inputs:
        raise ptm.PtmError("nothing to report on: give --capture or --ptm, or drop --no-synthetic")
    results = reports.build_report(inputs, a.out, quick=a.quick, progress=BARS, area=a.area, force=a.force,
                                   timing_part=a.timing)
    for inp in results["inputs"]:
        line = f"{inp['name']}: {inp['kind']} {inp['width']}x{inp['height']}"
        if "fit" in inp:
            o = inp["fit"]["fit"]["overall"]
            line += f", fit RMSE {o['rmse']:.2f} (PSNR {o['psnr_db']:.2f} dB)"
        print(line)
    c = results["cheapest"].get("hemisphere")
    if c:
        print(f"cheapest config with max <= 1 LSB and RMS <= 0.5 LSB inside the unit disk: {c['name']} "
              f"({c['bits']} bits)")
    c = results["cheapest"].get("hemisphere by area")
    if c:
        print(f"  by synthesised area: {c['name']} ({c['area']['gate_equivalents']:.0f} gate equivalents)")
    print(f"wrote {Path(a.out) / 'index.md'}")
    return EXIT_OK
