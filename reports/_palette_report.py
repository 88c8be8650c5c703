"""The report's palette and bump-map sections (docs/palettes.md, docs/bumpmaps.md): what a palette
of K entries costs in relit grey levels, both forms, with the lookup datapaths checked bit for bit
against their base on the palettised PTM and a palettised render beside the original; and how well a
bump map's PTM (the seed's "convert normals to PTM using LUT") fits direct N.L shading."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import ptm
import rtl_model

from ._mip_report import mip_lights
from ._plots import picture_strip

__all__ = ["palette_section", "render_palette", "bump_section", "render_bump", "PALETTE_SIZES", "SHOW_LIGHT"]

#: Palette sizes measured, and the light the pictures are drawn under.
PALETTE_SIZES = (4, 16, 64, 256)
SHOW_LIGHT = (0.45, 0.3)
#: The Blinn exponent of the specular bump PTM measured beside the diffuse one.
BUMP_SPECULAR = 20.0


def palette_section(name: str, p: ptm.Ptm, tmp: Path) -> dict | None:
    """Per K and form: bits per texel, the largest coefficient and colour byte errors, the relit error
    (canonical reference, 13 lights in the unit disk); whether mmx-lut and vlsi-lut equal mmx and vlsi
    on the palettised PTM under those lights (np.array_equal on every image); a picture strip. None
    for RGB PTMs (no report input is one; their palettes are tested in tests/test_*palette.py)."""
    if p.kind != "LRGB":
        return None
    lights = mip_lights()
    ref = [ptm.relight(p, l).image.astype(np.int16) for l in lights]
    rows, pictures = [], [("original", ptm.relight(p, SHOW_LIGHT).image)]
    lookup_equal = True
    for k in PALETTE_SIZES:
        for in_table in (False, True):
            q = ptm.palettise(p, k, in_table)
            fmt = "PTM_C_LUT" if in_table else "PTM_LUT"
            nbytes = len(ptm.encode_ptm(q, fmt))
            relit = np.concatenate([np.abs(ptm.relight(q, l).image - r).ravel() for l, r in zip(lights, ref)])
            rows.append({"entries": k, "format": f"PTM_FORMAT_{fmt}", "used_entries": q.palette.entries,
                         "bits_per_texel": 8 * nbytes / (p.width * p.height),
                         "max_coefficient_error": int(np.abs(q.coeffs.astype(np.int16) - p.coeffs).max()),
                         "max_colour_error": int(np.abs(q.rgb.astype(np.int16) - p.rgb).max()),
                         "relit_max": int(relit.max()), "relit_mean": float(relit.mean())})
            if k in (16, 256):
                pictures.append((f"{k} entries, colour {'in the table' if in_table else 'per texel'}",
                                 ptm.relight(q, SHOW_LIGHT).image))
            if k == 64:  # the lookup datapaths against their base, on this palette
                for name_ in ("mmx-lut", "vlsi-lut"):
                    cfg = rtl_model.lookup.LOOKUP.preset(name_)
                    for l in lights:
                        lookup_equal &= bool(np.array_equal(rtl_model.lookup.run_lookup(q, l, cfg).out,
                                                            rtl_model.evaluate(q, l, cfg.base)))
    plot = picture_strip(pictures, tmp / f"palette_{name}.png", f"{name}: palettes under light {SHOW_LIGHT}")
    return {"lights": len(lights), "rows": rows, "lookup_bit_exact": lookup_equal, "plot": plot,
            "light": list(SHOW_LIGHT)}


def render_palette(inputs: list[dict]) -> list[str]:
    todo = [inp for inp in inputs if inp.get("palette")]
    if not todo:
        return []
    L = ["## Palettes", "",
         "K-means palettes (docs/palettes.md: scikit-learn, seed 0, on the scaled coefficient vectors; with the "
         "colour in the table, on the colour too) of each input, stored raw as PTM_LUT (an index and R, G, B per "
         "texel) or PTM_C_LUT (an index per texel). Relit error: the canonical reference's output bytes against the "
         "unpalettised PTM's, over lights in the unit disk, in grey levels.", ""]
    for inp in todo:
        c = inp["palette"]
        L += [f"### {inp['name']} ({c['lights']} lights)", "",
              "| entries | format | bits / texel | max coefficient error | max colour error | relit max | "
              "relit mean |", "|---:|---|---:|---:|---:|---:|---:|"]
        for r in c["rows"]:
            L.append(f"| {r['entries']} ({r['used_entries']} made) | {r['format']} | {r['bits_per_texel']:.2f} | "
                     f"{r['max_coefficient_error']} | {r['max_colour_error']} | {r['relit_max']} | "
                     f"{r['relit_mean']:.2f} |")
        verdict = "equal" if c["lookup_bit_exact"] else "NOT equal"
        L += ["", f"The lookup datapaths mmx-lut and vlsi-lut on the 64-entry palettes: {verdict} to mmx and vlsi on "
              "the same palettised PTM, image for image under every light above (np.array_equal).", "",
              f"![palettes]({c['plot']})", ""]
    return L


def bump_section(name: str, normals: np.ndarray, source: str, tmp: Path) -> dict:
    """A bump map's PTM from ``normals`` (H, W, 3), diffuse and with a Blinn highlight: its fit error
    against direct shading (ptm.bump_fit_error) and a picture of both under one light."""
    nb = ptm.normal_map_bytes(normals)
    out = {"source": source}
    light = ptm.light_vector(*SHOW_LIGHT)
    n = ptm.normals_from_bytes(nb)
    pictures = [("normal map", nb)]
    for label, spec, k in (("diffuse", None, 1.0), (f"specular n {BUMP_SPECULAR:g}", BUMP_SPECULAR, 0.5)):
        p = ptm.bump_ptm(nb, spec)
        out[label.split()[0]] = ptm.bump_fit_error(p, nb, spec)
        # diffuse plus highlight reaches 510: the specular pair is drawn at half brightness, not clipped
        show = " (x0.5 to show)" if k != 1 else ""

        def grey(x):
            return np.clip(np.rint(k * x), 0, 255).astype(np.uint8)

        pictures.append((f"{label}: shaded{show}", grey(ptm.shade(n, light, spec))))
        pictures.append((f"{label}: bump PTM{show}", grey(ptm.relight(p, SHOW_LIGHT).luminance)))
    grey = [(c, img if img.ndim == 3 else np.repeat(img[..., None], 3, axis=2)) for c, img in pictures]
    out["plot"] = picture_strip(grey, tmp / f"bump_{name}.png", f"{name}: bump map as a PTM, light {SHOW_LIGHT}")
    return out


def render_bump(inputs: list[dict]) -> list[str]:
    todo = [inp for inp in inputs if inp.get("bump")]
    if not todo:
        return []
    L = ["## Bump maps as PTMs", "",
         "The seed's \"convert normals to PTM using LUT\" (docs/bumpmaps.md): each input's normal map turned into a "
         "PTM by the table of fitted biquadratics, relit, against direct shading 255 max(N.L, 0) (+ 255 (N.H)^n) of "
         "the same quantised normals, over a dense hemisphere of lights; grey levels of the unrounded luminance.", "",
         "| input | normals | shading | lights | mean | max | lights >= 30 deg | mean | max |",
         "|---|---|---|---:|---:|---:|---:|---:|---:|"]
    for inp in todo:
        b = inp["bump"]
        for key in ("diffuse", "specular"):
            e = b[key]
            L.append(f"| {inp['name']} | {b['source']} | {key} | {e['lights']} | {e['mean']:.2f} | {e['max']:.1f} | "
                     f"{e['lights_high']} | {e['mean_high']:.2f} | {e['max_high']:.1f} |")
    L.append("")
    L += [f"![bump maps]({inp['bump']['plot']})" for inp in todo] + [""]
    return L
