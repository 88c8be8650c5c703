"""The report's hardware-throughput section (`ptmsim report --timing PART`): each evaluation preset placed and
routed on an FPGA part at the fewest pipeline cuts that meet 100 MHz (`hdl.timing_search`), its throughput
(Fmax x texels per clock) beside its synthesised area, the seed's 6.5 Mpixel/s and the same datapath's
OpenCL kernel measured in the report's throughput section; docs/hdl.md, "Throughput against area, in the
report"."""

from __future__ import annotations

from pathlib import Path

import rtl_model

from ._bench import SEED_MPIXELS
from ._plots import hardware_pareto

__all__ = ["hardware_section", "render_hardware", "TARGET_MHZ", "TEXELS_PER_CLOCK"]

#: The clock each design is placed and routed against, and that the cut search aims at (issue 23's target).
TARGET_MHZ = 100.0

#: Every evaluation design accepts one texel per clock (in_valid every cycle, no stall without flow
#: control: docs/hdl.md, "Pipeline"), so its throughput is its clock.
TEXELS_PER_CLOCK = 1


def _kernel_mpixels(throughput: dict | None, name: str) -> float | None:
    """The OpenCL kernel of preset ``name`` at the largest size the report timed, in Mpixel/s."""
    if not throughput:
        return None
    figures = [f for f in throughput["figures"] if f["engine"] == f"opencl {name}"]
    return max(figures, key=lambda f: f["size"])["mpixels_per_s"] if figures else None


def hardware_section(part: str, out: Path, throughput: dict | None = None, names=None, progress=None) -> dict:
    """Each preset in ``names`` (default every evaluation preset) as a team integrates it (its result ports
    only: `hdl.generate(..., observe=False)`), timed on ``part`` at the fewest cuts meeting `TARGET_MHZ`
    (inside the pin wrapper where its ports outnumber the part's pins), its generic area synthesised
    (cached), and the plot of throughput against area."""
    import hdl

    rows = []
    names = list(names or rtl_model.PRESETS)
    for i, name in enumerate(names):
        cfg = rtl_model.preset(name)
        wrap = hdl.port_bits(hdl.generate(cfg, observe=False)) > hdl.PARTS[part].ios
        tried = hdl.timing_search(cfg, part, TARGET_MHZ, wrap=wrap,
                                  design_for=lambda k, cfg=cfg: hdl.generate(cfg, observe=False, cuts=k))
        design, t = tried[-1]
        area = hdl.synthesise(design)["gate_equivalents"]  # fpga_timing has run Yosys: it is installed
        mtexels = t.fmax_mhz * TEXELS_PER_CLOCK
        kernel = _kernel_mpixels(throughput, name)
        rows.append({"name": name, "top": design.top, "cuts": len(tried) - 1, "latency": design.latency,
                     "fmax_mhz": t.fmax_mhz, "met": t.fmax_mhz >= TARGET_MHZ, "tried_mhz": [x.fmax_mhz for _, x in tried],
                     "wrapped": t.wrapped,
                     "texels_per_clock": TEXELS_PER_CLOCK, "mtexels_per_s": mtexels, "gate_equivalents": area,
                     "utilisation": t.utilisation, "critical": f"{t.critical_from} -> {t.critical_to}",
                     "vs_seed": mtexels / SEED_MPIXELS, "kernel_mpixels_per_s": kernel,
                     "vs_kernel": mtexels / kernel if kernel else None, "tools": t.tools})
        if progress:
            progress("hardware timing", i + 1, len(names))
    return {"part": part, "part_title": hdl.PARTS[part].title, "target_mhz": TARGET_MHZ, "rows": rows,
            "seed_mpixels_per_s": SEED_MPIXELS, "plot": hardware_pareto(rows, out / "hardware.png", part)}


def render_hardware(h: dict) -> list[str]:
    """The section's markdown lines."""
    def num(x, spec):
        return "-" if x is None else format(x, spec)

    tools = h["rows"][0]["tools"] if h["rows"] else {}
    L = [f"## Hardware throughput on {h['part_title']}", "",
         f"Each evaluation preset's RTL placed and routed on the {h['part_title']} ({tools.get('nextpnr', '?')}, "
         f"{tools.get('yosys', '?')}; one placer seed; the result ports only, inside the pin wrapper where they "
         f"outnumber the part's pins: marked *w*) against a {h['target_mhz']:g} MHz clock, "
         "at the fewest pipeline cuts that meet it (`ptmsim hdl timing --target-mhz`; a cut changes no wire's "
         f"value). Every design takes {TEXELS_PER_CLOCK} texel per clock, so its throughput is its Fmax in "
         "Mtexel/s; beside it the seed's 6.5 Mpixel/s (MMX on a 1 GHz CPU) and the same datapath's OpenCL "
         "kernel as this report's throughput section measured it on this machine. Area: Yosys's generic flow, "
         "the cut design (gate equivalents).", "",
         "| datapath | cuts | stages | Fmax (MHz) | Mtexel/s | x seed | OpenCL kernel (Mpixel/s) | x kernel "
         "| area (GE) | Mtexel/s per kGE |",
         "|---|---|---|---|---|---|---|---|---|---|"]
    for r in h["rows"]:
        per_kge = r["mtexels_per_s"] / (r["gate_equivalents"] / 1000) if r["gate_equivalents"] else None
        met = "" if r["met"] else " (not met)"
        L.append(f"| {r['name']}{' *w*' if r.get('wrapped') else ''} | {r['cuts']} | {r['latency']} | {r['fmax_mhz']:.1f}{met} "
                 f"| {r['mtexels_per_s']:.1f} | {r['vs_seed']:.1f} | {num(r['kernel_mpixels_per_s'], '.1f')} "
                 f"| {num(r['vs_kernel'], '.2f')} | {num(r['gate_equivalents'], '.0f')} | {num(per_kge, '.2f')} |")
    L += ["", f"![throughput against area]({h['plot']})", ""]
    return L
