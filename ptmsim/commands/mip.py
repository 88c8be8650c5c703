"""`ptmsim mip`: every mip-map level of a PTM, as .ptm files."""

from __future__ import annotations

import ptm

from .._args import BARS, EXIT_OK, force_arg

NAME = "mip"
HELP = "every mip-map level of a PTM down to 1x1, as .ptm files"
DESCRIPTION = ("A 2x2 box filter level by level (odd sides repeat their last row or column; docs/mipmaps.md): "
               "--method float averages the dequantised coefficients and quantises each level with its own scale and "
               "bias; --method bytes sums the four bytes and rounds (the hardware way, scale and bias kept). Writes "
               "DIR/level_00.ptm (the input) .. level_NN.ptm (1x1), atomically.")


def add_arguments(s) -> None:
    s.add_argument("file", metavar="FILE.ptm")
    s.add_argument("-o", "--output", required=True, metavar="DIR")
    s.add_argument("--method", default="float", choices=["float", "bytes"], help="default float")
    s.add_argument("--rounding", default="RND", choices=["RND", "TRN"],
                   help="--method bytes: (s + 2) >> 2 (RND, default) or s >> 2 (TRN)")
    force_arg(s)


def run(a) -> int:
    p = ptm.read_ptm(a.file)
    if a.rounding != "RND" and a.method != "bytes":
        raise ptm.PtmError("--rounding is for --method bytes; the float method quantises with its own rule")
    levels = ptm.mip_levels(p, a.method, a.rounding, progress=BARS)
    fmt = p.format if p.format in ("PTM_FORMAT_LRGB", "PTM_FORMAT_RGB", "PTM_FORMAT_LUM") else None
    with ptm.atomic_directory(a.output, "mip", a.force, inputs=[a.file]) as tmp:
        for k, q in enumerate(levels):
            ptm.write_ptm(q, tmp / f"level_{k:02d}.ptm", fmt)
    print(f"wrote {len(levels)} levels to {a.output}: " + ", ".join(f"{q.width}x{q.height}" for q in levels)
          + f" ({a.method}" + (f", {a.rounding}" if a.method == "bytes" else "") + ")")
    return EXIT_OK
