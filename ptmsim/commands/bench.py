"""`ptmsim bench`: throughput of every engine, measured in one run on this machine."""

from __future__ import annotations

import json

import kernels  # its ENGINES; pyopencl is imported only when a kernel runs
import ptm

from .._args import EXIT_OK, bounded_float, bounded_int

NAME = "bench"
HELP = "throughput of every engine, measured in one run on this machine"
DESCRIPTION = ('Time the float64 reference, the numpy model and the OpenCL kernels of each datapath, the float32 kernel '
               'and roofline probes (OpenCL copies of the bytes one frame moves) on random LRGB PTMs, and the OpenCL '
               'kernels on random RGB PTMs against their own probe, a different light every frame. Engines of a size are'
               ' timed in 7 interleaved rounds after a warm-up; a figure is the median time per frame, over at least '
               '--seconds, and the roofline fraction the median over the rounds of probe time / engine time. Prints '
               "Mpixel/s, GB/s, the fraction of the roofline with its lowest and highest round (how far this run's "
               "rounds disagree: on a shared machine, more --seconds narrows it), the widest registers of the work-item"
               " loop PoCL compiled (zmm, ymm, xmm or gpr: not vectorised) and the ratio to the seed's 6.5 "
               'Mpixel/s (MMX, 1 GHz CPU). With --explain ENGINE: what PoCL compiled for one engine, counted '
               '(docs/kernels.md).')


def add_arguments(s) -> None:
    s.add_argument("--sizes", nargs="+", type=bounded_int("--sizes", 8, 8192), default=[256, 1024, 4096], metavar="N",
                   help="PTM side lengths in texels, 8..8192 each (default 256 1024 4096)")
    s.add_argument("--seconds", type=bounded_float("--seconds", 0.001, 60.0), default=None,
                   help="minimum time per figure, 0.001..60 (default 0.3; with --explain, the time the engine "
                        "and its probe are timed for, default 3)")
    s.add_argument("--quick", action="store_true", help="sizes 256 and 1024 only")
    s.add_argument("--no-opencl", action="store_true", help="numpy engines only")
    s.add_argument("--json", action="store_true", help="print the figures as one JSON document instead")
    s.add_argument("--engines", nargs="+", metavar="NAME", default=None,
                   help="time only the engines these name, with their roofline probes: an architecture (mmx, vlsi, "
                        "...), a stage (normals, gain, specular, mip, lookup), a lookup preset (mmx-lut, ...), float32, "
                        "reference, palettise or JPEG-LS"),
    s.add_argument("--explain", metavar="ENGINE", choices=kernels.ENGINES,
                   help="instead of the table: build and time one OpenCL engine (%(choices)s) at the last "
                        "--sizes value (default 4096), disassemble the work-item loop PoCL compiled, count its "
                        "instructions per texel by vector width, show the vectoriser's remarks and set the "
                        "measured rate against its roofline probe and the core's issue rate")
    s.add_argument("--rgb", action="store_true", help="with --explain: the RGB-PTM kernel")
    s.add_argument("--listing", action="store_true", help="with --explain: print the work-item loop's instructions")


def run(a) -> int:
    return _explain(a) if a.explain else _table(a)


def _table(a) -> int:
    import reports

    if a.rgb or a.listing:
        raise ptm.PtmError("--rgb and --listing go with --explain ENGINE")

    sizes = [256, 1024] if a.quick else a.sizes
    if any(n < 1 or n > 8192 for n in sizes):
        raise ptm.PtmError(f"sizes must lie in 1..8192, got {sizes}")
    reference = {}

    def show(fig):
        if fig.engine.endswith("reference"):
            reference[fig.size] = fig.mpixels_per_s
        if a.json:
            return
        ratio = f"{fig.mpixels_per_s / reference[fig.size]:.1f}" if fig.size in reference else "-"
        roof = f"{100 * fig.roofline_fraction:6.1f}%" if fig.roofline_fraction is not None else "      -"
        spread = fig.fraction_range
        spread = f"{100 * spread[0]:.0f}-{100 * spread[1]:.0f}%" if spread else "-"
        print(f"{fig.engine:<36} {fig.size:>5}^2 {fig.mpixels_per_s:>10.1f} {fig.gb_per_s:>7.2f} {roof:>9} "
              f"{spread:>10} {fig.loop or '-':>5} {ratio:>8} {fig.mpixels_per_s / reports.SEED_MPIXELS:>9.1f}",
              flush=True)

    if not a.json:
        print(f"machine: {reports.machine_name()}")
        if not a.no_opencl:
            dev = reports.device_facts()
            print(f"OpenCL device: {dev['device']}" + (f", compiling for {dev['target_cpu']}" if dev["target_cpu"]
                                                       else ""))
        print(f"{'engine':<36} {'size':>7} {'Mpixel/s':>10} {'GB/s':>7} {'roofline':>9} {'rounds':>10} {'loop':>5} "
              f"{'x ref':>8} {'x seed':>9}")
    result = reports.run_bench(sizes, 0.3 if a.seconds is None else a.seconds, opencl=not a.no_opencl, progress=show,
                               subjects=a.engines)
    if a.json:
        doc = dict(result, figures=[f.as_dict() for f in result["figures"]])
        print(json.dumps(doc, indent=2))
        return EXIT_OK
    for size, up in result["upload_seconds"].items():
        if up is not None:
            print(f"upload of the {size}^2 PTM to the device: {up * 1e3:.1f} ms (once, not per frame)")
    return EXIT_OK


