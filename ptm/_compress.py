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

__all__ = ["compression_lights", "candidate_encodings", "smallest_encoding", "relit_max_error", "PALETTE_ENTRIES"]

#: Palette sizes `ptmsim compress` tries (K-means, seed 0; docs/palettes.md).
PALETTE_ENTRIES = (16, 64, 256)


def compression_lights() -> list[tuple[float, float]]:
    """25 lights in the closed unit disk: overhead and rings at 0.35, 0.7 and 1.0."""
    out = [(0.0, 0.0)]
    for r, k in ((0.35, 6), (0.7, 8), (1.0, 10)):
        out += [(r * math.cos(t), r * math.sin(t)) for t in np.linspace(0, 2 * math.pi, k, endpoint=False)]
    return out


def _per_plane(p: Ptm, max_error: int) -> list[tuple[str, tuple[int, ...]]]:
    """JPEG-LS NEAR per plane, proposals for the search to measure: the relit error tolerates more loss
    in the colour planes (an LRGB output moves by NEAR L / 255, at most 2 NEAR) and in a coefficient
    whose scale is small (L moves by at most sum NEAR_i scale_i |term_i|, each term at most 1 in the
    disk). Groups: coefficient planes at a, colour planes at b > a; by scale: coefficient i at
    floor(t / (6 scale_i)) (so L moves by at most t), colour at t, for t = K / 2 and K."""
    k = max_error
    if k == 0:
        return []
    scale = np.abs(np.asarray(p.scale, np.float64))
    by_scale = lambda t: tuple(int(min(32, np.floor(t / (6 * s)))) if s > 0 else 32 for s in scale)
    out = []
    if p.kind == "LRGB":
        for a in range(0, min(k, 4)):
            for b in sorted({min(32, k), min(32, 2 * k)}):
                if b > a:
                    out.append((f"JPEG-LS NEAR a0..a5 {a}, RGB {b}", (a,) * 6 + (b,) * 3))
        for t in sorted({max(1, k // 2), k}):
            c = by_scale(t)
            out.append((f"JPEG-LS NEAR by scale a0..a5 {' '.join(map(str, c))}, RGB {min(32, t)}", c + (min(32, t),) * 3))
    else:
        for t in sorted({max(1, k // 2), k}):
            c = by_scale(t)
            out.append((f"JPEG-LS NEAR by scale a0..a5 {' '.join(map(str, c))} (each channel)", c * 3))
    seen, unique = set(), []
    for label, nears in out:  # a proposal equal to a uniform NEAR is tried as that already
        if nears not in seen and len(set(nears)) > 1:
            seen.add(nears)
            unique.append((label, nears))
    return unique


def candidate_encodings(p: Ptm, max_error: int) -> list[tuple[str, str, dict]]:
    """(label, format, options) to try, for a relit bound of ``max_error`` grey levels."""
    kind = "RGB" if p.kind == "RGB" else "LRGB"
    out = [(f"JPEG-LS NEAR {k}", f"JPEGLS_{kind}", {"near": k, "max_error": k}) for k in range(min(8, max_error), -1, -1)]
    out += [(label, f"JPEGLS_{kind}", {"near": nears, "max_error": 32}) for label, nears in _per_plane(p, max_error)]
    for q in (50, 75, 90, 95):
        for e in sorted({min(255, max_error), max(0, max_error // 2)}):
            out.append((f"JPEG q{q}, side records to {e}", f"JPEG_{kind}", {"quality": q, "max_error": e}))
    for k in PALETTE_ENTRIES:  # an RGB PTM's colour is its polynomials: whole texels, or an index per channel
        out.append((f"palette {k}, colour in the table", "PTM_C_LUT", {"entries": k, "colour_in_table": True}))
        out.append((f"palette {k}, colour per texel", "PTM_LUT", {"entries": k}))
    return out


#: Texels per band of rows the relit error is measured over (the reference is relit band by band
#: with the candidate instead of being kept for every light: 25 lights' images of a 4096^2 PTM
#: would be 16 copies of it).
_BAND = 1 << 16


def relit_max_error(p: Ptm, q: Ptm, lights, stop: int | None = None) -> int:
    """The largest |relight(q) - relight(p)| in output bytes over ``lights``, band by band of rows
    (memory: a band's images, not the whole image's per light); stops as soon as it exceeds
    ``stop`` (the value then is a lower bound, already above it)."""
    rows = max(1, _BAND // p.width)
    worst = 0
    for y0 in range(0, p.height, rows):
        sl = slice(y0, y0 + rows)
        pb, qb = (Ptm(coeffs=x.coeffs[sl], rgb=None if x.rgb is None else x.rgb[sl], scale=x.scale, bias=x.bias)
                  for x in (p, q))
        for l in lights:
            worst = max(worst, int(np.abs(relight(qb, l).image.astype(np.int16) - relight(pb, l).image).max()))
            if stop is not None and worst > stop:
                return worst
    return worst


def _encode_candidate(p: Ptm, fmt: str, opts: dict, cap: int | None) -> bytes | None:
    """A candidate's file, or None when it is known to exceed ``cap`` bytes: a palette's size is
    known before its K-means (LRGB: 6K + 4n or 9K + n payload bytes; RGB: 6K + 3n or 18K + n), a JPEG
    form's once its planes so far exceed it."""
    if "entries" in opts:
        k, in_table = opts.pop("entries"), opts.pop("colour_in_table", False)
        n, rgb = p.width * p.height, p.kind == "RGB"
        payload = (18 * k + n if rgb else 9 * k + n) if in_table else 6 * k + (3 if rgb else 4) * n
        if cap is not None and payload > cap:
            return None
        data = encode_ptm(palettise(p, k, in_table), fmt)
        return data if cap is None or len(data) <= cap else None
    if fmt.startswith("JPEG"):
        return encode_ptm(p, fmt, max_bytes=cap, **opts)
    data = encode_ptm(p, fmt, **opts)
    return data if cap is None or len(data) <= cap else None


def smallest_encoding(p: Ptm, max_error: int, lights=None, progress=None) -> tuple[bytes, dict, list[dict]]:
    """(file bytes, the chosen candidate, every candidate tried) for the smallest encoding whose relit
    error over ``lights`` (default `compression_lights`) is at most ``max_error`` grey levels.

    A candidate that would be larger than the best found so far is abandoned as soon as that is
    known (its row has ``bytes`` None and ``larger_than``): it cannot win, and a JPEG form's side
    records can outgrow the PTM itself. The relit error is measured band by band of rows
    (`relit_max_error`), so the search holds the PTM, one decoded candidate and one file at once."""
    if not (isinstance(max_error, int) and 0 <= max_error <= 255):
        raise PtmError(f"{max_error!r} is outside 0..255", field="max_error")
    lights = lights or compression_lights()
    tried, best = [], None
    cands = candidate_encodings(p, max_error)
    for k, (label, fmt, opts) in enumerate(cands):
        opts = dict(opts)
        cap = None if best is None else len(best[0]) - 1  # only a smaller file can win
        data = _encode_candidate(p, fmt, opts, cap)
        if data is None:  # already larger than the best so far: not finished, not relit
            tried.append({"encoding": label, "format": f"PTM_FORMAT_{fmt}", "bytes": None, "larger_than": cap + 1,
                          "bits_per_texel": None, "relit_max": None, "within": False})
            if progress:
                progress("trying encodings", k + 1, len(cands))
            continue
        worst = relit_max_error(p, parse_ptm(data), lights, max_error)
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
