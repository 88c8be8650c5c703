"""The report's rate/distortion table: bits per texel of each stored form against the coefficient
error and the relit error a viewer sees, beside the seed's figures (docs/formats.md)."""

from __future__ import annotations

from pathlib import Path

import imagecodecs
import numpy as np

import ptm

from ._mip_report import mip_lights
from ._plots import rate_distortion

__all__ = ["compression_section", "render_compression", "SEED_FIGURES"]

#: The seed's "perceptually lossless" figures, bits per pixel (slides: original 72-144).
SEED_FIGURES = {"lossless": 27.4, "1 grey level": 17.1, "2 grey levels": 13.5, "4 grey levels": 10.1}
#: Palette sizes in the table (ptm.palettise, seed 0).
PALETTE_ENTRIES = (16, 64, 256)
#: libjxl's effort for the lossless baseline rows (its default; docs/formats.md has effort 9 too).
JPEG_XL_EFFORT = 7


def _jpeg_xl_rows(p: ptm.Ptm) -> list[dict]:
    """JPEG XL lossless on the same nine byte planes, the baseline ptmsim's lossless form is measured
    against: each plane as a grey image, and the colour planes as one RGB image (libjxl's reversible
    colour transforms between them). Not a .ptm form: measured by round trip, each stream decoded and
    compared with its planes, so the 0 error in the row is measured, not assumed."""
    planes = np.concatenate([p.coeffs, p.rgb], axis=2)
    groups = {"JPEG XL lossless per plane (baseline, not a .ptm form)": [[k] for k in range(9)],
              "JPEG XL lossless, colour as one RGB image (baseline, not a .ptm form)": [[k] for k in range(6)] + [[6, 7, 8]]}
    rows = []
    for label, group in groups.items():
        size = 0
        for ks in group:
            image = np.ascontiguousarray(planes[:, :, ks[0]] if len(ks) == 1 else planes[:, :, ks])
            stream = imagecodecs.jpegxl_encode(image, lossless=True, effort=JPEG_XL_EFFORT)
            back = imagecodecs.jpegxl_decode(stream).reshape(image.shape)
            if not np.array_equal(back, image):  # libjxl's lossless mode broke its promise: no row to show
                raise RuntimeError(f"JPEG XL's lossless round trip changed planes {ks} ({label})")
            size += len(stream)
        rows.append({"encoding": label, "bytes": size, "bits_per_texel": 8 * size / (p.width * p.height),
                     "max_coefficient_error": 0, "relit_max": 0, "relit_mean": 0.0, "baseline": True})
    return rows


def _encodings(p: ptm.Ptm) -> list[tuple[str, dict]]:
    out = [("raw LRGB", {"format": "LRGB"})]
    for q in (50, 75, 90, 95):
        out.append((f"JPEG q{q}", {"format": "JPEG_LRGB", "quality": q, "max_error": 255}))
    out.append(("JPEG q95, side records to 4", {"format": "JPEG_LRGB", "quality": 95, "max_error": 4}))
    for near in (0, 1, 2, 4):
        out.append((f"JPEG-LS NEAR {near}", {"format": "JPEGLS_LRGB", "near": near, "max_error": near}))
    for near in (1, 2):
        out.append((f"JPEG-LS NEAR {near}, no prediction", {"format": "JPEGLS_LRGB", "near": near, "max_error": near,
                                                             "predict": False}))
    for k in PALETTE_ENTRIES:
        out.append((f"palette {k}, colour per texel (PTM_LUT)", {"format": "PTM_LUT", "entries": k}))
        out.append((f"palette {k}, colour in the table (PTM_C_LUT)", {"format": "PTM_C_LUT", "entries": k,
                                                                     "colour_in_table": True}))
    return out