def _explain(a) -> int:
    import reports

    size = a.sizes[-1]  # the default sizes end at 4096
    e = kernels.explain(a.explain, size, rgb_ptm=a.rgb, seconds=3.0 if a.seconds is None else a.seconds)
    if a.json:
        print(json.dumps(dict(e.as_dict(), machine=reports.machine_name()), indent=2, default=str))
        return EXIT_OK
    code = e.engine_code
    loop = code.work_item_loop
    print(f"machine: {reports.machine_name()}")
    print(f"{a.explain} at {size}^2 texels ({'RGB' if a.rgb else 'LRGB'} PTM): kernel {code.kernel}, PoCL "
          f"specialisation {code.specialisation}")
    for text, count in sorted(e.remarks.items(), key=lambda kv: -kv[1]):
        print(f"  remark ({count}x): {text}")
    if loop is None:
        print("no loop found in the work-group function")
        return EXIT_OK
    _print_loop(e, loop, e.summary())
    _print_rates(e, e.summary())
    if a.listing:
        print("\n".join("  " + line for line in code.listing))
    return EXIT_OK


def _print_loop(e, loop, sm: dict) -> None:
    """The work-item loop PoCL compiled, counted."""
    widths = ", ".join(f"{w} {loop.by_width[w]}" for w in ("zmm", "ymm", "xmm", "gpr") if loop.by_width.get(w))
    print(f"work-item loop: {loop.instructions} instructions per iteration, {sm['texels_per_iteration']} texels per "
          f"iteration ({'vectorised, ' + sm['width'] if sm['vectorised'] else 'NOT vectorised'})")
    print(f"  {sm['instructions_per_texel']:.2f} instructions per texel, {sm['vector_per_texel']:.2f} of them vector; "
          f"by register: {widths}; {loop.memory} with a memory operand")
    print(f"  {loop.shuffles / sm['texels_per_iteration']:.2f} shuffles per texel (widen, narrow, insert, extract, "
          f"permute: port 5 only, one per cycle)")
    if loop.calls:
        print(f"  {loop.calls} calls to functions PoCL did not inline (see the remarks): their instructions are "
              "not counted, and a call keeps the loop scalar")


def _print_rates(e, sm: dict) -> None:
    """The measured rate against the roofline probe, the core's issue bounds and the port model."""
    print(f"measured: {e.mpixels_per_s:.1f} Mpixel/s, {100 * sm['roofline_fraction']:.1f}% of its roofline probe "
          f"({e.probe_mpixels_per_s:.1f} Mpixel/s, interleaved in the same run)")
    if "cycles_per_iteration" in sm:
        clock = (f"the measured {sm['ghz']:.2f} GHz (a chain of one-cycle operations timed; "
                 f"{e.ghz:.2f} nominal)" if e.measured_ghz else f"the nominal {sm['ghz']:.2f} GHz")
        print(f"at {clock} on {e.cores} cores: {sm['cycles_per_iteration']:.1f} cycles per "
              f"iteration, {sm['vector_per_cycle']:.2f} vector, {sm['shuffles_per_cycle']:.2f} shuffle and "
              f"{sm['instructions_per_cycle']:.2f} instructions per cycle per core")
        print(f"  issue bounds per iteration: {sm['bound_cycles']['vector']:.1f} cycles for the vector instructions "
              f"(2 per cycle at 512 bits, ports 0 and 5; 3 narrower), {sm['bound_cycles']['shuffle']:.1f} for the "
              f"shuffles (port 5), {sm['bound_cycles']['front end']:.1f} for all instructions (5 per cycle); the "
              f"measured {sm['cycles_per_iteration']:.1f} is {sm['cycles_per_iteration'] / sm['bound_cycles']['max']:.2f}x "
              "the largest (near 1: bound by that stream; well above: by memory or latency)")
    pm = e.port_model or {}
    if "cycles_per_iteration" not in pm:  # always say why: the reason is otherwise only in --json
        print(f"  port model: none ({pm.get('missing', 'not run')})")
    else:
        busiest = ", ".join(f"{k} {v:.1f}" for k, v in list(pm["ports"].items())[:3])
        line = (f"  port model ({pm['tool']} -mcpu={pm['cpu']}: ports, latencies and dependencies, memory ideal): "
                f"{pm['cycles_per_iteration']:.1f} cycles per iteration; busiest resources per iteration: {busiest}")
        if "cycles_per_iteration" in sm:
            line += (f"; the measured {sm['cycles_per_iteration']:.1f} is "
                     f"{sm['cycles_per_iteration'] / pm['cycles_per_iteration']:.2f}x the model")
        print(line)
    if "one_core_cycles_per_iteration" in sm:
        line = (f"  on one core (PoCL on one thread): {e.one_core_mpixels_per_s:.1f} Mpixel/s, "
                f"{sm['one_core_cycles_per_iteration']:.1f} cycles per iteration")
        if "cycles_per_iteration" in pm:
            line += f", {sm['one_core_cycles_per_iteration'] / pm['cycles_per_iteration']:.2f}x the port model"
        print(line + f"; two cores ran {e.mpixels_per_s / e.one_core_mpixels_per_s:.2f}x one")
