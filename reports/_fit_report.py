"""The fit report: how well a fitted, quantised PTM reproduces its photographs."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

import ptm

__all__ = ["FitInput", "fit_section", "render_fit"]

#: Lights the report relights at: overhead, two in the dome, one extrapolated.
DEFAULT_RELIGHTS = ((0.0, 0.0), (0.5, 0.5), (-0.6, 0.3), (1.6, -0.4))


@dataclasses.dataclass(frozen=True, eq=False)
class FitInput:
    """One capture to report on; ``surface`` is the ground truth when known (synthetic)."""

    name: str
    capture: ptm.Capture
    surface: ptm.Surface | None = None


def _psnr(mse: float) -> float | None:
    """PSNR in dB; None for an exact match (JSON has no infinity)."""
    return None if mse == 0 else float(10.0 * np.log10(255.0**2 / mse))


def _db(x: float | None) -> str:
    return "exact" if x is None else f"{x:.2f}"


def fit_section(inp: FitInput, out_dir: Path, relights=DEFAULT_RELIGHTS, progress=None,
                p: ptm.Ptm | None = None) -> dict:
    """Compare the quantised PTM ``p`` (fitted here if not given) with every photograph;
    write images into ``out_dir``; return the JSON section."""
    cap = inp.capture
    if p is None:
        p = ptm.quantise(ptm.fit(cap.images, cap.lights, "LRGB", progress=progress))
    dirs = cap.lights.directions
    per_light = []
    sq_total = 0.0
    for i in range(len(cap.lights)):
        lu, lv, lz = (float(c) for c in dirs[i])
        # Float64 throughout: uint8 differences would wrap.
        diff = ptm.relight(p, (lu, lv)).image.astype(np.float64) - cap.images[i].astype(np.float64)
        sq = diff * diff
        mse = float(sq.mean())
        sq_total += mse
        row = {"index": i, "lu": lu, "lv": lv, "lz": lz,
               "elevation_deg": float(np.degrees(np.arcsin(np.clip(lz, -1, 1)))),
               "rmse": float(np.sqrt(mse)), "psnr_db": _psnr(mse)}
        if inp.surface is not None:
            lit = ptm.shadow_mask(inp.surface.height, dirs[i]) > 0.5
            shadow_sq = sq[~lit]
            row["shadow_fraction"] = float((~lit).mean())
            row["rmse_in_cast_shadow"] = float(np.sqrt(shadow_sq.mean())) if shadow_sq.size else None
            row["rmse_lit"] = float(np.sqrt(sq[lit].mean())) if lit.any() else None
            # Highlight: where the specular term adds more than 8 grey levels.
            highlight = ptm.specular_term(inp.surface, dirs[i]) * lit * 255 * ptm.SYNTH_EXPOSURE > 8
            row["highlight_fraction"] = float(highlight.mean())
            row["rmse_in_highlight"] = float(np.sqrt(sq[highlight].mean())) if highlight.any() else None
        per_light.append(row)
    mse_all = sq_total / len(cap.lights)
    images_dir = out_dir / inp.name
    images_dir.mkdir(parents=True, exist_ok=True)
    relit = []
    for lu, lv in relights:
        name = f"relit_lu{lu:+.2f}_lv{lv:+.2f}.png"
        ptm.write_png(ptm.relight(p, (lu, lv)).image, images_dir / name)
        relit.append({"lu": lu, "lv": lv, "outside_unit_disk": bool(lu * lu + lv * lv > 1), "file": f"{inp.name}/{name}"})
    worst = max(per_light, key=lambda r: r["rmse"])
    comparison = f"{inp.name}/worst_light_comparison.png"
    _save_comparison(cap.images[worst["index"]], ptm.relight(p, (worst["lu"], worst["lv"])).image,
                     out_dir / comparison, worst)
    plot = f"{inp.name}/fit_psnr_by_elevation.png"
    _plot_psnr(per_light, out_dir / plot, inp.name)
    return {
        "name": inp.name,
        "width": p.width, "height": p.height, "lights": len(cap.lights),
        "condition_number": ptm.LightSolver(cap.lights.lu, cap.lights.lv).condition,
        "scale": p.scale.tolist(), "bias": p.bias.tolist(),
        "fit": {"per_light": per_light, "overall": {"rmse": float(np.sqrt(mse_all)), "psnr_db": _psnr(mse_all)},
                "worst_light": worst["index"]},
        "files": {"relit": relit, "comparison": comparison, "psnr_plot": plot},
    }


def _save_comparison(photo, relit, path: Path, row: dict) -> None:
    """Photograph | PTM | |difference| x4, one strip."""
    diff = np.abs(photo.astype(np.int16) - relit.astype(np.int16)) * 4
    strip = np.concatenate([photo, relit, np.clip(diff, 0, 255).astype(np.uint8)], axis=1)
    ptm.write_png(strip, path)


def _plot_psnr(per_light, path: Path, title: str) -> None:
    from ._plots import _plt, _save

    fig, ax = _plt().subplots(figsize=(6, 3.5), dpi=100)
    rows = [r for r in per_light if r["psnr_db"] is not None]
    ax.scatter([r["elevation_deg"] for r in rows], [r["psnr_db"] for r in rows], s=14)
    ax.set_xlabel("light elevation (degrees above horizon)")
    ax.set_ylabel("PSNR of PTM vs photograph (dB)")
    ax.set_title(f"{title}: fit error per light")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    _save(fig, path)


def render_fit(inp: dict) -> str:
    """The Markdown of one input's fit section, rendered only from its results."""
    out = []
    fit = inp["fit"]
    out += [f"## {inp['name']}: fit error", "",
            f"{inp['width']}x{inp['height']} texels, {inp['lights']} lights, light-matrix condition number "
            f"{inp['condition_number']:.1f}. Fitted as LRGB by SVD, quantised to 8 bits "
            f"(scale {', '.join(f'{s:.4g}' for s in inp['scale'])}; bias "
            f"{', '.join(str(b) for b in inp['bias'])}), relit with the canonical float64 reference and "
            "compared with each photograph in float.", "",
            f"Overall: RMSE {fit['overall']['rmse']:.2f} grey levels, PSNR {_db(fit['overall']['psnr_db'])} dB.", "",
            f"![PSNR by elevation]({inp['files']['psnr_plot']})", ""]
    has_shadow = "rmse_in_cast_shadow" in fit["per_light"][0]
    head = "| light | lu | lv | elevation | RMSE | PSNR (dB) |"
    rule = "|---:|---:|---:|---:|---:|---:|"
    if has_shadow:
        head += " cast shadow | RMSE in shadow | RMSE lit | highlight | RMSE in highlight |"
        rule += "---:|---:|---:|---:|---:|"
    out += [head, rule]
    for r in fit["per_light"]:
        line = (f"| {r['index']} | {r['lu']:+.3f} | {r['lv']:+.3f} | {r['elevation_deg']:.1f} | "
                f"{r['rmse']:.2f} | {_db(r['psnr_db'])} |")
        if has_shadow:
            sh = r["rmse_in_cast_shadow"]
            lit = r["rmse_lit"]
            hl = r["rmse_in_highlight"]
            line += (f" {100 * r['shadow_fraction']:.1f}% | {'-' if sh is None else f'{sh:.2f}'} | "
                     f"{'-' if lit is None else f'{lit:.2f}'} | {100 * r['highlight_fraction']:.1f}% | "
                     f"{'-' if hl is None else f'{hl:.2f}'} |")
        out.append(line)
    w = fit["per_light"][fit["worst_light"]]
    out += ["", f"Where the fit errs most: light {w['index']} (elevation {w['elevation_deg']:.1f} degrees). "
            "Photograph, PTM and 4x difference; a biquadratic in (lu, lv) cannot switch a cast shadow on "
            "and off, so hard shadows soften and highlights spread, as the seed's slide says:", "",
            f"![worst light]({inp['files']['comparison']})", "", "Relit with the 8-bit PTM:", ""]
    for r in inp["files"]["relit"]:
        note = " (outside the unit disk: extrapolated)" if r["outside_unit_disk"] else ""
        out.append(f"- lu {r['lu']:+.2f}, lv {r['lv']:+.2f}{note}: ![relit]({r['file']})")
    out.append("")
    return "\n".join(out)


