"""The `ptmsim` command line.

Every command exits 0 on success, 1 on bad input (one line naming the
problem, no traceback) and 2 on a usage error.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

import ptm
import rtl_model
from ptmsim import __version__

EXIT_OK, EXIT_BAD_INPUT, EXIT_USAGE = 0, 1, 2

_EPILOG = """\
examples:
  ptmsim synth -o capture/                      write the embedded synthetic capture
  ptmsim fit capture/capture.lp -o tablet.ptm   fit an LRGB PTM by SVD
  ptmsim info tablet.ptm                        header, scale, bias, byte layout
  ptmsim relight tablet.ptm --light 0.5 0.5 -o lit.png
  ptmsim relight tablet.ptm --light 1.6 0 -o extrapolated.png   (|l| > 1 is allowed)
  ptmsim relight tablet.ptm --light 0.5 0.5 --engine model --datapath vlsi --set acc_bits=24 -o hw.png
  ptmsim datapath list                          the datapath presets
  ptmsim datapath show mmx                      its wire table and error bound
  ptmsim hdl generate --datapath vlsi -o rtl/   its SystemVerilog, port map and testbench
  ptmsim hdl cost --datapath mmx-wide           its synthesised area, stage by stage (Yosys)
  ptmsim report --out reports/latest            the main job (what `make run` runs)

