"""The report's mip-map section: the seed's claim that mip-mapping PTMs is accurate (they are
linear in their coefficients), measured level by level, against mip-mapping a normal map and
shading it ("mip-mapping bump maps effectively smooths geometry"); docs/mipmaps.md."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import ptm

from ._plots import picture_strip

__all__ = ["mip_section", "render_mip", "mip_lights"]


def mip_lights() -> list[tuple[float, float]]:
    """Thirteen lights in the unit disk: overhead, a ring at 0.5 and one at 0.9."""
    out = [(0.0, 0.0)]
    for r, k in ((0.5, 6), (0.9, 6)):
        out += [(r * float(np.cos(t)), r * float(np.sin(t))) for t in np.linspace(0, 2 * np.pi, k, endpoint=False)]
    return out


def _stats(err: list[np.ndarray]) -> dict:
    a = np.concatenate([e.reshape(-1) for e in err])
    return {"max": float(np.max(np.abs(a))), "mean": float(np.mean(np.abs(a)))}


def _output(p: ptm.Ptm, lum: np.ndarray) -> np.ndarray:
    """The canonical reference's output before rounding: RGB L / 255 (LRGB) or L per channel."""
    return p.rgb * lum[..., None] / 255.0 if p.kind == "LRGB" else lum


def _blocks(img: np.ndarray, k: int, shape: tuple[int, int]) -> np.ndarray:
    """Level k's image shown at level 0's size: each texel a 2^k block (cropped)."""
    big = np.repeat(np.repeat(img, 1 << k, axis=0), 1 << k, axis=1)
    return big[: shape[0], : shape[1]]


def mip_section(name: str, p: ptm.Ptm, lights=None, tmp: Path | None = None) -> dict:
    """Per level: |evaluate(mip(P)) - mip(evaluate(P))| in output grey levels (before rounding),
    for the luminance and the colour output, float and 8-bit mip-maps; and the same for a normal
    map mip-mapped then shaded (max(N.L, 0) x 255) against the shading mip-mapped."""
    lights = lights or mip_lights()
    levels = {m: ptm.mip_levels(p, m) for m in ptm.MIP_METHODS}
    plot = None
    if tmp is not None:  # levels 0..4 relit (float), and the byte way's level 3 beside its float one
        show = (0.45, 0.3)
        shape = (p.height, p.width)
        pics = [(f"level {k}: {q.width}x{q.height}", _blocks(ptm.relight(q, show).image, k, shape))
                for k, q in enumerate(levels["float"][:5])]
        if len(levels["bytes"]) > 3:
            pics.append(("level 3, bytes", _blocks(ptm.relight(levels["bytes"][3], show).image, 3, shape)))
        plot = picture_strip(pics, tmp / f"mip_{name}.png", f"{name}: mip levels relit under {show}")
    a0 = p.dequantised()
    rgb0 = None if p.rgb is None else p.rgb.astype(np.float64)
    n0 = ptm.normals(p).normals
    lum0 = [ptm.evaluate_polynomial(a0, *l) for l in lights]
    out0 = [_output(p, L) for L in lum0]
    shade0 = [255.0 * np.clip(n0 @ ptm.light_vector(*l), 0, None) for l in lights]
    rows = []
    a, rgb, lum, out, shade, nrm = a0, rgb0, lum0, out0, shade0, n0
    for k in range(1, len(levels["float"])):
        a = ptm.box_mean(a)
        rgb = None if rgb is None else ptm.box_mean(rgb)
        lum = [ptm.box_mean(L) for L in lum]  # the mip of the evaluation, in float
        out = [ptm.box_mean(o) for o in out]
        shade = [ptm.box_mean(s) for s in shade]
        nrm = ptm.box_mean(nrm)
        nrm = nrm / np.maximum(np.linalg.norm(nrm, axis=-1, keepdims=True), 1e-300)
        lev = levels["float"][k]
        row = {"level": k, "width": lev.width, "height": lev.height,
               # linearity itself: the float coefficients' mip evaluated, no quantisation
               "unquantised_lum": _stats([ptm.evaluate_polynomial(a, *l) - L for l, L in zip(lights, lum)])}
        for m in ptm.MIP_METHODS:
            q = levels[m][k]
            lq = [ptm.evaluate_polynomial(q.dequantised(), *l) for l in lights]
            row[f"{m}_lum"] = _stats([x - L for x, L in zip(lq, lum)])
            row[f"{m}_out"] = _stats([_output(q, x) - o for x, o in zip(lq, out)])
        row["normal_map_shading"] = _stats([255.0 * np.clip(nrm @ ptm.light_vector(*l), 0, None) - s
                                            for l, s in zip(lights, shade)])
        rows.append(row)
    return {"lights": len(lights), "rows": rows, "plot": plot}


def render_mip(inputs: list[dict]) -> list[str]:
    todo = [inp for inp in inputs if "mip" in inp]
    if not todo:
        return []
    L = ["## Mip-maps: the seed's claim, measured", "",
         "Each level of a 2x2 box-filter mip-map (odd sides replicated; docs/mipmaps.md) evaluated under "
         "lights in the unit disk, against the same box filter applied to the full-size evaluation: "
         "|evaluate(mip(P)) - mip(evaluate(P))| in grey levels before rounding, max / mean over texels and "
         "lights. *unquantised*: the float coefficients' mip itself (linearity); *float*: averaged in float, "
         "quantised with the level's own scale and bias; *bytes*: the four bytes summed and rounded (the "
         "hardware way, scale and bias kept). *out* is the colour output RGB L / 255, whose product of two "
         "mip-mapped factors is not linear. Last column: a normal map mip-mapped (and renormalised) then "
         "shaded, max(N.L, 0) x 255, against the shading mip-mapped: the geometry it smooths.", ""]
    for inp in todo:
        m = inp["mip"]
        L += [f"### {inp['name']} ({m['lights']} lights)", "",
              "| level | size | unquantised L | float L | bytes L | float out | bytes out | normal map shaded |",
              "|---:|---|---|---|---|---|---|---|"]
        f = lambda s: f"{s['max']:.3g} / {s['mean']:.3g}"
        for r in m["rows"]:
            L.append(f"| {r['level']} | {r['width']}x{r['height']} | {f(r['unquantised_lum'])} | {f(r['float_lum'])} | "
                     f"{f(r['bytes_lum'])} | {f(r['float_out'])} | {f(r['bytes_out'])} | "
                     f"{f(r['normal_map_shading'])} |")
        L.append("")
        if m.get("plot"):
            L += [f"![mip levels]({m['plot']})", ""]
    return L