def compression_section(name: str, p: ptm.Ptm, tmp: Path | None = None) -> dict | None:
    """Each encoding's size and distortion on an LRGB PTM (None for RGB PTMs); with ``tmp``, the
    rate/distortion plot drawn there."""
    if p.kind != "LRGB":
        return None
    lights = mip_lights()
    ref = [ptm.relight(p, l).image.astype(np.int64) for l in lights]
    texels = p.width * p.height
    rows = []
    for label, opts in _encodings(p):
        opts = dict(opts)
        fmt = opts.pop("format")
        src = p
        if "entries" in opts:  # a palette: K-means first (ptm.palettise), then its file
            src = ptm.palettise(p, opts.pop("entries"), opts.pop("colour_in_table", False))
        data = ptm.encode_ptm(src, fmt, **opts)
        q = ptm.parse_ptm(data)
        coef = int(max(np.abs(q.coeffs.astype(np.int64) - p.coeffs).max(), np.abs(q.rgb.astype(np.int64) - p.rgb).max()))
        relit = np.concatenate([np.abs(ptm.relight(q, l).image.astype(np.int64) - r).ravel()
                                for l, r in zip(lights, ref)])
        rows.append({"encoding": label, "bytes": len(data), "bits_per_texel": 8 * len(data) / texels,
                     "max_coefficient_error": coef, "relit_max": int(relit.max()),
                     "relit_mean": float(relit.mean())})
    rows += _jpeg_xl_rows(p)
    out = {"lights": len(lights), "rows": rows, "seed": SEED_FIGURES}
    if tmp is not None:
        out["plot"] = rate_distortion(rows, SEED_FIGURES, tmp / f"rate_distortion_{name}.png",
                                      f"{name}: bits per texel against relit error ({len(lights)} lights)")
    return out


def render_compression(inputs: list[dict]) -> list[str]:
    todo = [inp for inp in inputs if inp.get("compression")]
    if not todo:
        return []
    L = ["## Compression: rate against distortion", "",
         "Each stored form of the PTM (docs/formats.md): its size in bits per texel, the largest error of any "
         "coefficient or colour byte, and the relit error a viewer sees (the canonical reference's output bytes "
         "under lights in the unit disk, decoded against original, in grey levels). The JPEG forms code planes "
         "against earlier ones (the note's reference-plane prediction: it removes correlation between byte "
         "planes) unless marked; side records bound the error where asked. The palettes (docs/palettes.md) are "
         "K-means over the coefficient vectors (and the colour, in the table) with an 8-bit index per texel, stored "
         "raw.", ""]
    for inp in todo:
        c = inp["compression"]
        L += [f"### {inp['name']} ({c['lights']} lights)", "",
              "| encoding | bits / texel | max coefficient error | relit max | relit mean |",
              "|---|---:|---:|---:|---:|"]
        for r in c["rows"]:
            L.append(f"| {r['encoding']} | {r['bits_per_texel']:.2f} | {r['max_coefficient_error']} | "
                     f"{r['relit_max']} | {r['relit_mean']:.3f} |")
        ours = next(r for r in c["rows"] if r["encoding"] == "JPEG-LS NEAR 0")
        jxl = min((r for r in c["rows"] if r.get("baseline")), key=lambda r: r["bits_per_texel"])
        verdict = "beats" if ours["bits_per_texel"] < jxl["bits_per_texel"] else "does not beat"
        L += ["", f"Lossless, ptmsim's form (JPEG-LS NEAR 0 with plane prediction, "
              f"{ours['bits_per_texel']:.2f} bits per texel) {verdict} JPEG XL's best here "
              f"({jxl['bits_per_texel']:.2f}, {jxl['encoding'].split(' (')[0]}; effort {JPEG_XL_EFFORT}). "
              "docs/formats.md lists the routes measured against it."]
        seed = c["seed"]
        L += ["", "The seed's figures for perceptually lossless results (bits per pixel, an original of 72-144): "
              + ", ".join(f"{k} {v}" for k, v in seed.items()) + ". Their error is in relit grey levels, as the "
              "relit max column here; compare rows whose relit max matches (a NEAR k row's relit error can exceed "
              "k: a coefficient error is multiplied by the light's terms and the colour).", ""]
        if c.get("plot"):
            L += [f"![rate against distortion]({c['plot']})", ""]
    return L