Light (lu, lv) is the projection of the unit light vector onto the image:
lu toward the right edge, lv toward the top edge.
"""


def _build_parser() -> argparse.ArgumentParser:
    import kernels  # its ENGINES; pyopencl is imported only when a kernel runs

    p = _Parser(
        prog="ptmsim",
        description="Polynomial texture maps: read, write, fit and relight HP .ptm files, "
                    "and report on their accuracy.",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"ptmsim {__version__}")
    p.add_argument("--max-texels", type=_bounded_int("--max-texels", 1, 1 << 40), default=None, metavar="N",
                   help=f"refuse .ptm files above N texels before decoding them (default "
                        f"{ptm.DEFAULT_MAX_TEXELS}, or PTMSIM_MAX_TEXELS)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=_Parser)

    s = sub.add_parser("info", help="describe a .ptm file: format, size, scale, bias, byte layout",
                       description="Print a .ptm file's header and where each part of its payload lies.")
    s.add_argument("file", metavar="FILE.ptm")
    s.add_argument("--json", action="store_true", help="print the result as one JSON document")
    s.set_defaults(func=_cmd_info)

    s = sub.add_parser("fit", help="fit a PTM to a capture (images + .lp light file) by SVD",
                       description="Least-squares fit of the biquadratic PTM to every texel of a capture "
                                   "(SVD pseudo-inverse computed once per light set), quantised to 8 bits "
                                   "with per-coefficient scale and bias.")
    s.add_argument("capture", metavar="CAPTURE.lp", help="light file; image paths are relative to its folder")
    s.add_argument("-o", "--output", required=True, metavar="OUT.ptm")
    s.add_argument("--format", default="LRGB", choices=["LRGB", "RGB", "LUM", "JPEG_LRGB", "JPEG_RGB", "JPEGLS_LRGB",
                                                        "JPEGLS_RGB"],
                   help="file format (default LRGB: luminance polynomial plus colour; LUM: the grey level's "
                        "polynomial alone, no colour)")
    s.add_argument("--version-tag", default="PTM_1.2", choices=list(ptm.VERSIONS),
                   help="file version (PTM_1.1 and 1.0 interleave LRGB texels; default PTM_1.2)")
    s.add_argument("--pow2-scale", action="store_true", help="round scales up to powers of two, as HP's files do")
    s.add_argument("--quality", type=_bounded_int("--quality", 1, 100), default=95,
                   help="JPEG quality for the JPEG formats, 1..100 (default 95)")
    s.add_argument("--near", type=_bounded_int("--near", 0, 32), default=0,
                   help="JPEG-LS formats: NEAR, the largest error per byte, 0..32 (default 0: lossless)")
    s.add_argument("--max-error", type=_bounded_int("--max-error", 0, 255), default=8,
                   help="JPEG formats: texels decoded more than this many LSB off are stored exactly (default 8)")
    s.add_argument("--no-predict", action="store_true", help="JPEG formats: do not code planes against each other")
    s.set_defaults(func=_cmd_fit)

    s = sub.add_parser("relight", help="relight a PTM under a light and write a PNG",
                       description="Evaluate the PTM under light (lu, lv) with the float64 reference or a "
                                   "viewer's compatibility profile, and write an 8-bit RGB PNG.")
    s.add_argument("file", metavar="FILE.ptm")
    s.add_argument("--light", nargs=2, type=_bounded_float("--light", -ptm.MAX_LIGHT, ptm.MAX_LIGHT), required=True,
                   metavar=("LU", "LV"), help=f"light projection, each within +-{ptm.MAX_LIGHT:g} (outside the unit "
                                              "disk extrapolates); any float spelling, -1e-3 included")
    s.add_argument("-o", "--output", required=True, metavar="OUT.png")
    s.add_argument("--profile", default="canonical", choices=list(ptm.PROFILES),
                   help="reference engine: canonical float64, rounded (default); rtiviewer: RTIViewer's float32 "
                        "rendering byte for byte (it clamps the light to the unit disk); jpview: the HP Java "
                        "viewer's integer arithmetic")
    s.add_argument("--engine", default="reference", choices=["reference", "model", "opencl"],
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
    _datapath_args(s)
    s.set_defaults(func=_cmd_relight)

    s = sub.add_parser("compress", help="the smallest stored form whose relit error stays within K grey levels",
                       description="Try JPEG-LS at NEAR K down to 0 and JPEG at qualities 50-95 with side records "
                                   "(docs/formats.md), read each back, relight it under 25 lights in the unit disk "
                                   "and keep the smallest whose largest error in the canonical reference's output "
                                   "bytes is at most --max-error. Lossless JPEG-LS always qualifies. The bound "
                                   "holds over those lights, not every light.")
    s.add_argument("file", metavar="FILE.ptm")
    s.add_argument("-o", "--output", required=True, metavar="OUT.ptm")
    s.add_argument("--max-error", type=_bounded_int("--max-error", 0, 255), required=True, metavar="K",
                   help="largest relit error allowed, grey levels 0..255")
    s.set_defaults(func=_cmd_compress)

    s = sub.add_parser("palettise", help="a palettised PTM: K-means table of coefficient vectors, one index per texel",
                       description="The seed's palettes (docs/palettes.md): K-means (scikit-learn, seeded) over the "
                                   "texels' dequantised coefficient vectors (and colour, with --colour-in-table), "
                                   "every texel then indexing its nearest entry. Writes PTM_FORMAT_PTM_LUT (colour "
                                   "per texel) or PTM_FORMAT_PTM_C_LUT (colour in the table) and prints the error "
                                   "against the input: largest byte error and the relit error over 25 lights in "
                                   "the unit disk. LRGB PTMs only.")
    s.add_argument("file", metavar="FILE.ptm")
    s.add_argument("-o", "--output", required=True, metavar="OUT.ptm")
    s.add_argument("--entries", type=_bounded_int("--entries", 2, ptm.MAX_ENTRIES), required=True, metavar="K",
                   help=f"table entries, 2..{ptm.MAX_ENTRIES} (fewer when the PTM has fewer distinct vectors)")
    s.add_argument("--colour-in-table", action="store_true",
                   help="cluster coefficients and colour together, one index per texel (PTM_C_LUT)")
    s.add_argument("--seed", type=_bounded_int("--seed", 0, 2**31 - 1), default=0,
                   help="K-means seed (default 0): the same seed gives the same file")
    s.set_defaults(func=_cmd_palettise)

    s = sub.add_parser("bump2ptm", help="a bump map (normal map or height map) as a PTM",
                       description="The seed's bump maps as PTMs (docs/bumpmaps.md): for every quantised normal "
                                   "the biquadratic that best fits max(N.L, 0) (plus (N.H)^N with --specular) over a "
                                   "dense hemisphere of lights, built once as a table over the normal map's x and y "
                                   "bytes, then looked up per texel. An RGB image is read as a normal map (N = 2 b / "
                                   "255 - 1; x right, y up), a grey one as a height map (normals by central "
                                   "differences). Prints the fit error against direct shading.")
    s.add_argument("file", metavar="NORMALS.png|HEIGHT.png")
    s.add_argument("-o", "--output", required=True, metavar="OUT.ptm")
    s.add_argument("--specular", type=_bounded_float("--specular", 1e-3, 1000.0), default=None, metavar="N",
                   help="add a Blinn highlight (N.H)^N, 0 < N <= 1000")
    s.add_argument("--height-scale", type=_bounded_float("--height-scale", 1e-6, 1e6), default=1.0, metavar="S",
                   help="a height map's units per grey level, relative to a pixel (default 1)")
    s.set_defaults(func=_cmd_bump2ptm)

    s = sub.add_parser("mip", help="every mip-map level of a PTM down to 1x1, as .ptm files",
                       description="A 2x2 box filter level by level (odd sides repeat their last row or column; "
                                   "docs/mipmaps.md): --method float averages the dequantised coefficients and "
                                   "quantises each level with its own scale and bias; --method bytes sums the four "
                                   "bytes and rounds (the hardware way, scale and bias kept). Writes "
                                   "DIR/level_00.ptm (the input) .. level_NN.ptm (1x1), atomically.")
    s.add_argument("file", metavar="FILE.ptm")
    s.add_argument("-o", "--output", required=True, metavar="DIR")
    s.add_argument("--method", default="float", choices=["float", "bytes"], help="default float")
    s.add_argument("--rounding", default="RND", choices=["RND", "TRN"],
                   help="--method bytes: (s + 2) >> 2 (RND, default) or s >> 2 (TRN)")
    _force_arg(s)
    s.set_defaults(func=_cmd_mip)

    s = sub.add_parser("normals", help="surface normals of a PTM (or by photometric stereo) as a normal map",
                       description="Each texel's normal: where the PTM's polynomial is largest over the unit disk "
                                   "(--method ptm: the seed's stationary point where it is a maximum inside the "
                                   "disk, else the maximum on its rim), or least-squares photometric stereo from "
                                   "the capture's photographs (--method ps). Written as a normal map (x toward "
                                   "image right, y toward image top, z toward the viewer; RGB = round(m (N + 1) "
                                   "/ 2)), optionally as float32 .npy; prints how many texels took each path.")
    s.add_argument("file", metavar="FILE.ptm")
    s.add_argument("-o", "--output", required=True, metavar="OUT.png")
    s.add_argument("--method", default="ptm", choices=["ptm", "ps"],
                   help="ptm: from the PTM's polynomials (default); ps: photometric stereo from --capture")
    s.add_argument("--capture", metavar="CAPTURE.lp", help="the capture's light file (--method ps); its images "
                                                         "must be the PTM's size")
    s.add_argument("--npy", metavar="FILE.npy", help="also write the normals as float32 (H, W, 3), top-down")
    s.add_argument("--bits", type=int, choices=[8, 16], default=8, help="PNG bits per channel (default 8)")
    s.add_argument("--truth", metavar="NORMALS.npy",
                   help="ground-truth normals (ptmsim synth writes normals.npy): print the angular error")
    s.add_argument("--engine", default="reference", choices=["reference", "model", "opencl"],
                   help="--method ptm: reference, float64 (default); model: the fixed-point normals datapath "
                        "(rtl_model.normals, LRGB PTMs), its rim texels (out of the hardware's scope) from the "
                        "float64 rim maximum; opencl: the same datapath as an OpenCL kernel (bit-exact)")
    s.add_argument("--datapath", metavar="NAME", help="normals datapath preset for --engine model: "
                                                      + ", ".join(rtl_model.normals.NORMALS_PRESETS)
                                                      + " (default normals)")
    s.add_argument("--set", dest="settings", action="append", default=[], metavar="FIELD=VALUE",
                   help="change one field of the normals datapath (scale_fmt, quot_frac, div_round, sqrt, "
                        "sqrt_round, sqrt_table_bits); repeatable")
    s.set_defaults(func=_cmd_normals)

    s = sub.add_parser("datapath", help="list the datapath presets, or show one's wire table and error bound",
                       description="The fixed-point datapaths rtl_model simulates (docs/datapath.md).")
    dsub = s.add_subparsers(dest="datapath_command", metavar="ACTION", required=True, parser_class=_Parser)
    d = dsub.add_parser("list", help="the presets by name")
    d.set_defaults(func=_cmd_datapath_list)
    d = dsub.add_parser("show", help="a config's wire table (width, signedness, rounding, overflow of every wire) "
                                     "and its error bound",
                        description="Print the wire table of a preset (with any --set changes) and its error bound "
                                    "against the float64 reference: the worst over a hemisphere light grid and an "
                                    "extrapolated ring, on --ptm or the embedded synthetic PTM.")
    d.add_argument("preset", metavar="PRESET", nargs="?", default=None)
    _datapath_args(d, preset_flag=False)
    d.add_argument("--ptm", metavar="FILE.ptm", help="PTM for the error bound (default: the synthetic capture's)")
    d.add_argument("--json", action="store_true", help="print the config, wire table and bound as one JSON document")
    d.set_defaults(func=_cmd_datapath_show)

    s = sub.add_parser("synth", help="write the deterministic synthetic capture (PNG images + .lp)",
                       description="A procedural clay tablet with wedge impressions, albedo variation, cast "
                                   "shadows and a little specular, under a dome of lights in rings down to "
                                   "grazing. The same seed gives the same bytes.")
    s.add_argument("-o", "--output", required=True, metavar="DIR")
    s.add_argument("--seed", type=_bounded_int("--seed", 0, 2**63 - 1), default=0, help="0..2^63-1 (default 0)")
    s.add_argument("--size", nargs=2, type=_bounded_int("--size", 2, 8192), default=(256, 192), metavar=("W", "H"),
                   help="image size, each side 2..8192 (default 256 192)")
    s.add_argument("--lights", type=_bounded_int("--lights", 6, 1000), default=50,
                   help="number of lights, 6..1000 (default 50)")
    _force_arg(s)
    s.set_defaults(func=_cmd_synth)

    s = sub.add_parser("verify", help="float reference, model and OpenCL kernel side by side, per preset",
                       description="Evaluate each datapath with the bit-accurate model and the OpenCL kernel under "
                                   "a set of lights (inside the unit disk, on its rim and extrapolated), report "
                                   "whether they agree bit for bit (or the first mismatching texel and stage), "
                                   "and the error of each against the float64 reference with its bound. Exit "
                                   "status 1 if any engine disagrees.")
    s.add_argument("--ptm", metavar="FILE.ptm", help="PTM to verify on (default: the embedded synthetic PTM)")
    s.add_argument("--datapath", nargs="+", default=list(rtl_model.PRESETS), metavar="PRESET",
                   help=f"presets to verify (default all: {' '.join(rtl_model.PRESETS)})")
    _datapath_args(s, preset_flag=False)
    s.add_argument("--lights", type=_bounded_int("--lights", 1, 1000), default=12, metavar="N",
                   help="number of lights, 1..1000 (default 12)")
    s.add_argument("--json", action="store_true", help="print the result as one JSON document")
    s.set_defaults(func=_cmd_verify)

    s = sub.add_parser("golden", help="golden vectors for RTL testbenches: generate a set, or check one",
                       description="Golden vectors: every stage of a datapath, exact to the bit, as $readmemh "
                                   "files (one fixed-width hex word per line) with a manifest.")
    gsub = s.add_subparsers(dest="golden_command", metavar="ACTION", required=True, parser_class=_Parser)
    g = gsub.add_parser("generate", help="write a vector set",
                        description="Directed corners (with values one LSB either side of each rounding tie and "
                                    "saturation threshold), seeded random texels and lights, then texels of a PTM; "
                                    "per stage an input or expected-value file, frame constants in their own "
                                    "files, manifest.json with widths, counts and sha256. The same seed and config "
                                    "give byte-identical files; the directory appears whole or not at all. "
                                    "--datapath normals or normals-table: the normals datapath's set (every wire "
                                    "of docs/reflectance.md, --set on its fields); --datapath mip or mip-trn: the "
                                    "byte mip-map datapath's (docs/mipmaps.md, --set rounding=MODE); --datapath "
                                    "mmx-lut, vlsi-lut (any PRESET-lut): the palette lookup's, both forms (colour per "
                                    "texel and in the table) over frame lights (docs/palettes.md); --datapath gain: the "
                                    "diffuse-gain stage's, specular or specular-squaring: the specular unit's "
                                    "(docs/reflectance.md; --set FIELD=V, normals.FIELD=V).")
    _datapath_args(g)
    g.add_argument("--seed", type=_bounded_int("--seed", 0, 2**63 - 1), default=0, help="0..2^63-1 (default 0)")
    g.add_argument("--out", required=True, metavar="DIR")
    g.add_argument("--ptm", metavar="FILE.ptm", help="texels for the third case kind (default: the synthetic PTM)")
    g.add_argument("--count", type=_bounded_int("--count", 1, 10**7), default=10000,
                   help="random vectors, 1..10^7 (the PTM case adds a quarter as many; default 10000)")
    g.add_argument("--npz", action="store_true", help="also write stages.npz with every file's values")
    _force_arg(g)
    g.set_defaults(func=_cmd_golden_generate)
    g = gsub.add_parser("check", help="verify a set: manifest, files, regeneration, the kernel's outputs",
                        description="Validate the manifest (every violation named), report changed, missing or "
                                    "extra files anywhere in the tree, regenerate the set from what the manifest "
                                    "records (config, seed, count, the PTM by its content hash) and compare every "
                                    "file byte for byte, then re-evaluate every output with the OpenCL kernel. "
                                    "Exit status 0 only if everything agrees.")
    g.add_argument("dir", metavar="DIR")
    g.add_argument("--ptm", metavar="FILE.ptm", help="the PTM the set was made from, when it was (checked by content)")
    g.add_argument("--no-opencl", action="store_true", help="skip the OpenCL kernel's re-evaluation")
    g.add_argument("--json", action="store_true", help="print the verdict and problems as JSON")
    g.set_defaults(func=_cmd_golden_check)

    s = sub.add_parser("hdl", help="SystemVerilog of a datapath: generate it, lint it, test it, cost it",
                       description="RTL for any valid datapath config, generated from the same wire table the model "
                                   "uses (docs/hdl.md): one top module with a valid-in/valid-out pipeline (one "
                                   "register per stage), frame registers, and an observation port per stage named "
                                   "as the golden files name it.")
    hsub = s.add_subparsers(dest="hdl_command", metavar="ACTION", required=True, parser_class=_Parser)
    h = hsub.add_parser("generate", help="write <top>.sv, its port map <top>.json and tb_<top>.sv",
                        description="Write the design, its port map (each port's role, stage, lane and latency) and "
                                    "a plain SystemVerilog testbench that checks a golden set with $readmemh (run it "
                                    "in the set's directory with -Ptb_<top>.N=<vectors>). Atomic: the directory "
                                    "appears whole or not at all.")
    _datapath_args(h)
    h.add_argument("-o", "--out", required=True, metavar="DIR")
    _force_arg(h)
    h.set_defaults(func=_cmd_hdl_generate)
    h = hsub.add_parser("lint", help="Verilator --lint-only -Wall on the generated design")
    _datapath_args(h)
    h.set_defaults(func=_cmd_hdl_lint)
    h = hsub.add_parser("test", help="run the cocotb scoreboards on the generated design (Icarus Verilog)",
                        description="Random transactions against the scalar oracle (golden.expected_stages), and, "
                                    "with --golden, every vector of a golden set: every stage compared at its "
                                    "latency. Exit status 0 only if nothing differs.")
    _datapath_args(h)
    h.add_argument("--golden", metavar="DIR", help="a set written by `ptmsim golden generate` for the same config")
    h.add_argument("--random", type=_bounded_int("--random", 0, 10**6), default=2000, metavar="N",
                   help="random transactions, 0..10^6 (default 2000)")
    h.add_argument("--seed", type=_bounded_int("--seed", 0, 2**63 - 1), default=0, help="0..2^63-1 (default 0)")
    h.set_defaults(func=_cmd_hdl_test)
    h = hsub.add_parser("cost", help="synthesised area with Yosys, per stage",
                        description="Yosys `synth` and `stat -tech cmos` (transistors; a gate equivalent is a NAND2, "
                                    "4 transistors), split into each stage's logic and the registers; with --fpga, "
                                    "`synth_ice40 -dsp` (LUT4s, carries, flip-flops, DSPs). Cached by the RTL's hash.")
    _datapath_args(h)
    h.add_argument("--fpga", action="store_true", help="also the iCE40 flow")
    h.add_argument("--json", action="store_true", help="print the result as JSON")
    h.set_defaults(func=_cmd_hdl_cost)

    s = sub.add_parser("bench", help="throughput of every engine, measured in one run on this machine",
                       description="Time the float64 reference, the numpy model and the OpenCL kernels of each "
                                   "datapath, the float32 kernel and roofline probes (OpenCL copies of the bytes "
                                   "one frame moves) on random LRGB PTMs, and the OpenCL kernels on random RGB "
                                   "PTMs against their own probe, a different light every frame. Engines of a size "
                                   "are timed in 7 interleaved rounds after a warm-up; a figure is the median time "
                                   "per frame, over at least --seconds, and the roofline fraction the median over "
                                   "the rounds of probe time / engine time. Prints Mpixel/s, GB/s, the fraction of "
                                   "the roofline with its lowest and highest round (how far this run's rounds "
                                   "disagree: on a shared machine, more --seconds narrows it) and the ratio to the "
                                   "seed's 6.5 Mpixel/s (MMX, 1 GHz CPU). With "
                                   "--explain ENGINE: what PoCL compiled for one engine, counted (docs/kernels.md).")
    s.add_argument("--sizes", nargs="+", type=_bounded_int("--sizes", 8, 8192), default=[256, 1024, 4096], metavar="N",
                   help="PTM side lengths in texels, 8..8192 each (default 256 1024 4096)")
    s.add_argument("--seconds", type=_bounded_float("--seconds", 0.001, 60.0), default=None,
                   help="minimum time per figure, 0.001..60 (default 0.3; with --explain, the time the engine "
                        "and its probe are timed for, default 3)")
    s.add_argument("--quick", action="store_true", help="sizes 256 and 1024 only")
    s.add_argument("--no-opencl", action="store_true", help="numpy engines only")
    s.add_argument("--json", action="store_true", help="print the figures as one JSON document instead")
    s.add_argument("--explain", metavar="ENGINE", choices=kernels.ENGINES,
                   help="instead of the table: build and time one OpenCL engine (%(choices)s) at the last "
                        "--sizes value (default 4096), disassemble the work-item loop PoCL compiled, count its "
                        "instructions per texel by vector width, show the vectoriser's remarks and set the "
                        "measured rate against its roofline probe and the core's issue rate")
    s.add_argument("--rgb", action="store_true", help="with --explain: the RGB-PTM kernel")
    s.add_argument("--listing", action="store_true", help="with --explain: print the work-item loop's instructions")
    s.set_defaults(func=_cmd_bench)

    s = sub.add_parser("sweep", help="a precision study you define (TOML spec), resumable, on Dask distributed",
                       description="Evaluate every config of SPEC.toml's design space (a grid or a seeded random "
                                   "sample over datapath fields) on its inputs (PTM files, captures to fit, the "
                                   "synthetic capture) under its lights, against the float64 reference. Tasks (a "
                                   "batch of configs x one input x a batch of lights) run on a Dask LocalCluster "
                                   "of --workers processes, or on the cluster at --scheduler. Each finished task "
                                   "is stored in DIR at once, so the same command after a kill resumes. Writes "
                                   "rows.parquet, rows.csv and rows.json (one row per config and input), "
                                   "pareto.png and index.md. docs/sweep.md describes the spec; "
                                   "examples/sweep-small.toml is one.")
    s.add_argument("spec", metavar="SPEC.toml", help="the sweep specification")
    s.add_argument("--out", metavar="DIR", help="output folder (needed unless --bench)")
    where = s.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="a running Dask scheduler, e.g. tcp://host:8786 (started with `dask scheduler`, "
                            "workers with `dask worker ADDRESS`)")
    where.add_argument("--workers", type=_bounded_int("--workers", 1, 256), default=None, metavar="N",
                       help="LocalCluster worker processes, 1..256 (default: one per core)")
    where.add_argument("--in-process", action="store_true", help="no Dask: run every task in this process")
    s.add_argument("--bench", action="store_true",
                   help="instead of writing results: tasks per second in this process and on a 2-worker "
                        "LocalCluster (scaling efficiency), and the scheduler's overhead per task")
    s.add_argument("--json", action="store_true", help="with --bench, print the figures as JSON")
    _force_arg(s)
    s.set_defaults(func=_cmd_sweep)

    s = sub.add_parser("report", help="the main job: error budget, precision sweep, throughput; writes a report",
                       description="Fit each capture, then for every input: the error budget (fit, 8-bit "
                                   "quantisation, each datapath, the float32 kernel, the viewers), a precision "
                                   "sweep with its Pareto front and cheapest config, error against light "
                                   "direction, throughput of every engine, and the seed's claims measured. Writes "
                                   "index.md, results.json and PNG plots. With no --capture or --ptm, uses the "
                                   "embedded synthetic capture.")
    s.add_argument("--capture", action="append", default=[], metavar="FILE.lp",
                   help="a capture to fit and include (repeatable)")
    s.add_argument("--ptm", action="append", default=[], metavar="FILE.ptm", help="a PTM to include (repeatable)")
    s.add_argument("--out", default="reports/latest", metavar="DIR", help="output folder (default reports/latest)")
    s.add_argument("--seed", type=_bounded_int("--seed", 0, 2**63 - 1), default=0, help="seed of the synthetic capture, 0..2^63-1")
    s.add_argument("--quick", action="store_true", help="smaller capture, light sets, sweep and benchmark (< 1 min)")
    s.add_argument("--no-synthetic", action="store_true", help="leave out the synthetic capture")
    area = s.add_mutually_exclusive_group()
    area.add_argument("--area", dest="area", action="store_true", default=None,
                      help="synthesise every swept config with Yosys (the default without --quick, when Yosys is "
                           "installed; cached, so only the first report pays for it: about 5 minutes here)")
    area.add_argument("--no-area", dest="area", action="store_false", help="skip synthesis")
    _force_arg(s)
    s.set_defaults(func=_cmd_report)
    return p


def _bounded_int(name: str, lo: int, hi: int):
    """An argparse type: an integer in lo..hi, refused with the option's name and range."""
    def parse(text: str) -> int:
        try:
            v = int(text) if len(text) <= 20 else None
        except ValueError:
            v = None
        if v is None or not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{text[:30]!r} is not an integer in {lo}..{hi}")
        return v

    parse.__name__ = name
    return parse


