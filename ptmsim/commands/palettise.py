"""`ptmsim palettise`: a palettised PTM (K-means table, an index per texel or per channel)."""

from __future__ import annotations

import numpy as np

import ptm

from .._args import BARS, EXIT_OK, bounded_int, file_force_arg

NAME = "palettise"
HELP = "a palettised PTM: K-means table of coefficient vectors, an index per texel (or per RGB channel)"
DESCRIPTION = ("The seed's palettes (docs/palettes.md): K-means (scikit-learn, seeded) over the texels' dequantised "
               "coefficient vectors (and colour, with --colour-in-table), every texel then indexing its nearest entry. "
               "Writes PTM_FORMAT_PTM_LUT (colour per texel) or PTM_FORMAT_PTM_C_LUT (colour in the table) and prints "
               "the error against the input: largest byte error and the relit error over 25 lights in the unit disk. "
               "An RGB PTM's colour is its three polynomials: by default one table of polynomials and an index per "
               "channel (three per texel); with --colour-in-table an entry is a texel's three polynomials and one index "
               "names it.")


def add_arguments(s) -> None:
    s.add_argument("file", metavar="FILE.ptm")
    s.add_argument("-o", "--output", required=True, metavar="OUT.ptm")
    s.add_argument("--entries", type=bounded_int("--entries", 2, ptm.MAX_ENTRIES), required=True, metavar="K",
                   help=f"table entries, 2..{ptm.MAX_ENTRIES} (fewer when the PTM has fewer distinct vectors)")
    s.add_argument("--colour-in-table", action="store_true",
                   help="cluster coefficients and colour together, one index per texel (PTM_C_LUT); for an RGB "
                        "PTM, entries of three polynomials")
    s.add_argument("--seed", type=bounded_int("--seed", 0, 2**31 - 1), default=0,
                   help="K-means seed (default 0): the same seed gives the same file")
    file_force_arg(s)


def run(a) -> int:
    p = ptm.read_ptm(a.file)
    ptm.check_output(a.output, "ptm", [a.file], a.force)
    q = ptm.palettise(p, a.entries, a.colour_in_table, a.seed, progress=BARS)
    fmt = "PTM_C_LUT" if a.colour_in_table else "PTM_LUT"
    data = ptm.encode_ptm(q, fmt)
    ptm.atomic_write_bytes(a.output, data, "ptm", a.force)
    BARS.close()
    coef = int(np.abs(q.coeffs.astype(np.int16) - p.coeffs).max())
    lrgb_colour = a.colour_in_table and p.kind == "LRGB"  # an RGB PTM's colour error is its coefficients'
    colour = int(np.abs(q.rgb.astype(np.int16) - p.rgb).max()) if lrgb_colour else 0
    relit = [np.abs(ptm.relight(q, l).image.astype(np.int16) - ptm.relight(p, l).image) for l in ptm.compression_lights()]
    print(f"wrote {a.output}: PTM_FORMAT_{fmt}, {q.palette.entries} entries, {8 * len(data) / (p.width * p.height):.2f} "
          f"bits per texel ({len(data)} bytes); largest coefficient byte error {coef}"
          + (f", colour byte error {colour}" if lrgb_colour else "")
          + f"; relit error max {max(int(r.max()) for r in relit)}, mean {np.mean([r.mean() for r in relit]):.2f} grey "
          f"levels over {len(relit)} lights")
    return EXIT_OK
