"""`ptmsim compress`: the smallest stored form within a relit error."""

from __future__ import annotations

import ptm

from .._args import BARS, EXIT_OK, bounded_int, file_force_arg

NAME = "compress"
HELP = "the smallest stored form whose relit error stays within K grey levels"
DESCRIPTION = ("Try JPEG-LS at NEAR K down to 0 and JPEG at qualities 50-95 with side records (docs/formats.md), "
               "read each back, relight it under 25 lights in the unit disk and keep the smallest whose largest error "
               "in the canonical reference's output bytes is at most --max-error. Lossless JPEG-LS always qualifies. "
               "The bound holds over those lights, not every light.")


def add_arguments(s) -> None:
    s.add_argument("file", metavar="FILE.ptm")
    s.add_argument("-o", "--output", required=True, metavar="OUT.ptm")
    s.add_argument("--max-error", type=bounded_int("--max-error", 0, 255), required=True, metavar="K",
                   help="largest relit error allowed, grey levels 0..255")
    file_force_arg(s)


def run(a) -> int:
    p = ptm.read_ptm(a.file)
    ptm.check_output(a.output, "ptm", [a.file], a.force)
    data, best, tried = ptm.smallest_encoding(p, a.max_error, progress=BARS)
    ptm.atomic_write_bytes(a.output, data, "ptm", a.force)
    BARS.close()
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