class _Bars:
    """The progress callback the domain rooms call, ``(stage, done, total)``: one tqdm bar per stage,
    on stderr, and only when stderr is a terminal (a log gets no carriage-return frames)."""

    def __init__(self):
        self.enabled = sys.stderr.isatty()
        self.stage, self.bar = None, None

    def __call__(self, stage: str, done: int, total: int | None) -> None:
        if not self.enabled:
            return
        if stage != self.stage:
            self.close()
            from tqdm import tqdm

            self.stage, self.bar = stage, tqdm(total=total, desc=stage, leave=False, file=sys.stderr)
        self.bar.n = done
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        self.stage, self.bar = None, None


_BARS = _Bars()


def _warn(text: str) -> None:
    """A warning of ours: stderr, one line (figures go to stdout)."""
    _BARS.close()
    print(f"ptmsim: warning: {text}", file=sys.stderr)


def _bounded_float(name: str, lo: float, hi: float):
    """An argparse type: a finite float in lo..hi (nan, inf and out-of-range values refused by name)."""
    import math

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        if not (math.isfinite(v) and lo <= v <= hi):
            raise argparse.ArgumentTypeError(f"{text[:30]!r} is not a number in {lo:g}..{hi:g}")
        return v

    parse.__name__ = name
    return parse


