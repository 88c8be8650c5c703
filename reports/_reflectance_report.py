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
#: The gain of the diffuse-gain stage's precision study: not a dyadic number, so the gain register's
#: rounding shows too.
STUDY_GAIN = 1.7
SHOW_SPECULAR = (0.8, 0.6, 30.0)


def _errors(n: np.ndarray, truth: np.ndarray) -> dict:
    e = ptm.angular_error(n, truth)
    return {"mean": float(e.mean()), "median": float(np.median(e)), "p95": float(np.percentile(e, 95))}


def time_normals(p: ptm.Ptm) -> dict:
    """``ptm.normals`` on ``p`` timed once: the reflectance table's speed column. The report calls it in its
    throughput phase, after the background synthesis, so nothing else runs beside it."""
    t0 = time.perf_counter()
    ptm.normals(p)
    seconds = time.perf_counter() - t0
    return {"normals_seconds": seconds, "normals_mtexels_per_s": p.width * p.height / seconds / 1e6}


def reflectance_section(name: str, p: ptm.Ptm, fit_input: FitInput | None, tmp: Path, progress=None) -> dict:
    """Measure one input's reflectance operations and draw them; a JSON-able dict (the normals' speed is
    `time_normals`'s, taken later with nothing running beside it)."""
    nrm = ptm.normals(p, progress=progress)
    out = {"counts": nrm.counts, "light": list(SHOW_LIGHT), "gain": SHOW_GAIN, "specular": list(SHOW_SPECULAR)}
    pictures = [("relit", ptm.relight(p, SHOW_LIGHT).image),
                (f"diffuse gain {SHOW_GAIN:g}", ptm.relight_float(ptm.diffuse_gain(p, SHOW_GAIN, nrm), SHOW_LIGHT)),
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
    if p.kind == "LRGB":
        out["normals_study"] = normals_study(p, nrm)
        out["gain_study"] = gain_study(p, STUDY_GAIN)
        out["specular_study"] = specular_study(p)
    return out


def study_configs() -> list:
    """The normals datapath's precision study: quotient fraction bits x square root x division rounding."""
    from rtl_model import Rounding
    from rtl_model.stage.normals import NormalsConfig

    configs = []
    for f in (4, 6, 8, 10, 12):  # 12 is the most a u4.12 scale register leaves room for (51 + F <= 63 bits)
        for sqrt, k in (("exact", 0), ("table", 6), ("table", 8), ("table", 10)):
            if sqrt == "table" and k > 2 * f:
                continue
            for rnd in (Rounding.RND, Rounding.TRN):
                name = f"F{f} {'exact' if sqrt == 'exact' else f'table{k}'} {rnd.name}"
                configs.append(NormalsConfig(name=name, quot_frac=f, div_round=rnd, sqrt=sqrt,
                                             sqrt_table_bits=k if k else 8))
    return configs


def normals_study(p: ptm.Ptm, nrm: ptm.Normals) -> dict:
    """Each study config on ``p`` against the float64 normals: per texel wire bits, texels in fixed
    point, the largest byte difference from the float normal map (lu, lv and z), the share equal,
    the mean angular error; and the cheapest config within one byte of the float map everywhere
    (the map's own 8-bit quantisation is half a byte either way)."""
    from rtl_model import ConfigError
    from rtl_model import normals as fixed

    want = ptm.normal_map_bytes(nrm.normals).astype(np.int64)
    rows, refused = [], []
    for cfg in study_configs():
        try:
            r = fixed.run_normals(cfg, p.coeffs, p.scale, p.bias, trace=True)
        except ConfigError as e:
            refused.append({"name": cfg.name, "reason": str(e)})
            continue
        v = r.valid
        if not v.any():
            continue
        diff = np.abs(r.out.astype(np.int64) - want)[v]
        raw = np.concatenate([r.stages["quot"], r.stages["z"][:, None]], axis=1).astype(np.float64)
        raw /= np.linalg.norm(raw, axis=1, keepdims=True)
        ang = ptm.angular_error(raw, nrm.normals.reshape(-1, 3))[v.reshape(-1)]
        rom = ((1 << cfg.sqrt_table_bits) + 1) * (cfg.quot_frac + 1) if cfg.sqrt == "table" else 0
        rows.append({"name": cfg.name, "bits": fixed.NORMALS.bits(cfg), "rom_bits": rom, "valid": int(v.sum()),
                     "max_byte_diff": [int(x) for x in diff.max(axis=0)], "exact": float((diff == 0).all(axis=1).mean()),
                     "mean_angle": float(ang.mean()), "max_angle": float(ang.max())})
    within = [r for r in rows if max(r["max_byte_diff"]) <= 1]
    best = min(within, key=lambda r: (r["bits"] + r["rom_bits"], r["mean_angle"])) if within else None
    return {"rows": rows, "refused": refused, "cheapest_within_a_byte": best["name"] if best else None}


def gain_study_configs() -> list:
    """The diffuse-gain stage's precision study: gain, term and output fraction bits x the quotients' F."""
    from rtl_model import gain as fixed
    from rtl_model.stage.normals import NormalsConfig

    configs = []
    for f in (6, 8, 10, 12):
        for fg in (4, 8):
            for ft in (8, 16):
                for fo in (4, 8):
                    if ft + fg < 12:  # the precondition FT + FG >= the scale registers' 12 fraction bits
                        continue
                    configs.append(fixed.GainConfig(name=f"F{f} FG{fg} FT{ft} FO{fo}", normals=NormalsConfig(quot_frac=f),
                                                    gain_frac=fg, term_frac=ft, out_frac=fo))
    return configs


def gain_study(p: ptm.Ptm, g: float) -> dict:
    """Each study config's output words on ``p`` (diffuse gain ``g``) against the float64 diffuse gain, over
    the texels the hardware transforms (valid: an interior maximum): the largest coefficient error of the
    curvature (a0..a2), slope (a3, a4) and constant (a5) words, and the relit error before rounding,
    |L' - L'_float| RGB / 255 in grey levels over 13 lights in the unit disk; the cheapest config (per texel
    wire bits) whose relit error stays within half a grey level."""
    from rtl_model import ConfigError
    from rtl_model import gain as fixed
    from rtl_model import normals as nfixed

    from ._mip_report import mip_lights

    want = ptm.diffuse_gain(p, g).coeffs
    lights = mip_lights()
    rgb = p.rgb.astype(np.float64) / 255.0
    rows, refused = [], []
    for cfg in gain_study_configs():
        try:
            nr = nfixed.run_normals(cfg.normals, p.coeffs, p.scale, p.bias, carry=True)
            r = fixed.run_gain(cfg, p.coeffs, nr.carry["quot"], nr.valid, p.scale, p.bias, g)
        except ConfigError as e:
            refused.append({"name": cfg.name, "reason": str(e)})
            continue
        v = nr.valid
        if not v.any():
            continue
        words = r.out / 2.0 ** cfg.out_frac
        err = np.abs(words[v] - want[v]).max(axis=0)
        relit = [np.abs(ptm.evaluate_polynomial(words, *l) - ptm.evaluate_polynomial(want, *l))[v][:, None] * rgb[v]
                 for l in lights]
        relit = np.concatenate([x.ravel() for x in relit])
        rows.append({"name": cfg.name, "bits": fixed.GAIN.bits(cfg), "valid": int(v.sum()), "saturated": r.events["out"],
                     "curvature": float(err[:3].max()), "slope": float(err[3:5].max()), "constant": float(err[5]),
                     "relit_max": float(relit.max()), "relit_mean": float(relit.mean())})
    within = [r for r in rows if r["relit_max"] <= 0.5]
    best = min(within, key=lambda r: (r["bits"], r["relit_max"])) if within else None
    return {"g": g, "lights": len(lights), "rows": rows, "refused": refused,
            "cheapest_within_half_a_level": best["name"] if best else None}


#: The specular unit's precision study: two exponents, a broad and a tight highlight, under three lights.
STUDY_SPECULAR = ((20.0, (0.3, 0.2)), (64.0, (0.3, 0.2)), (20.0, (0.8, -0.3)), (64.0, (-0.5, 0.6)))


def specular_study_configs() -> list:
    from rtl_model import Format
    from rtl_model import specular as fixed
    from rtl_model.stage.normals import NormalsConfig

    configs = []
    for f in (8, 12):
        for d in (8, 12):
            for k in (6, 8, 10, 12):
                configs.append(fixed.SpecularConfig(name=f"F{f} D{d} table{k}", normals=NormalsConfig(quot_frac=f),
                                                    dot_frac=d, power="table", table_bits=k))
            for pf in (8, 12, 16):
                configs.append(fixed.SpecularConfig(name=f"F{f} D{d} squaring P{pf}", normals=NormalsConfig(quot_frac=f),
                                                    dot_frac=d, power="squaring", pow_frac=pf))
    # F = 16 needs narrower scale registers (u4.8) for the normals datapath's 63-bit dividend
    wide = NormalsConfig(quot_frac=16, scale_fmt=Format(12, 8, False))
    for k in (12, 14):
        configs.append(fixed.SpecularConfig(name=f"F16 (u4.8) D16 table{k}", normals=wide, dot_frac=16, power="table",
                                            table_bits=k, pow_frac=16))
    configs.append(fixed.SpecularConfig(name="F16 (u4.8) D16 squaring P16", normals=wide, dot_frac=16,
                                        power="squaring", pow_frac=16))
    return configs


def specular_study(p: ptm.Ptm) -> dict:
    """Each config's highlight 255 ks (N.H)^n (ks = 1) against the float64 one (the float normals), over the
    texels with an interior maximum, in grey levels: max and mean over STUDY_SPECULAR's exponents and lights;
    the cheapest config (per texel wire bits plus the table's ROM) within one grey level, and within six."""
    from rtl_model import ConfigError
    from rtl_model import normals as nfixed
    from rtl_model import specular as fixed

    normals = ptm.normals(p).normals
    rows, refused = [], []
    zero = np.zeros(p.coeffs.shape[:2] + (3,), np.uint8)
    cache = {}
    for cfg in specular_study_configs():
        try:
            key = cfg.normals
            if key not in cache:
                cache[key] = nfixed.run_normals(cfg.normals, p.coeffs, p.scale, p.bias, carry=True)
            nr = cache[key]
            errs = []
            for n, light in STUDY_SPECULAR:
                r = fixed.run_specular(cfg, nr.carry["quot"], nr.carry["z"], nr.valid, zero, light, 0.0, 1.0, n, trace=True)
                got = r.stages["spec"] / 2.0 ** (cfg.coef_frac + cfg.pow_frac)
                want = 255.0 * np.clip(normals @ fixed.half_vector(*light), 0.0, None) ** n
                errs.append(np.abs(got - want)[nr.valid])
        except ConfigError as e:
            refused.append({"name": cfg.name, "reason": str(e)})
            continue
        e = np.concatenate(errs)
        rom = ((1 << cfg.table_bits) + 1) * (cfg.pow_frac + 1) if cfg.power == "table" else 0
        rows.append({"name": cfg.name, "bits": fixed.SPECULAR.bits(cfg), "rom_bits": rom, "valid": int(nr.valid.sum()),
                     "max": float(e.max()), "mean": float(e.mean())})
    def cheapest(limit):
        within = [r for r in rows if r["max"] <= limit]
        return min(within, key=lambda r: (r["bits"] + r["rom_bits"], r["max"]))["name"] if within else None

    return {"cases": [[n, list(l)] for n, l in STUDY_SPECULAR], "rows": rows, "refused": refused,
            "cheapest_within_a_level": cheapest(1.0), "cheapest_within_six_levels": cheapest(6.0)}


def render_reflectance(inputs: list[dict]) -> list[str]:
    rows = [inp for inp in inputs if "reflectance" in inp]
    if not rows:
        return []
    L = ["## Reflectance operations (float64)", "",
         "Normals where each texel's polynomial is largest over the unit disk (the seed's stationary point where "
         "it is a maximum inside the disk, else the maximum on the rim), photometric stereo from the capture where "
         "there is one, and the seed's diffuse gain and specular enhancement, all in float64 "
         "(docs/reflectance.md). Angular errors in degrees. The precision of the fixed-point normals datapath, "
         "diffuse-gain stage and specular unit follows.", "",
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
    for inp in rows:
        st = inp["reflectance"].get("normals_study")
        if not st:
            continue
        L += [f"### {inp['name']}: the normals datapath's precision", "",
              "rtl_model.normals (docs/reflectance.md) against the float64 normals, over the texels it computes "
              "(interior maxima; rim maxima are left to software): F quotient fraction bits, the square root "
              "exact (digit recurrence, rounded) or a table of 2^k + 1 entries, the divisions rounded (RND) or "
              "floored (TRN). Bytes are the normal map's (lu, lv, z); cost is the per-texel wire bits (the "
              "table's ROM counted apart; the recurrence's own stages are not in either).", "",
              "| config | wire bits | ROM bits | texels | max byte diff (lu, lv, z) | all three equal | mean angle | "
              "max angle |",
              "|---|---:|---:|---:|---|---:|---:|---:|"]
        for row in st["rows"]:
            L.append(f"| {row['name']} | {row['bits']} | {row['rom_bits']} | {row['valid']} | "
                     f"{', '.join(str(x) for x in row['max_byte_diff'])} | {100 * row['exact']:.1f}% | "
                     f"{row['mean_angle']:.3f} | {row['max_angle']:.2f} |")
        L += ["", f"Cheapest within one byte of the float normal map everywhere: "
                  f"**{st['cheapest_within_a_byte'] or 'none'}**."
              + (f" Refused: {', '.join(x['name'] for x in st['refused'])}." if st["refused"] else ""), ""]
    for inp in rows:
        gs = inp["reflectance"].get("gain_study")
        if not gs:
            continue
        L += [f"### {inp['name']}: the diffuse-gain stage's precision (g = {gs['g']:g})", "",
              "rtl_model.gain (docs/reflectance.md) after the normals datapath, against the float64 diffuse gain, "
              "over the texels it transforms (an interior maximum; the rest are left to software): F the "
              "quotients' fraction bits, FG the gain register's, FT the tangent terms', FO the output words'. "
              "Coefficient errors are the largest over those texels; the relit error is |L' - L'_float| RGB / 255 "
              f"before rounding, in grey levels, over {gs['lights']} lights in the unit disk.", "",
              "| config | wire bits | texels | saturated words | curvature | slope | constant | relit max | "
              "relit mean |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for row in gs["rows"]:
            L.append(f"| {row['name']} | {row['bits']} | {row['valid']} | {row['saturated']} | {row['curvature']:.4f} | "
                     f"{row['slope']:.4f} | {row['constant']:.4f} | {row['relit_max']:.3f} | {row['relit_mean']:.4f} |")
        L += ["", f"Cheapest within half a grey level relit: **{gs['cheapest_within_half_a_level'] or 'none'}**.", ""]
    for inp in rows:
        ss = inp["reflectance"].get("specular_study")
        if not ss:
            continue
        cases = ", ".join(f"n {n:g} at ({l[0]:g}, {l[1]:g})" for n, l in ss["cases"])
        L += [f"### {inp['name']}: the specular unit's precision", "",
              "rtl_model.specular (docs/reflectance.md) after the normals datapath: its highlight 255 ks (N.H)^n "
              f"(ks = 1) against the float64 one on the float normals, over the texels with an interior maximum, in "
              f"grey levels, for {cases}. F the quotients' fraction bits, D the dot product's; a table of 2^k + 1 "
              "entries (ROM bits counted apart) or repeated squaring with products rounded to P bits.", "",
              "| config | wire bits | ROM bits | texels | max | mean |", "|---|---:|---:|---:|---:|---:|"]
        for row in ss["rows"]:
            L.append(f"| {row['name']} | {row['bits']} | {row['rom_bits']} | {row['valid']} | {row['max']:.3f} | "
                     f"{row['mean']:.4f} |")
        L += ["", f"Cheapest within one grey level: **{ss['cheapest_within_a_level'] or 'none'}**; within six: "
                  f"**{ss['cheapest_within_six_levels'] or 'none'}**. (A tight highlight magnifies the normal's error "
                  "n times: the normals datapath's quotients, not the power, bound it.)", ""]
    return L
