"""The smallest stored form of a PTM whose relit error stays within a bound (`ptmsim compress`):
every candidate encoding is written, read back and relit under a light set, and the smallest whose
largest relit error (in the canonical reference's output grey levels) is within the bound wins.
Lossless JPEG-LS always qualifies, so there is always an answer (docs/formats.md)."""

from __future__ import annotations

import math

import numpy as np

from ._container import Ptm
from ._errors import PtmError
from ._ptmfile import encode_ptm, parse_ptm
from ._palette import palettise
from ._relight import relight

__all__ = ["compression_lights", "candidate_encodings", "smallest_encoding", "PALETTE_ENTRIES"]

#: Palette sizes `ptmsim compress` tries (K-means, seed 0; docs/palettes.md).
PALETTE_ENTRIES = (16, 64, 256)


def compression_lights() -> list[tuple[float, float]]:
    """25 lights in the closed unit disk: overhead and rings at 0.35, 0.7 and 1.0."""
    out = [(0.0, 0.0)]
    for r, k in ((0.35, 6), (0.7, 8), (1.0, 10)):
        out += [(r * math.cos(t), r * math.sin(t)) for t in np.linspace(0, 2 * math.pi, k, endpoint=False)]
    return out


def candidate_encodings(p: Ptm, max_error: int) -> list[tuple[str, str, dict]]:
    """(label, format, options) to try, for a relit bound of ``max_error`` grey levels."""
    kind = "RGB" if p.kind == "RGB" else "LRGB"
    out = [(f"JPEG-LS NEAR {k}", f"JPEGLS_{kind}", {"near": k, "max_error": k}) for k in range(min(8, max_error), -1, -1)]
    for q in (50, 75, 90, 95):
        for e in sorted({min(255, max_error), max(0, max_error // 2)}):
            out.append((f"JPEG q{q}, side records to {e}", f"JPEG_{kind}", {"quality": q, "max_error": e}))
    if kind == "LRGB":  # palettes hold one polynomial per entry
        for k in PALETTE_ENTRIES:
            out.append((f"palette {k}, colour in the table", "PTM_C_LUT", {"entries": k, "colour_in_table": True}))
            out.append((f"palette {k}, colour per texel", "PTM_LUT", {"entries": k}))
    return out


def smallest_encoding(p: Ptm, max_error: int, lights=None, progress=None) -> tuple[bytes, dict, list[dict]]:
    """(file bytes, the chosen candidate, every candidate tried) for the smallest encoding whose relit
    error over ``lights`` (default `compression_lights`) is at most ``max_error`` grey levels."""
    if not (isinstance(max_error, int) and 0 <= max_error <= 255):
        raise PtmError(f"{max_error!r} is outside 0..255", field="max_error")
    lights = lights or compression_lights()
    ref = [relight(p, l).image.astype(np.int16) for l in lights]
    tried, best = [], None
    cands = candidate_encodings(p, max_error)
    for k, (label, fmt, opts) in enumerate(cands):
        opts = dict(opts)
        src = p
        if "entries" in opts:  # a palette: K-means first, then its file
            src = palettise(p, opts.pop("entries"), opts.pop("colour_in_table", False))
        data = encode_ptm(src, fmt, **opts)
        q = parse_ptm(data)
        worst = 0
        for l, r in zip(lights, ref):
            worst = max(worst, int(np.abs(relight(q, l).image.astype(np.int16) - r).max()))
            if worst > max_error:
                break  # already out: no need to relight the rest
        row = {"encoding": label, "format": f"PTM_FORMAT_{fmt}", "bytes": len(data),
               "bits_per_texel": 8 * len(data) / (p.width * p.height), "relit_max": worst,
               "within": worst <= max_error}
        tried.append(row)
        if row["within"] and (best is None or len(data) < len(best[0])):
            best = (data, row)
        if progress:
            progress("trying encodings", k + 1, len(cands))
    assert best is not None  # JPEG-LS NEAR 0 is lossless: its relit error is 0
    return best[0], best[1], tried