class _Parser(argparse.ArgumentParser):
    """argparse, reading every float spelling after an option as a value: ``-1e-3`` as well as ``-0.001``
    (argparse's own test takes only ``-N`` and ``-N.N`` for negative numbers)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        import re

        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")


def _force_arg(s) -> None:
    s.add_argument("--force", action="store_true",
                   help="replace the output directory even if it is not empty and not an earlier output of this "
                        "command (what it holds is deleted); without it such a directory is refused")


def _datapath_args(s, preset_flag: bool = True) -> None:
    if preset_flag:
        # None until resolved, so that a command can tell a --datapath given from the default
        s.add_argument("--datapath", default=None, metavar="PRESET",
                       help=f"datapath preset ({', '.join(rtl_model.PRESETS)}; default mmx; relight also takes "
                            f"the palette lookups {', '.join(rtl_model.palette.LOOKUP_PRESETS)})")
    s.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", dest="settings",
                   help="change one config field, e.g. acc_bits=24 or lum_round=RND_CONV (repeatable)")


def _config(name: str | None, settings: list[str]) -> rtl_model.DatapathConfig:
    return rtl_model.apply_settings(rtl_model.preset(name or "mmx"), settings)


def _cmd_info(a) -> int:
    hd = ptm.read_ptm_header(a.file)
    if a.json:
        doc = {"file": str(a.file), "version": hd.version, "format": hd.format, "kind": hd.kind, "width": hd.width,
               "height": hd.height, "scale": list(hd.scale), "bias": list(hd.bias),
               "header_bytes": hd.payload_offset, "file_bytes": hd.file_size,
               "layout": [{"part": n, "offset": o, "bytes": b} for n, o, b in hd.layout()],
               "palette_entries": hd.entries,
               "jpeg": None if hd.jpeg is None else {k: (list(v) if isinstance(v, tuple) else v)
                                                     for k, v in dataclasses.asdict(hd.jpeg).items()}}
        print(json.dumps(doc, indent=2))
        return EXIT_OK
    print(f"file:     {a.file}")
    print(f"version:  {hd.version}")
    kind = ("one polynomial, no colour: held as LRGB with white colour" if hd.format == "PTM_FORMAT_LUM"
            else hd.kind)
    print(f"format:   {hd.format} ({kind})")
    print(f"size:     {hd.width} x {hd.height} texels")
    print(f"scale:    {' '.join(f'{s:g}' for s in hd.scale)}")
    print(f"bias:     {' '.join(str(b) for b in hd.bias)}")
    if hd.entries is not None:
        print(f"palette:  {hd.entries} entries, colour " + ("in the table" if hd.format.endswith("C_LUT")
                                                            else "per texel"))
    if hd.jpeg is not None:
        print(f"jpeg:     quality {hd.jpeg.quality}, refs {list(hd.jpeg.refs)}, transforms {list(hd.jpeg.transforms)}")
    print(f"header:   {hd.payload_offset} bytes; file {hd.file_size} bytes")
    print("layout (rows stored bottom-up):")
    for name, off, size in hd.layout():
        print(f"  {off:>10}  {size:>10}  {name}")
    return EXIT_OK


def _cmd_fit(a) -> int:
    capture = ptm.load_capture(a.capture, progress=_BARS)
    kind = "RGB" if a.format in ("RGB", "JPEG_RGB", "JPEGLS_RGB") else "LUM" if a.format == "LUM" else "LRGB"
    try:
        p = ptm.fit_ptm(capture, kind, pow2_scale=a.pow2_scale, progress=_BARS)
    except ptm.PtmError as e:  # a problem of the capture: name its file
        raise (e if e.file else e.with_file(a.capture)) from None
    options = {}
    if a.format.startswith("JPEGLS"):
        options = {"near": a.near, "max_error": a.max_error, "predict": not a.no_predict}
    elif a.format.startswith("JPEG"):
        options = {"quality": a.quality, "max_error": a.max_error, "predict": not a.no_predict}
    ptm.write_ptm(p, a.output, a.format, a.version_tag, **options)
    print(f"wrote {a.output}: {a.format} {p.width}x{p.height} from {len(capture.lights)} lights")
    return EXIT_OK


def _cmd_relight(a) -> int:
    p = ptm.read_ptm(a.file)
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
        if a.specular:
            image = ptm.specular(p, tuple(a.light), *a.specular)
            how = "specular enhancement kd {:g}, ks {:g}, n {:g}".format(*a.specular)
        elif a.diffuse_gain is not None:
            image = ptm.relight_float(ptm.diffuse_gain(p, a.diffuse_gain), tuple(a.light))
            how = f"diffuse gain {a.diffuse_gain:g}, float64"
        else:
            image = ptm.relight(p, tuple(a.light), a.profile).image
            how = f"profile {a.profile}"
    else:
        if a.gain_datapath and a.diffuse_gain is None:
            raise ptm.PtmError("--gain-datapath selects how --diffuse-gain is computed: give --diffuse-gain G")
        gain_events = None
        if a.specular:
            scfg = rtl_model.specular.specular_preset(a.specular_datapath or "specular")
            cfg = _config(a.datapath, a.settings)
            image, events = rtl_model.specular.specular_image(scfg, p, tuple(a.light), *a.specular, cfg, a.engine)
            ptm.write_png(image, a.output)
            print(f"wrote {a.output}: {p.width}x{p.height}, light ({a.light[0]:g}, {a.light[1]:g}), specular "
                  "enhancement kd {:g}, ks {:g}, n {:g}".format(*a.specular) + f" by the fixed-point unit {scfg.name} "
                  f"on the {a.engine} datapath {cfg.name} ({events['invalid']} texels without an interior maximum "
                  f"from float64; {events['out']} output bytes saturated)")
            return EXIT_OK
        if a.diffuse_gain is not None and a.gain_datapath:
            gcfg = rtl_model.gain.gain_preset(a.gain_datapath)
            p, gain_events = rtl_model.gain.gain_ptm(gcfg, p, a.diffuse_gain, a.engine)
        elif a.diffuse_gain is not None:
            p = ptm.diffuse_gain_ptm(p, a.diffuse_gain)  # re-quantised: any datapath runs it
        if a.profile != "canonical":
            raise ptm.PtmError(f"--profile selects a reference profile; the {a.engine} engine takes --datapath")
        if a.datapath in rtl_model.palette.LOOKUP_PRESETS:
            return _relight_lookup(a, p)
        cfg = _config(a.datapath, a.settings)
        if a.engine == "model":
            ev = rtl_model.run(p, tuple(a.light), cfg)
            image, events = ev.image, ev.events
        else:
            import kernels

            image, events = kernels.Session(p).run(tuple(a.light), cfg)
        sat = {k: v for k, v in events.items() if v}
        how = f"{a.engine} datapath {cfg.name} ({cfg.config_hash()})" + (f", overflow events {sat}" if sat else "")
        if gain_events is not None:
            how += (f", diffuse gain {a.diffuse_gain:g} by the fixed-point stage {a.gain_datapath} ({gain_events['invalid']} "
                    f"texels without an interior maximum from float64, {gain_events['out']} saturated words)")
        elif a.diffuse_gain is not None:
            how += f", diffuse gain {a.diffuse_gain:g} (coefficients re-quantised)"
    ptm.write_png(image, a.output)
    print(f"wrote {a.output}: {p.width}x{p.height}, light ({a.light[0]:g}, {a.light[1]:g}), {how}")
    return EXIT_OK


def _relight_lookup(a, p: ptm.Ptm) -> int:
    """relight through a palette lookup datapath (docs/palettes.md)."""
    lookup = rtl_model.palette
    cfg = lookup.apply_lookup_settings(lookup.lookup_preset(a.datapath), a.settings)
    if p.palette is None:
        raise ptm.PtmError(f"{cfg.name} looks up a palette and {a.file} has none: palettise it first (ptmsim "
                           "palettise), or use the base datapath " + cfg.base.name, field="palette")
    if a.diffuse_gain is not None:
        raise ptm.PtmError("--diffuse-gain re-quantises every texel's coefficients, which leaves no palette to look "
                           f"up: use the base datapath {cfg.base.name}")
    if a.engine == "model":
        ev = lookup.run_lookup(p, tuple(a.light), cfg)
        image, entry_events, events = ev.image, ev.entry_events, ev.events
    else:
        import kernels

        image, entry_events, events = kernels.PaletteSession(p).run(tuple(a.light), cfg)
    sat = {k: v for k, v in entry_events.items() if v}
    sat_t = {k: v for k, v in events.items() if v}
    ptm.write_png(image, a.output)
    print(f"wrote {a.output}: {p.width}x{p.height}, light ({a.light[0]:g}, {a.light[1]:g}), {a.engine} lookup "
          f"datapath {cfg.name} over {p.palette.entries} entries" + (f", overflow events per entry {sat}" if sat else "")
          + (f", per texel {sat_t}" if sat_t else ""))
    return EXIT_OK


def _cmd_compress(a) -> int:
    p = ptm.read_ptm(a.file)
    data, best, tried = ptm.smallest_encoding(p, a.max_error, progress=_BARS)
    ptm.atomic_write_bytes(a.output, data)
    _BARS.close()
    raw = len(ptm.encode_ptm(p, "RGB" if p.kind == "RGB" else "LRGB"))
    print(f"wrote {a.output}: {best['encoding']} ({best['format']}), {best['bits_per_texel']:.2f} bits per texel "
          f"({len(data)} bytes, {raw / len(data):.1f}x smaller than raw), relit error at most {best['relit_max']} "
          f"grey levels over {len(ptm.compression_lights())} lights (bound {a.max_error})")
    texels = p.width * p.height
    for r in sorted(tried, key=lambda r: r["bytes"] or r["larger_than"]):
        if r["bytes"] is None:
            print(f"  {r['encoding']:<32} > {8 * r['larger_than'] / texels:5.2f} bits/texel  (abandoned: larger than a "
                  "smaller one that qualified)")
            continue
        err = str(r["relit_max"]) if r["within"] else f"> {a.max_error}"
        print(f"  {r['encoding']:<32} {r['bits_per_texel']:7.2f} bits/texel  relit max {err}")
    return EXIT_OK


def _cmd_palettise(a) -> int:
    p = ptm.read_ptm(a.file)
    q = ptm.palettise(p, a.entries, a.colour_in_table, a.seed, progress=_BARS)
    fmt = "PTM_C_LUT" if a.colour_in_table else "PTM_LUT"
    data = ptm.encode_ptm(q, fmt)
    ptm.atomic_write_bytes(a.output, data)
    _BARS.close()
    coef = int(np.abs(q.coeffs.astype(np.int16) - p.coeffs).max())
    colour = int(np.abs(q.rgb.astype(np.int16) - p.rgb).max())
    relit = [np.abs(ptm.relight(q, l).image.astype(np.int16) - ptm.relight(p, l).image) for l in ptm.compression_lights()]
    print(f"wrote {a.output}: PTM_FORMAT_{fmt}, {q.palette.entries} entries, {8 * len(data) / (p.width * p.height):.2f} "
          f"bits per texel ({len(data)} bytes); largest coefficient byte error {coef}"
          + (f", colour byte error {colour}" if a.colour_in_table else "")
          + f"; relit error max {max(int(r.max()) for r in relit)}, mean {np.mean([r.mean() for r in relit]):.2f} grey "
          f"levels over {len(relit)} lights")
    return EXIT_OK


def _cmd_bump2ptm(a) -> int:
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(a.file) as im:
            im.load()
            mode = im.mode
            img = np.asarray(im.convert("RGB") if mode in ("RGB", "RGBA", "P") else im)
    except (OSError, UnidentifiedImageError) as e:
        raise ptm.PtmError(f"cannot read the image: {e}", file=str(a.file)) from None
    if img.ndim == 3:
        nb = img[..., :3].astype(np.uint8)
        what = "normal map"
    else:
        nb = ptm.normal_map_bytes(ptm.normals_from_height(img, a.height_scale))
        what = f"height map ({mode}, scale {a.height_scale:g})"
    p = ptm.bump_ptm(nb, a.specular)
    ptm.write_ptm(p, a.output)
    e = ptm.bump_fit_error(p, nb, a.specular)
    print(f"wrote {a.output}: {p.width}x{p.height} from a {what}; fit error against direct shading over "
          f"{e['lights']} lights: mean {e['mean']:.2f}, max {e['max']:.2f} grey levels (lights 30 degrees and higher: "
          f"mean {e['mean_high']:.2f}, max {e['max_high']:.2f})")
    return EXIT_OK


def _cmd_mip(a) -> int:
    p = ptm.read_ptm(a.file)
    if a.rounding != "RND" and a.method != "bytes":
        raise ptm.PtmError("--rounding is for --method bytes; the float method quantises with its own rule")
    levels = ptm.mip_levels(p, a.method, a.rounding, progress=_BARS)
    fmt = p.format if p.format in ("PTM_FORMAT_LRGB", "PTM_FORMAT_RGB", "PTM_FORMAT_LUM") else None
    with ptm.atomic_directory(a.output, "mip", a.force) as tmp:
        for k, q in enumerate(levels):
            ptm.write_ptm(q, tmp / f"level_{k:02d}.ptm", fmt)
    print(f"wrote {len(levels)} levels to {a.output}: " + ", ".join(f"{q.width}x{q.height}" for q in levels)
          + f" ({a.method}" + (f", {a.rounding}" if a.method == "bytes" else "") + ")")
    return EXIT_OK


def _cmd_normals(a) -> int:
    p = ptm.read_ptm(a.file)
    if a.method == "ps":
        if not a.capture:
            raise ptm.PtmError("--method ps needs the capture: --capture CAPTURE.lp")
        capture = ptm.load_capture(a.capture, progress=_BARS)
        shape = capture.images.shape[1:3]
        if shape != (p.height, p.width):
            raise ptm.PtmError(f"the capture's images are {shape[1]}x{shape[0]}, the PTM {p.width}x{p.height}",
                               field="capture")
        n = ptm.photometric_stereo(capture)
        how = f"photometric stereo from {len(capture.lights)} images"
    else:
        if a.capture:
            raise ptm.PtmError("--capture is for --method ps; --method ptm reads the PTM only")
        nrm = ptm.normals(p, progress=_BARS)
        n = nrm.normals
        how = "from the PTM: " + ", ".join(f"{k} {v}" for k, v in nrm.counts.items())
    if (a.datapath or a.settings) and a.engine == "reference":
        raise ptm.PtmError("--datapath and --set configure the normals datapath: add --engine model")
    image = None
    if a.engine != "reference":
        if a.method != "ptm":
            raise ptm.PtmError("--engine model is the PTM's normals datapath; photometric stereo has none")
        if p.kind != "LRGB":
            raise ptm.PtmError("the normals datapath takes an LRGB PTM's luminance coefficients; for an RGB PTM "
                               "use the reference engine", field="format")
        if a.bits == 16:
            raise ptm.PtmError("the normals datapath writes 8-bit normal-map bytes; leave out --bits 16")
        fixed = rtl_model.normals
        cfg = fixed.apply_normals_settings(fixed.normals_preset(a.datapath or "normals"), a.settings)
        if a.engine == "model":
            r = fixed.run_normals(cfg, p.coeffs, p.scale, p.bias, trace=True)
            q = r.stages["quot"].reshape(p.height, p.width, 2)
            raw = np.concatenate([q, r.stages["z"].reshape(p.height, p.width, 1)], axis=-1)
        else:
            import kernels

            r = kernels.run_normals(p, cfg)
            raw = r.out.astype(np.float64) / 127.5 - 1.0  # the kernel returns the bytes only
        # rim maxima are out of the datapath's scope: those texels take the float64 normals
        valid = r.valid[..., None]
        image = np.where(valid, r.out, ptm.normal_map_bytes(n, 8))
        fixed_n = raw / np.maximum(np.linalg.norm(raw, axis=-1, keepdims=True), 1e-300)
        n = np.where(valid, fixed_n, n)  # the datapath's (lu, lv, z) where valid, as a unit vector
        how = (f"normals datapath {cfg.name} ({a.engine}): {int(r.valid.sum())} texels in fixed point, "
               f"{int((~r.valid).sum())} from the float64 rim maximum"
               + (f", {r.events['quot']} quotients saturated" if r.events["quot"] else ""))
    truth = None
    if a.truth:
        try:
            truth = np.load(a.truth)
        except (OSError, ValueError) as e:
            raise ptm.PtmError(f"cannot read {a.truth}: {e}", field="truth") from None
        if truth.shape != n.shape:
            raise ptm.PtmError(f"{a.truth} holds {truth.shape}, the normals are {n.shape}", field="truth")
    ptm.write_png(ptm.normal_map_bytes(n, a.bits) if image is None else image, a.output)
    if a.npy:
        import io

        buf = io.BytesIO()
        np.save(buf, n.astype(np.float32))
        ptm.atomic_write_bytes(a.npy, buf.getvalue())
    print(f"wrote {a.output}{' and ' + a.npy if a.npy else ''}: {p.width}x{p.height} normals, {how}")
    if truth is not None:
        err = ptm.angular_error(n, truth)
        print(f"angular error against {a.truth}: mean {err.mean():.2f}, median {np.median(err):.2f}, "
              f"95th percentile {np.percentile(err, 95):.2f} degrees")
    return EXIT_OK


def _cmd_datapath_list(a) -> int:
    for name, text in rtl_model.preset_names():
        print(f"{name:<14} {text}")
    for name, cfg in rtl_model.palette.LOOKUP_PRESETS.items():
        print(f"{name:<14} palette lookup on {cfg.base.name}: the table's entries evaluated once per frame, one "
              "lookup per texel (PTM_LUT / PTM_C_LUT; docs/palettes.md)")
    return EXIT_OK


def _cmd_datapath_show(a) -> int:
    if a.preset is None:
        raise ptm.PtmError(f"name a preset: {', '.join(rtl_model.PRESETS)}")
    if a.preset in rtl_model.palette.LOOKUP_PRESETS:
        return _show_lookup(a)
    cfg = _config(a.preset, a.settings)
    wires = rtl_model.wire_table(cfg)
    if a.ptm:
        p, source = ptm.read_ptm(a.ptm), a.ptm
    else:
        capture, _ = ptm.synth_capture(128, 96, 50, 0)
        p, source = ptm.fit_ptm(capture), "the embedded synthetic PTM"
    import reports

    lights = [l for l in reports.dense_lights(quick=False) if not (cfg.texel_light and max(map(abs, l)) >= 2)]
    bounds = [rtl_model.error_bound(cfg, p, light) for light in lights]
    worst = max(range(len(bounds)), key=lambda i: bounds[i].lsb)
    b = bounds[worst]
    if a.json:
        print(json.dumps({"datapath": cfg.name, "arch": cfg.arch, "config": cfg.as_dict(),
                          "config_hash": cfg.config_hash(), "wires": [w.as_dict() for w in wires],
                          "bound": {"lsb": b.lsb, "lum_error": b.lum_error, "lum_max": b.lum_max,
                                    "parts": b.parts, "light": list(lights[worst]), "lights": len(lights),
                                    "on": source}}, indent=2))
        return EXIT_OK
    print(f"datapath {cfg.name} (arch {cfg.arch}, config hash {cfg.config_hash()})")
    _print_wires(wires)
    print(f"error bound on {source}: {b.lsb} output LSB (worst of {len(lights)} lights, at "
          f"({lights[worst][0]:+.2f}, {lights[worst][1]:+.2f}); luminance error {b.lum_error:.4g}), for texels "
          f"with reference L <= {b.lum_max:g}")
    return EXIT_OK


def _show_lookup(a) -> int:
    """datapath show for a palette lookup: its wire tables with the colour per texel and in the table."""
    lookup = rtl_model.palette
    cfg = lookup.apply_lookup_settings(lookup.lookup_preset(a.preset), a.settings)
    tables = {form: lookup.lookup_wires(cfg, form == "C_LUT") for form in ("LUT", "C_LUT")}
    if a.json:
        print(json.dumps({"datapath": cfg.name, "base": cfg.base.name, "config": cfg.base.as_dict(),
                          "config_hash": cfg.base.config_hash(),
                          "wires": {f: [w.as_dict() for w in ws] for f, ws in tables.items()}}, indent=2))
        return EXIT_OK
    print(f"datapath {cfg.name}: palette lookup on {cfg.base.name} (config hash {cfg.base.config_hash()}); its image "
          f"is {cfg.base.name}'s on the expanded PTM, bit for bit, so its error bound is {cfg.base.name}'s")
    for form, wires in tables.items():
        print(f"\nPTM_{form} (colour " + ("in the table" if form == "C_LUT" else "per texel") + "):")
        _print_wires(wires)
    return EXIT_OK


def _print_wires(wires) -> None:
    """A wire table as `datapath show` prints it: stage, when, width, signedness, format, rounding, overflow."""
    fmt = [w.text + (f" x{w.lanes}" if w.lanes > 1 else "") for w in wires]
    fw = max(len(t) for t in fmt + ["format"])
    rw = max(len(w.rounding) for w in wires)
    print(f"{'stage':<15} {'when':<6} {'bits':>4}  {'sign':<8} {'format':<{fw}} {'rounding':<{rw}} overflow")
    for w, text in zip(wires, fmt):
        print(f"{w.stage:<15} {w.when:<6} {w.bits:>4}  {'signed' if w.signed else 'unsigned':<8} "
              f"{text:<{fw}} {w.rounding:<{rw}} {w.overflow}")


def _cmd_synth(a) -> int:
    capture, surface = ptm.synth_capture(a.size[0], a.size[1], a.lights, a.seed, progress=_BARS)
    lp = ptm.write_capture(capture, a.output, force=a.force, progress=_BARS, normals=surface.normals)
    print(f"wrote {lp}, {len(capture.lights)} images of {a.size[0]}x{a.size[1]} and the surface's normals "
          "(normals.npy, normals.png)")
    return EXIT_OK


def _cmd_golden_generate(a) -> int:
    import shlex

    import golden

    if a.count < 1:
        raise ptm.PtmError(f"--count must be at least 1, got {a.count}")
    p = ptm.read_ptm(a.ptm) if a.ptm else None
    other = _other_golden(a.datapath)
    if other is not None:
        return _golden_other(a, p, *other)
    cfg = _config(a.datapath, a.settings)
    # The command that makes these vectors, without --out: the same set regenerated
    # anywhere has the same bytes.
    parts = ["ptmsim", "golden", "generate", "--datapath", a.datapath or "mmx", "--seed", str(a.seed), "--count",
             str(a.count)]
    # The PTM by its file name, not the path as typed: the same PTM anywhere gives the same bytes
    # (the manifest records its content hash).
    name = Path(a.ptm).name if a.ptm else None
    parts += [x for setting in a.settings for x in ("--set", setting)] + (["--ptm", name] if a.ptm else [])
    parts += ["--npz"] if a.npz else []
    command = " ".join(shlex.quote(x) for x in parts)
    manifest, seconds = golden.generate(cfg, a.out, a.seed, a.count, p, command, a.npz, a.force, name)
    counts = ", ".join(f"{k} {v}" for k, v in manifest["counts"].items())
    print(f"wrote {manifest['vectors']} vectors ({counts}) in {len(manifest['files'])} files to {a.out}")
    missing = [k for k, v in manifest["thresholds_found"].items() if v == 0]
    if missing:
        _warn(f"thresholds not reachable in the search pool: {'; '.join(missing)}")
    print(f"{manifest['vectors'] / seconds:,.0f} vectors/s ({seconds:.2f} s)")
    return EXIT_OK


def _other_golden(name: str | None):
    """For a datapath that is not an evaluator: (its configure(settings), generate, whether it takes --ptm, the
    summary line of a manifest); None for the evaluation presets."""
    import golden

    m = rtl_model
    table = [
        (m.normals.NORMALS_PRESETS, lambda s: m.normals.apply_normals_settings(m.normals.normals_preset(name), s),
         golden.generate_normals, True,
         lambda mf: f"{mf['vectors']} vectors ({_counts(mf)}; {mf['valid']} valid)"),
        (m.mip.MIP_PRESETS, lambda s: m.mip.apply_mip_settings(m.mip.mip_preset(name), s), golden.generate_mip, False,
         lambda mf: f"{mf['vectors']} vectors (every sum 0..1020, corners, {mf['count']} random)"),
        (m.palette.LOOKUP_PRESETS, lambda s: m.palette.apply_lookup_settings(m.palette.lookup_preset(name), s),
         golden.generate_palette, True,
         lambda mf: f"{len(mf['lights'])} frames of both forms (" + "; ".join(
             f"{k}: {v['entries']} entries, {v['texels_per_frame']} texels" for k, v in mf["forms"].items()) + ")"),
        (m.gain.GAIN_PRESETS, lambda s: m.gain.apply_gain_settings(m.gain.gain_preset(name), s), golden.generate_gain,
         True, lambda mf: f"{mf['vectors']} vectors ({_counts(mf)}; {mf['saturated_words']} saturated words)"),
        (m.specular.SPECULAR_PRESETS, lambda s: m.specular.apply_specular_settings(m.specular.specular_preset(name), s),
         golden.generate_specular, True, lambda mf: f"{mf['vectors']} vectors ({_counts(mf)})"),
    ]
    for presets, configure, generate, takes_ptm, summary in table:
        if name in presets:
            return configure, generate, takes_ptm, summary
    return None


def _counts(manifest: dict) -> str:
    return ", ".join(f"{k} {v}" for k, v in manifest["counts"].items())


def _golden_other(a, p, configure, generate, takes_ptm: bool, summary) -> int:
    """golden generate for the normals, mip, palette lookup, gain and specular datapaths (their docs)."""
    import shlex

    if a.npz or (a.ptm and not takes_ptm):
        what = "--npz" + (" and --ptm are" if not takes_ptm else " is")
        raise ptm.PtmError(f"{what} for the evaluation datapaths' sets; a {a.datapath} set is its hex files")
    cfg = configure(a.settings)
    # the command that makes the set (the PTM by its file name: the manifest holds its content hash)
    parts = ["ptmsim", "golden", "generate", "--datapath", a.datapath, "--seed", str(a.seed), "--count", str(a.count)]
    parts += [x for setting in a.settings for x in ("--set", setting)] + (["--ptm", Path(a.ptm).name] if a.ptm else [])
    command = " ".join(shlex.quote(x) for x in parts)
    if takes_ptm:
        m = generate(cfg, a.out, a.seed, a.count, p, command, a.force)
    else:
        m = generate(cfg, a.out, a.seed, a.count, command, a.force)
    print(f"wrote {summary(m)} in {len(m['files'])} files to {a.out}")
    return EXIT_OK


def _cmd_golden_check(a) -> int:
    import golden

    manifest = golden.read_manifest(a.dir)
    if manifest.get("kind") == "normals":
        problems = golden.check_normals_golden(a.dir, manifest, use_kernel=not a.no_opencl, ptm_file=a.ptm)
    elif manifest.get("kind") == "mip":
        problems = golden.check_mip_golden(a.dir, manifest)
    elif manifest.get("kind") == "specular":
        problems = golden.check_specular_golden(a.dir, manifest, use_kernel=not a.no_opencl, ptm_file=a.ptm)
    elif manifest.get("kind") == "gain":
        problems = golden.check_gain_golden(a.dir, manifest, use_kernel=not a.no_opencl, ptm_file=a.ptm)
    elif manifest.get("kind") == "palette":
        problems = golden.check_palette_golden(a.dir, manifest, use_kernel=not a.no_opencl, ptm_file=a.ptm)
    else:
        problems = golden.check_golden(a.dir, use_kernel=not a.no_opencl, ptm_file=a.ptm)
    n = golden.read_manifest(a.dir).get("vectors")
    if a.json:
        print(json.dumps({"directory": str(a.dir), "ok": not problems, "vectors": n, "problems": problems,
                          "kernel": not a.no_opencl and manifest.get("kind") != "mip"}, indent=2))
        return EXIT_BAD_INPUT if problems else EXIT_OK
    if problems:
        for p in problems:
            print(f"FAIL {p}")
        return EXIT_BAD_INPUT
    kernel = not a.no_opencl and manifest.get("kind") != "mip"  # the byte mip has no kernel
    extra = ", every output re-evaluated by the OpenCL kernel agrees" if kernel else ""
    print(f"OK {a.dir}: the manifest is valid, every hash matches, the set regenerates byte for byte "
          f"({n} vectors){extra}")
    return EXIT_OK


def _cmd_hdl_generate(a) -> int:
    import hdl

    design = hdl.generate(_config(a.datapath, a.settings))
    files = hdl.write_design(design, a.out, a.force)
    print(f"wrote {', '.join(str(f) for f in files)}: {design.top}, {design.latency} pipeline stages, "
          f"{sum(p.role == 'expected' for p in design.ports)} observation ports")
    return EXIT_OK


def _cmd_hdl_lint(a) -> int:
    import hdl

    design = hdl.generate(_config(a.datapath, a.settings))
    problems = hdl.lint(design)
    for line in problems:
        print(line)
    if problems:
        return EXIT_BAD_INPUT
    print(f"{design.top}: verilator --lint-only -Wall is clean")
    return EXIT_OK


def _cmd_hdl_test(a) -> int:
    import hdl

    cfg = _config(a.datapath, a.settings)
    if a.golden:
        import golden

        m = golden.read_manifest(a.golden)
        if golden.config_from_manifest(m).config_hash() != cfg.config_hash():
            raise ptm.PtmError(f"{a.golden} holds vectors for config {m.get('datapath')} "
                               f"({m.get('config_hash')}), not {cfg.name} ({cfg.config_hash()})")
    result = hdl.run_cocotb(hdl.generate(cfg), golden_dir=a.golden, random=a.random, seed=a.seed)
    for name in ("random_transactions", "golden_files"):
        if name in result:
            r = result[name]
            print(f"{name}: {r['transactions']} transactions, {r['comparisons']} stage comparisons, "
                  f"{r['mismatches']} mismatches")
            for line in r["first"]:
                print(f"  {line}")
    if not result["passed"]:
        print(f"FAIL (simulator log: {result['log']})")
        return EXIT_BAD_INPUT
    print("PASS")
    return EXIT_OK


def _cmd_hdl_cost(a) -> int:
    import hdl

    design = hdl.generate(_config(a.datapath, a.settings))
    results = [hdl.synthesise(design)] + ([hdl.synthesise(design, "ice40")] if a.fpga else [])
    if a.json:
        print(json.dumps(results if a.fpga else results[0], indent=2))
        return EXIT_OK
    g = results[0]
    print(f"{design.top} ({design.cfg.name}, config hash {design.cfg.config_hash()}), {g['yosys']}")
    print(f"generic flow ({g['script']}): {g['transistors']} transistors = {g['gate_equivalents']:.0f} gate "
          f"equivalents (NAND2), {g['cells']} cells, {g['flip_flops']} flip-flops")
    print(f"{'stage':<16} {'transistors':>12} {'GE':>9} {'share':>7}")
    rows = list(g["stages"].items()) + [("(registers)", g["registers"])]
    for name, st in rows:
        t = st["transistors"] or 0
        print(f"{name:<16} {t:>12} {t / 4:>9.0f} {100 * t / max(1, g['transistors']):>6.1f}%")
    if a.fpga:
        f = results[1]
        print(f"iCE40 flow ({f['script']}): {f['luts']} LUT4, {f['carries']} carries, {f['flip_flops']} flip-flops, "
              f"{f['dsps']} SB_MAC16")
    return EXIT_OK


def _verify_lights(n: int) -> list[tuple[float, float]]:
    """0, the rim of the unit disk and an extrapolated ring, interleaved, n in all."""
    import math

    if n < 1:
        raise ptm.PtmError(f"--lights must be at least 1, got {n}")
    lights = [(0.0, 0.0)]
    k = 1
    while len(lights) < n:
        r = (0.5, 1.0, 1.8)[k % 3]
        t = 2.399963 * k  # golden angle: no two lights share an azimuth
        lights.append((r * math.cos(t), r * math.sin(t)))
        k += 1
    return lights[:n]


def _cmd_verify(a) -> int:
    import numpy as np

    import kernels

    if a.ptm:
        p, source = ptm.read_ptm(a.ptm), a.ptm
    else:
        capture, _ = ptm.synth_capture(128, 96, 50, 0)
        p, source = ptm.fit_ptm(capture), "the embedded synthetic PTM"
    lights = _verify_lights(a.lights)
    session = kernels.Session(p)
    say = (lambda *x, **k: None) if a.json else print
    say(f"verifying on {source} ({p.kind} {p.width}x{p.height}), {len(lights)} lights")
    say(f"{'datapath':<12} {'model = kernel':<16} {'max err':>8} {'mean err':>9} {'exact':>8} {'in domain':>10} "
        f"{'bound':>6}")
    failed = False
    rows = []
    for name in a.datapath:
        cfg = _config(name, a.settings)
        usable = [l for l in lights if not (cfg.texel_light and max(map(abs, l)) >= 2)]
        reports = [kernels.compare(session, light, cfg) for light in usable]
        mismatches = [r for r in reports if r]
        stats, worst_bound, worst_in_domain = None, 0, 0
        for light in usable:
            ev = rtl_model.run(p, light, cfg)
            ref = ptm.relight(p, light)
            st = rtl_model.error_stats(ev.image, ref.image)
            stats = st if stats is None else stats + st
            bound = rtl_model.error_bound(cfg, p, light)
            worst_bound = max(worst_bound, bound.lsb)
            mask = bound.in_domain(ref.luminance, ev.events)
            if mask.any():
                err = np.abs(ev.image.astype(np.int64) - ref.image)[mask]
                worst_in_domain = max(worst_in_domain, int(err.max()))
        agree = "bit-exact" if not mismatches else f"{len(mismatches)} of {len(usable)} differ"
        say(f"{cfg.name:<12} {agree:<16} {stats.max_abs:>8} {stats.mean:>+9.3f} "
            f"{100 * stats.exact_fraction:>7.2f}% {worst_in_domain:>10} {worst_bound:>6}")
        for r in mismatches[:1]:
            say(f"  {r}")
        failed |= bool(mismatches)
        rows.append({"datapath": cfg.name, "config_hash": cfg.config_hash(), "lights": len(usable),
                     "bit_exact": not mismatches, "mismatches": mismatches, "errors": stats.as_dict(),
                     "worst_in_domain": worst_in_domain, "bound_lsb": worst_bound})
    if a.json:
        print(json.dumps({"ptm": source, "kind": p.kind, "width": p.width, "height": p.height,
                          "lights": [list(l) for l in lights], "datapaths": rows}, indent=2))
    else:
        say("errors: output - float64 reference in LSBs, over all texels; 'in domain' is the worst error where "
            "the bound applies (reference L within the luminance wire, no overflow before it)")
    return EXIT_BAD_INPUT if failed else EXIT_OK


def _cmd_explain(a) -> int:
    import kernels
    import reports

    size = a.sizes[-1]  # the default sizes end at 4096
    e = kernels.explain(a.explain, size, rgb_ptm=a.rgb, seconds=3.0 if a.seconds is None else a.seconds)
    if a.json:
        print(json.dumps(dict(e.as_dict(), machine=reports.machine_name()), indent=2, default=str))
        return EXIT_OK
    code = e.engine_code
    loop = code.work_item_loop
    sm = e.summary()
    print(f"machine: {reports.machine_name()}")
    print(f"{a.explain} at {size}^2 texels ({'RGB' if a.rgb else 'LRGB'} PTM): kernel {code.kernel}, PoCL "
          f"specialisation {code.specialisation}")
    for text, count in sorted(e.remarks.items(), key=lambda kv: -kv[1]):
        print(f"  remark ({count}x): {text}")
    if loop is None:
        print("no loop found in the work-group function")
        return EXIT_OK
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
    if "cycles_per_iteration" in pm:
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
    elif pm:
        print(f"  port model: none ({pm['missing']})")
    if a.listing:
        print("\n".join("  " + line for line in code.listing))
    return EXIT_OK


def _cmd_bench(a) -> int:
    import json

    import reports

    if a.explain:
        return _cmd_explain(a)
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
        ratio = fig.mpixels_per_s / reference[fig.size] if fig.size in reference else float("nan")
        roof = f"{100 * fig.roofline_fraction:6.1f}%" if fig.roofline_fraction is not None else "      -"
        spread = fig.fraction_range
        spread = f"{100 * spread[0]:.0f}-{100 * spread[1]:.0f}%" if spread else "-"
        print(f"{fig.engine:<36} {fig.size:>5}^2 {fig.mpixels_per_s:>10.1f} {fig.gb_per_s:>7.2f} {roof:>9} "
              f"{spread:>10} {ratio:>8.1f} {fig.mpixels_per_s / reports.SEED_MPIXELS:>9.1f}", flush=True)

    if not a.json:
        print(f"machine: {reports.machine_name()}")
        print(f"{'engine':<36} {'size':>7} {'Mpixel/s':>10} {'GB/s':>7} {'roofline':>9} {'rounds':>10} "
              f"{'x ref':>8} {'x seed':>9}")
    result = reports.run_bench(sizes, 0.3 if a.seconds is None else a.seconds, opencl=not a.no_opencl, progress=show)
    if a.json:
        doc = dict(result, figures=[f.as_dict() for f in result["figures"]])
        print(json.dumps(doc, indent=2))
        return EXIT_OK
    for size, up in result["upload_seconds"].items():
        if up is not None:
            print(f"upload of the {size}^2 PTM to the device: {up * 1e3:.1f} ms (once, not per frame)")
    return EXIT_OK


def _cmd_sweep(a) -> int:
    import json

    import reports
    import sweep

    spec = sweep.load_spec(a.spec)
    if a.bench:
        if a.scheduler or a.in_process or a.out:
            raise ptm.PtmError("--bench measures this machine: it takes no --out, --scheduler or --in-process")
        workers = a.workers or 2
        r = sweep.bench_sweep(spec, workers=workers, progress=_BARS)
        r["machine"] = reports.machine_name()
        if a.json:
            print(json.dumps(r, indent=2))
            return EXIT_OK
        print(f"machine: {r['machine']}")
        print(f"{r['tasks']} tasks in this process: {r['in_process_tasks_per_s']:.2f} tasks/s (baseline; "
              f"{r['cpu_ms_per_task']:.1f} ms CPU per task, {r['in_process_cores_used']:.2f} cores busy)")
        print(f"{r['tasks']} tasks on a {workers}-worker LocalCluster: {r['cluster_tasks_per_s']:.2f} tasks/s, "
              f"{r['speedup']:.2f}x the baseline, scaling efficiency {100 * r['efficiency']:.0f}%")
        print(f"CPU-bound ceiling on {r['cores']} cores: {r['cpu_bound_tasks_per_s']:.2f} tasks/s; the cluster "
              f"reaches {100 * r['fraction_of_cpu_bound']:.0f}% of it")
        print(f"scheduler overhead: {r['overhead_ms_per_task']:.2f} ms per task (no-op tasks)")
        return EXIT_OK
    if not a.out:
        raise ptm.PtmError("give --out DIR for the results (or --bench to measure)")
    result = sweep.run_sweep(spec, a.out, scheduler=a.scheduler, workers=a.workers, in_process=a.in_process,
                             force=a.force, progress=_BARS)
    refused = sum(1 for r in result.rows if r.get("refused"))
    print(f"{len(result.rows)} rows ({refused} refused), {len(result.skipped)} points skipped as invalid; "
          f"{result.tasks_run} of {result.tasks} tasks run"
          + (f", {result.tasks - result.tasks_run} resumed from {a.out}" if result.tasks_run < result.tasks else ""))
    print(f"wrote {Path(a.out) / 'index.md'}")
    return EXIT_OK


def _cmd_report(a) -> int:
    import reports

    def from_capture(name, capture, surface=None):
        fitted = ptm.fit(capture.images, capture.lights, "LRGB", progress=_BARS)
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
        inputs.append(from_capture(Path(lp).parent.name or Path(lp).stem, ptm.load_capture(lp, progress=_BARS)))
    for f in a.ptm:
        inputs.append(reports.ReportInput(Path(f).stem, ptm.read_ptm(f)))
    if not inputs:
        raise ptm.PtmError("nothing to report on: give --capture or --ptm, or drop --no-synthetic")
    results = reports.build_report(inputs, a.out, quick=a.quick, progress=_BARS, area=a.area, force=a.force)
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


def main(argv: list[str] | None = None) -> int:
    parser = _build_parser()
    args = parser.parse_args(argv)
    if args.max_texels is not None:  # read by every .ptm reader of this process
        import os

        os.environ["PTMSIM_MAX_TEXELS"] = str(args.max_texels)
    import warnings

    global _BARS
    _BARS = _Bars()
    # A library's warning is never printed raw (file, line, source): each becomes one line of ours.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        try:
            code = args.func(args)
            _BARS.close()
        except ptm.PtmError as e:  # rtl_model's ConfigError is one
            _BARS.close()
            print(f"ptmsim: error: {e}", file=sys.stderr)
            code = EXIT_BAD_INPUT
        except OSError as e:
            _BARS.close()
            where = f"{e.filename}: " if e.filename else ""
            print(f"ptmsim: error: {where}{e.strerror or e}", file=sys.stderr)
            code = EXIT_BAD_INPUT
        except KeyboardInterrupt:
            _BARS.close()
            print("ptmsim: interrupted", file=sys.stderr)
            code = 130
    for w in caught:
        print(f"ptmsim: warning: {w.category.__name__}: {str(w.message).splitlines()[0] if str(w.message) else ''}",
              file=sys.stderr)
    return code
