"""The report's reflectance section: normals (from the PTM, by photometric stereo, against ground
truth where known), diffuse gain and specular enhancement beside the plain relight, in float64
(docs/reflectance.md)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

import ptm
from ._fit_report import FitInput
from ._plots import picture_strip

__all__ = ["reflectance_section", "render_reflectance", "SHOW_LIGHT", "SHOW_GAIN", "SHOW_SPECULAR"]

#: The light, gain and specular parameters of the pictures.
SHOW_LIGHT = (0.5, 0.3)
SHOW_GAIN = 2.0
SHOW_SPECULAR = (0.8, 0.6, 30.0)


def _errors(n: np.ndarray, truth: np.ndarray) -> dict:
    e = ptm.angular_error(n, truth)
    return {"mean": float(e.mean()), "median": float(np.median(e)), "p95": float(np.percentile(e, 95))}


def reflectance_section(name: str, p: ptm.Ptm, fit_input: FitInput | None, tmp: Path, progress=None) -> dict:
    """Measure one input's reflectance operations and draw them; a JSON-able dict."""
    t0 = time.perf_counter()
    nrm = ptm.normals(p, progress=progress)
    seconds = time.perf_counter() - t0
    out = {"counts": nrm.counts, "normals_seconds": seconds,
           "normals_mtexels_per_s": p.width * p.height / seconds / 1e6,
           "light": list(SHOW_LIGHT), "gain": SHOW_GAIN, "specular": list(SHOW_SPECULAR)}
    pictures = [("relit", ptm.relight(p, SHOW_LIGHT).image),
                (f"diffuse gain {SHOW_GAIN:g}", _gain_image(p, nrm)),
                ("specular kd {:g} ks {:g} n {:g}".format(*SHOW_SPECULAR), ptm.specular(p, SHOW_LIGHT, *SHOW_SPECULAR,
                                                                                    nrm=nrm)),
                ("normals: PTM", ptm.normal_map_bytes(nrm.normals))]
    if fit_input is not None:
        ps = ptm.photometric_stereo(fit_input.capture)
        pictures.append(("normals: photometric stereo", ptm.normal_map_bytes(ps)))
        out["ptm_against_ps"] = _errors(nrm.normals, ps)
        if fit_input.surface is not None:
            truth = fit_input.surface.normals
            pictures.append(("normals: ground truth", ptm.normal_map_bytes(truth)))
            out["ptm_against_truth"] = _errors(nrm.normals, truth)
            out["ps_against_truth"] = _errors(ps, truth)
    out["plot"] = picture_strip(pictures, tmp / f"reflectance_{name}.png", name)
    return out


def _gain_image(p: ptm.Ptm, nrm: ptm.Normals) -> np.ndarray:
    f = ptm.diffuse_gain(p, SHOW_GAIN, nrm)
    lum = ptm.evaluate_polynomial(f.coeffs, *SHOW_LIGHT)
    x = f.rgb * lum[..., None] / 255.0 if f.rgb is not None else lum
    return np.clip(np.floor(x + 0.5), 0, 255).astype(np.uint8)


def render_reflectance(inputs: list[dict]) -> list[str]:
    rows = [inp for inp in inputs if "reflectance" in inp]
    if not rows:
        return []
    L = ["## Reflectance operations (float64)", "",
         "Normals where each texel's polynomial is largest over the unit disk (the seed's stationary point where "
         "it is a maximum inside the disk, else the maximum on the rim), photometric stereo from the capture where "
         "there is one, and the seed's diffuse gain and specular enhancement, all in float64 "
         "(docs/reflectance.md). Angular errors in degrees; the fixed-point datapaths for these operations are "
         "not built yet.", "",
         "| input | interior | rim: point outside | rim: no maximum | flat | normals Mtexel/s | PTM vs truth "
         "(mean / median / 95%) | photometric stereo vs truth | PTM vs photometric stereo |",
         "|---|---:|---:|---:|---:|---:|---|---|---|"]
    fmt = lambda e: "-" if e is None else f"{e['mean']:.2f} / {e['median']:.2f} / {e['p95']:.2f}"
    for inp in rows:
        r = inp["reflectance"]
        c = list(r["counts"].values())
        L.append(f"| {inp['name']} | {c[0]} | {c[1]} | {c[2]} | {c[3]} | {r['normals_mtexels_per_s']:.2f} | "
                 f"{fmt(r.get('ptm_against_truth'))} | {fmt(r.get('ps_against_truth'))} | "
                 f"{fmt(r.get('ptm_against_ps'))} |")
    L.append("")
    for inp in rows:
        r = inp["reflectance"]
        L += [f"![reflectance operations on {inp['name']}]({r['plot']})", "",
              f"Light ({r['light'][0]:g}, {r['light'][1]:g}); diffuse gain {r['gain']:g}; specular kd, ks, n = "
              + ", ".join(f"{x:g}" for x in r["specular"]) + ".", ""]
    return L
