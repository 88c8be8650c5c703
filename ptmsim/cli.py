"""The `ptmsim` command line: the parser built from the command modules (`ptmsim.commands`), and `main`.

Every command exits 0 on success, 1 on bad input (one line naming the problem, no traceback) and 2 on a
usage error.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings

import ptm
from ptmsim import __version__

from ._args import BARS, EXIT_BAD_INPUT, EXIT_OK, EXIT_USAGE, Parser, bounded_int
from .commands import COMMANDS

__all__ = ["main", "build_parser", "EXIT_OK", "EXIT_BAD_INPUT", "EXIT_USAGE"]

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
  ptmsim --device oclgrind verify tablet.ptm    every kernel on another OpenCL device (`ptmsim devices`)

Light (lu, lv) is the projection of the unit light vector onto the image:
lu toward the right edge, lv toward the top edge.
"""


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="ptmsim",
               description="Polynomial texture maps: read, write, fit and relight HP .ptm files, and report on their "
                           "accuracy.",
               epilog=_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"ptmsim {__version__}")
    p.add_argument("--max-texels", type=bounded_int("--max-texels", 1, 1 << 40), default=None, metavar="N",
                   help=f"refuse .ptm files above N texels before decoding them (default "
                        f"{ptm.DEFAULT_MAX_TEXELS}, or PTMSIM_MAX_TEXELS)")
    p.add_argument("--device", metavar="SPEC", default=None,
                   help="the OpenCL device of every kernel: P:D (platform and device index) or words its name and "
                        "platform's hold, e.g. 'pocl' or 'oclgrind' (`ptmsim devices` lists them; default "
                        "PTMSIM_OPENCL_DEVICE, else PYOPENCL_CTX, else PoCL's CPU device)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=Parser)
    for command in COMMANDS:
        s = sub.add_parser(command.NAME, help=command.HELP, description=command.DESCRIPTION)
        s.set_defaults(run=command.run)
        command.add_arguments(s)
    return p


def _run(args) -> int:
    """The command, its bad input as one line of ours (rtl_model's ConfigError is a PtmError)."""
    try:
        ptm.max_texels()  # PTMSIM_MAX_TEXELS refused here, by name, as --max-texels would be
        code = args.run(args)
        BARS.close()
        return code
    except ptm.PtmError as e:
        BARS.close()
        print(f"ptmsim: error: {e}", file=sys.stderr)
    except OSError as e:
        BARS.close()
        where = f"{e.filename}: " if e.filename else ""
        print(f"ptmsim: error: {where}{e.strerror or e}", file=sys.stderr)
    except KeyboardInterrupt:
        BARS.close()
        print("ptmsim: interrupted", file=sys.stderr)
        return 130
    return EXIT_BAD_INPUT


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.max_texels is not None:  # read by every .ptm reader of this process
        os.environ["PTMSIM_MAX_TEXELS"] = str(args.max_texels)
    if args.device is not None:  # read when the first kernel runs, here and in every child process
        os.environ["PTMSIM_OPENCL_DEVICE"] = args.device
    BARS.reset()
    # A library's warning is never printed raw (file, line, source): each becomes one line of ours.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        code = _run(args)
    for w in caught:
        print(f"ptmsim: warning: {w.category.__name__}: {str(w.message).splitlines()[0] if str(w.message) else ''}",
              file=sys.stderr)
    return code
