"""`ptmsim info`: a .ptm file's header and byte layout."""

from __future__ import annotations

import dataclasses
import json

import ptm

from .._args import EXIT_OK

NAME = "info"
HELP = "describe a .ptm file: format, size, scale, bias, byte layout"
DESCRIPTION = "Print a .ptm file's header and where each part of its payload lies."


def add_arguments(s) -> None:
    s.add_argument("file", metavar="FILE.ptm")
    s.add_argument("--json", action="store_true", help="print the result as one JSON document")


def run(a) -> int:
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
        c_lut = hd.format.endswith("C_LUT")
        if hd.palette_rgb:  # an RGB PTM's colour is its polynomials
            print(f"palette:  {hd.entries} entries, " + ("each a texel's R, G, B polynomials, one index per texel"
                                                         if c_lut else "each one polynomial, an index per channel"))
        else:
            print(f"palette:  {hd.entries} entries, colour " + ("in the table" if c_lut else "per texel"))
    if hd.jpeg is not None:
        print(f"jpeg:     quality {hd.jpeg.quality}, refs {list(hd.jpeg.refs)}, transforms {list(hd.jpeg.transforms)}")
    print(f"header:   {hd.payload_offset} bytes; file {hd.file_size} bytes")
    print("layout (rows stored bottom-up):")
    for name, off, size in hd.layout():
        print(f"  {off:>10}  {size:>10}  {name}")
    return EXIT_OK
