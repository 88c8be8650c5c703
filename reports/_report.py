"""The main report (`ptmsim report`, `make run`): error budget, precision sweep, error
against light direction, throughput, viewer compatibility, the seed's claims.

`build_report` measures everything into one results dict (written as results.json);
`render_report` writes index.md from that dict alone, so no figure is typed by hand.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime
import json
import platform
import time
from pathlib import Path

import numpy as np

import engines
import ptm
import rtl_model
from rtl_model import ConfigError, Overflow, Rounding

from . import _area_model, _plots
from ._bench import SEED_MPIXELS, SLOW_ROUNDS, machine_name, run_bench
from ._hardware_report import hardware_section, render_hardware
from ._fit_report import FitInput, _db, _psnr, fit_section, render_fit
from ._compression_report import compression_section, render_compression
from ._mip_report import mip_section, render_mip
from ._parametric_report import parametric_section, render_parametric
from ._shader_report import render_shader, shader_section
from ._palette_report import bump_section, palette_section, render_bump, render_palette
from ._reflectance_report import reflectance_section, render_reflectance, time_normals

__all__ = ["ReportInput", "build_report", "render_report", "sweep_configs", "dense_lights", "heat_lights"]


@dataclasses.dataclass(frozen=True, eq=False)
class ReportInput:
    """One input: an 8-bit PTM, and when it came from a capture, the fit behind it."""

    name: str
    ptm: ptm.Ptm
    fitted: ptm.FloatPtm | None = None
    fit_input: FitInput | None = None


def dense_lights(quick: bool) -> list[tuple[float, float]]:
    """A grid inside the unit disk (the hemisphere) and a ring at |l| = 1.5 (extrapolation)."""
    k = 7 if quick else 13
    grid = [(float(u), float(v)) for u in np.linspace(-1, 1, k) for v in np.linspace(-1, 1, k) if u * u + v * v <= 1]
    ring = [(1.5 * float(np.cos(t)), 1.5 * float(np.sin(t))) for t in np.linspace(0, 2 * np.pi, 8 if quick else 16,
                                                                               endpoint=False)]
    return grid + ring


def square_points(k: int = 13) -> list[tuple[float, float]]:
    """A k x k grid over the parameter square [-1, 1]^2 (a parametric PTM's domain) and 16 points on its
    border scaled by 1.5 (extrapolation past it)."""
    grid = [(float(u), float(v)) for u in np.linspace(-1, 1, k) for v in np.linspace(-1, 1, k)]
    t = np.linspace(-1.5, 1.5, 5)[:-1]
    border = ([(float(x), -1.5) for x in t] + [(1.5, float(x)) for x in t] + [(float(-x), 1.5) for x in t]
              + [(-1.5, float(-x)) for x in t])
    return grid + border


def heat_lights(quick: bool) -> tuple[np.ndarray, list[tuple[float, float]]]:
    """A square grid over lu, lv in [-2, 2] (beyond the unit disk on purpose)."""
    axis = np.linspace(-2, 2, 17 if quick else 33)
    return axis, [(float(u), float(v)) for v in axis for u in axis]


def sweep_configs(quick: bool) -> list[rtl_model.DatapathConfig]:
    """The precision sweep: each wire of vlsi varied alone, a grid of the three that matter
    most, the texel datapath's term and coefficient widths, and the MMX presets."""
    base = rtl_model.preset("vlsi")
    configs = []

    def add(name, **changes):
        try:
            configs.append(base.replace(name=name, **changes))
        except ConfigError:
            pass

    for wb in (8, 10, 12, 14, 16, 20):
        add(f"weights {wb} bits", weight_bits=wb)
    add("weights fixed shift 11", weight_shift=11)
    for drop in (4, 8):
        add(f"products drop {drop}", product_bits=24 - drop)
    for acc in (20, 22):
        add(f"acc {acc} bits SAT", product_bits=min(acc, 24), acc_bits=acc)
    add("acc 22 bits WRAP", product_bits=22, acc_bits=22, acc_overflow=Overflow.WRAP)
    for li in (8, 10):
        add(f"lum u{li}.4" + (" (clamp 255)" if li == 8 else ""), lum_int_bits=li)
    for lf in (0, 2, 6):
        add(f"lum u9.{lf}", lum_frac_bits=lf)
    for r in (Rounding.TRN, Rounding.TRN_ZERO, Rounding.RND_CONV):
        add(f"lum round {r.name}", lum_round=r)
    add("colour >>8 RND", color_norm="shift8")
    add("colour >>8 TRN", color_norm="shift8", color_round=Rounding.TRN)
    add("colour /255 TRN", color_round=Rounding.TRN)
    grid_w = (10, 12, 14) if quick else (9, 10, 11, 12, 13, 14)
    for wb in grid_w:
        for lf in (0, 1, 2, 4):
            for norm in ("div255", "shift8"):
                add(f"grid w{wb} u9.{lf} {norm}", weight_bits=wb, lum_frac_bits=lf, color_norm=norm)
    configs.append(base)
    texel = rtl_model.preset("vlsi-texel")
    for tf in ((8, 12) if quick else (6, 8, 10, 12)):
        for cf in ((2, 6) if quick else (0, 2, 4, 6)):
            try:
                configs.append(texel.replace(name=f"texel terms s4.{tf} coef s13.{cf}",
                                             term_fmt=rtl_model.Format.s(4, tf), coef_fmt=rtl_model.Format.s(13, cf)))
            except ConfigError:
                pass
    configs += [rtl_model.preset("mmx"), rtl_model.preset("mmx-wide"), rtl_model.preset("mmx16")]
    unique, seen = [], set()
    for c in configs:  # the grid repeats some one-at-a-time configs: keep the first name
        if c.config_hash() not in seen:
            seen.add(c.config_hash())
            unique.append(c)
    return unique


def _summary(stats: list[rtl_model.ErrorStats]) -> dict:
    total = stats[0]
    for st in stats[1:]:
        total = total + st
    mse = total.sum_sq / total.count
    return {"max_abs": total.max_abs, "mean": total.mean, "rms": float(np.sqrt(mse)), "exact": total.exact_fraction,
            "psnr_db": _psnr(mse), "hist": list(total.hist), "count": total.count}


def _image_stats(pairs) -> dict:
    return _summary([rtl_model.error_stats(a, b) for a, b in pairs])


def _environment(configs) -> dict:
    import numpy

    env = {"tool": "ptmsim 0.1.0", "machine": machine_name(), "python": platform.python_version(),
           "numpy": numpy.__version__, "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")}
    try:
        import pyopencl as cl

        import kernels

        dev = kernels.get_context().devices[0]
        env.update(pyopencl=cl.VERSION_TEXT, opencl_platform=dev.platform.version, opencl_device=dev.name)
    except Exception as e:  # no OpenCL: the report says so and falls back
        env.update(pyopencl=None, opencl_platform=f"unavailable ({type(e).__name__})")
    env["config_hashes"] = {c.name: c.config_hash() for c in configs}
    return env


def _budget(inp: ReportInput, engine: engines.Study, lights, progress) -> dict:
    p = inp.ptm
    out = {}
    if inp.fitted is not None:
        out["coefficient quantisation (8-bit vs float PTM)"] = _image_stats(
            (ptm.relight(p, l).image, ptm.relight_float(inp.fitted, l)) for l in lights)
    for name in rtl_model.PRESETS:
        cfg = rtl_model.preset(name)
        usable = [l for l in lights if not (cfg.texel_light and max(map(abs, l)) >= 2)]
        out[f"datapath {name} (vs canonical, same 8-bit PTM)"] = _summary(engine.stats(cfg, usable))
    if engine.session is not None:
        out["float32 kernel (vs canonical)"] = _image_stats(
            (engine.session.evaluate_float(l), ptm.relight(p, l).image) for l in lights)
    # Viewers are compared where they evaluate the same light: RTIViewer clamps a light outside
    # the unit disk onto its edge, so outside it the row would measure the clamp, not the arithmetic.
    in_disk = [l for l in lights if l[0] * l[0] + l[1] * l[1] <= 1.0]
    for profile in ("rtiviewer", "jpview"):
        out[f"viewer {profile} (vs canonical, lights in the unit disk)"] = _image_stats(
            (ptm.relight(p, l, profile).image, ptm.relight(p, l).image) for l in in_disk)
    return out


def _mmx_pair(p: ptm.Ptm, lights) -> dict:
    """mmx against mmx-wide over every texel and light, and on the texel-lights whose reference
    L exceeds 255.5 (where mmx's PACKUSWB clamp decides), in output LSBs (numpy model, fast path)."""
    cfg = {name: rtl_model.preset(name) for name in ("mmx", "mmx-wide")}
    out = {name: {"all": [], "above": []} for name in cfg}
    above = total = 0
    for light in lights:
        ref = ptm.relight(p, light)
        hi = ref.luminance > 255.5 if ref.luminance.ndim == 2 else (ref.luminance > 255.5).any(axis=-1)
        above += int(hi.sum())
        total += hi.size
        for name, c in cfg.items():
            err = np.abs(rtl_model.evaluate(p, light, c).astype(np.int64) - ref.image).max(axis=-1)
            out[name]["all"].append(err.ravel())
            out[name]["above"].append(err[hi])
    result = {"lights": len(lights), "texel_lights": total, "above_255": above}
    for name, parts in out.items():
        result[name] = {}
        for part, chunks in parts.items():
            e = np.concatenate(chunks)
            result[name][part] = ({"max_abs": int(e.max()), "mean_abs": float(e.mean()),
                                   "exact": float(np.mean(e == 0))} if e.size else None)
    return result


def _sweep(inputs, studies, configs, lights, progress) -> list[dict]:
    """Per config and input, error statistics over the hemisphere (|l| <= 1) and over all lights
    (with the extrapolated ring); per config, the worst input."""
    rows = []
    for k, cfg in enumerate(configs):
        if progress:  # a callback (stage, done, total): only the command line draws bars
            progress("precision sweep", k, len(configs))
        row = {"name": cfg.name, "arch": cfg.arch, "bits": rtl_model.datapath_bits(cfg), "hash": cfg.config_hash(),
               "inputs": {}}
        usable = [l for l in lights if not (cfg.texel_light and max(map(abs, l)) >= 2)]
        hemi = [i for i, l in enumerate(usable) if l[0] ** 2 + l[1] ** 2 <= 1 + 1e-12]
        for inp, eng in zip(inputs, studies):
            try:
                stats = eng.stats(cfg, usable)
            except ConfigError as e:
                row["inputs"][inp.name] = {"refused": str(e)}
                continue
            row["inputs"][inp.name] = {"all": _summary(stats), "hemisphere": _summary([stats[i] for i in hemi])}
        ok = [v for v in row["inputs"].values() if "refused" not in v]
        for part in ("hemisphere", "all"):
            row[part] = ({"max_abs": max(v[part]["max_abs"] for v in ok), "rms": max(v[part]["rms"] for v in ok),
                          "mean": max(abs(v[part]["mean"]) for v in ok)} if ok else None)
        rows.append(row)
    return rows


def _meets_bar(row: dict, part: str) -> bool:
    """Max error <= 1 LSB and RMS (>= mean |error|) <= 0.5 LSB on every input."""
    return row[part] is not None and row[part]["max_abs"] <= 1 and row[part]["rms"] <= 0.5


def _cheapest(rows, part: str, by: str = "bits") -> dict | None:
    """The cheapest config (fewest bits, or smallest synthesised area: never an estimate) meeting the bar."""
    good = [r for r in rows if _meets_bar(r, part)
            and (by == "bits" or (r.get("area") and not r["area"].get("estimated")))]
    cost = (lambda r: r["bits"]) if by == "bits" else (lambda r: r["area"]["gate_equivalents"])
    return min(good, key=lambda r: (cost(r), r[part]["max_abs"], r[part]["rms"])) if good else None


def _synthesised_rtl(cfg):
    """The design synthesised for a swept config: a preset's own RTL when the config equals a preset (its
    name is only in a comment, but the cache keys the text: one synthesis for both, 16 s of Yosys less on a
    first report)."""
    import hdl

    presets = {c.config_hash(): c for c in map(rtl_model.preset, rtl_model.PRESETS)}
    return hdl.generate(presets.get(cfg.config_hash(), cfg))


@contextlib.contextmanager
def _background_synthesis(configs, area: bool):
    """`hdl.BackgroundSynthesis` of the presets (both flows) and `_area_model.calibration`'s configs while
    the block runs (None without ``area``), finished however the block ends."""
    if not area:
        yield None
        return
    import hdl

    presets = [hdl.generate(rtl_model.preset(n)) for n in rtl_model.PRESETS]
    jobs = ([(d, "generic") for d in presets] + [(d, "ice40") for d in presets]
            + [(_synthesised_rtl(configs[i]), "generic") for i in _area_model.calibration(configs)])
    distinct = list({(d.sv, flow): (d, flow) for d, flow in jobs}.values())  # a calibration config may be a preset
    background = hdl.BackgroundSynthesis(distinct)
    try:
        yield background
    finally:
        background.finish()


def _areas(configs, rows, progress) -> dict | None:
    """Area of every swept config into its row: synthesised (Yosys, cached by the RTL's hash) where the
    Pareto front or the cheapest-by-area could need it, estimated by a calibrated model elsewhere
    (`reports._area_model`; an estimated row says so)."""
    import itertools
    import threading

    import hdl

    done, lock = itertools.count(1), threading.Lock()

    def one_done():
        if progress:
            with lock:
                progress("synthesis", next(done), None)

    t0 = time.perf_counter()
    preset_hashes = {rtl_model.preset(n).config_hash() for n in rtl_model.PRESETS}
    must = {i for i, (c, r) in enumerate(zip(configs, rows))
            if c.config_hash() in preset_hashes or _meets_bar(r, "hemisphere") or _meets_bar(r, "all")}
    errors = [r["hemisphere"]["max_abs"] if r["hemisphere"] else None for r in rows]
    synthesised = {}

    def synthesise(indices):
        out = hdl.synthesise_many([_synthesised_rtl(configs[i]) for i in indices], progress=one_done)
        synthesised.update(zip(indices, out))
        return [r["gate_equivalents"] for r in out]

    plan = _area_model.plan_areas(configs, errors, must, synthesise)
    for i, row in enumerate(rows):
        r = synthesised.get(i)
        if r is None:
            row["area"] = {"gate_equivalents": plan.areas[i], "estimated": True,
                           "margin": plan.margin[configs[i].arch]}
            continue
        row["area"] = {"gate_equivalents": r["gate_equivalents"], "transistors": r["transistors"],
                       "cells": r["cells"], "flip_flops": r["flip_flops"], "cells_by_type": r["cells_by_type"],
                       "stages": {k: v["transistors"] for k, v in r["stages"].items()},
                       "registers": r["registers"]["transistors"]}
    results = list(synthesised.values())
    # The presets on the FPGA flow too (iCE40: LUT4s, carries, flip-flops, DSPs), both flows on every core.
    designs = [hdl.generate(rtl_model.preset(name)) for name in rtl_model.PRESETS]
    generic = hdl.synthesise_many(designs)
    ice40 = hdl.synthesise_many(designs, "ice40")
    presets = {}
    for name, design, g, f in zip(rtl_model.PRESETS, designs, generic, ice40):
        presets[name] = {"gate_equivalents": g["gate_equivalents"], "flip_flops": g["flip_flops"],
                         "cells": g["cells"], "latency": design.latency,
                         "ice40": {k: f[k] for k in ("luts", "carries", "flip_flops", "dsps")},
                         "ice40_flow": f["script"].replace(f["top"], "TOP")}
    return {"tool": results[0]["yosys"], "flow": results[0]["script"].replace(results[0]["top"], "TOP"),
            "unit": "gate equivalents = transistors (stat -tech cmos) / 4", "configs": len(results),
            "estimated": len(plan.estimated), "model": _area_model.MODEL_TEXT,
            "loo": {a: round(v, 4) for a, v in plan.loo.items()},
            "margin": {a: round(v, 4) for a, v in plan.margin.items()},
            "seconds": time.perf_counter() - t0, "presets": presets}


def _claims(results: dict) -> list[dict]:
    claims = []
    for inp in results["inputs"]:
        b = inp["budget"]
        q = b.get("coefficient quantisation (8-bit vs float PTM)")
        fit = inp.get("fit")
        if q and fit:
            claims.append({"claim": "8-bit coefficients suffice", "input": inp["name"],
                           "quantisation_rms": q["rms"], "quantisation_max": q["max_abs"],
                           "fit_rmse": fit["fit"]["overall"]["rmse"],
                           "verdict": "supported" if q["rms"] < 0.25 * fit["fit"]["overall"]["rmse"] else "qualified"})
        if fit and "rmse_in_cast_shadow" in fit["fit"]["per_light"][0]:
            rows = [r for r in fit["fit"]["per_light"] if r["rmse_in_cast_shadow"] is not None
                    and r["shadow_fraction"] > 0.02]
            if rows:
                ratio = float(np.mean([r["rmse_in_cast_shadow"] / r["rmse_lit"] for r in rows]))
                claims.append({"claim": "hard shadows soften", "input": inp["name"], "shadow_to_lit_rmse": ratio,
                               "lights": len(rows), "verdict": "supported" if ratio > 1.5 else "qualified"})
        if "detail" in inp:
            d = inp["detail"]
            claims.append({"claim": "smoothing is in light space; high spatial frequencies are kept",
                           "input": inp["name"], "highpass_correlation": d["highpass_correlation"],
                           "lowpass_correlation": d["lowpass_correlation"],
                           "verdict": "supported" if d["highpass_correlation"] > 0.8 else "qualified"})
    return claims


def _detail(fi: FitInput, p: ptm.Ptm) -> dict:
    """How well the PTM keeps spatial detail: correlation of the high-pass (image minus a 5x5
    box blur) of each photograph with that of the relit PTM, against the same for the low-pass."""
    hp, lp = [], []
    for i, d in enumerate(fi.capture.lights.directions):
        photo = fi.capture.images[i].astype(np.float64).mean(axis=2)
        relit = ptm.relight(p, (d[0], d[1])).image.astype(np.float64).mean(axis=2)
        for out, keep_high in ((hp, True), (lp, False)):
            a, b = _box(photo), _box(relit)
            x, y = (photo - a, relit - b) if keep_high else (a, b)
            out.append(float(np.corrcoef(x.ravel(), y.ravel())[0, 1]))
    return {"highpass_correlation": float(np.mean(hp)), "lowpass_correlation": float(np.mean(lp))}


def _box(img: np.ndarray, r: int = 2) -> np.ndarray:
    pad = np.pad(img, r, mode="edge")
    c = np.cumsum(np.cumsum(pad, axis=0), axis=1)
    c = np.pad(c, ((1, 0), (1, 0)))
    k = 2 * r + 1
    return (c[k:, k:] - c[:-k, k:] - c[k:, :-k] + c[:-k, :-k]) / (k * k)


def build_report(inputs: list[ReportInput], out: str | Path, quick: bool = False, progress=None,
                 bench_sizes: list[int] | None = None, area: bool | None = None, force: bool = False,
                 timing_part: str | None = None) -> dict:
    """Measure everything, write results.json, index.md and the plots into ``out`` (atomically).

    ``area``: synthesise every swept config with Yosys (default: when Yosys is installed and not
    ``quick``; results are cached, so only a config's first report pays for it). ``timing_part``: also
    place and route every evaluation preset on that FPGA part (`hdl.PARTS`) for the hardware-throughput
    section (minutes the first time; cached)."""
    configs = sweep_configs(quick)
    lights = dense_lights(quick)
    axis, grid = heat_lights(quick)
    results = {"environment": _environment(configs + [rtl_model.preset(n) for n in rtl_model.PRESETS]),
               "quick": quick, "lights": {"dense": len(lights), "heat_axis": axis.tolist()}, "inputs": []}
    seconds = results["seconds"] = {}  # each section's wall time, so the next slow one is visible

    @contextlib.contextmanager
    def timed(section: str):
        t0 = time.perf_counter()
        try:
            yield
        finally:
            seconds[section] = seconds.get(section, 0.0) + time.perf_counter() - t0

    if area is None:
        import hdl

        area = not quick and hdl.yosys_available()
    # What synthesis needs no sweep result for (the presets on both flows, the area model's calibration
    # spread) starts now at low priority on the core the single-threaded sections leave idle.
    with ptm.atomic_directory(out, "report", force) as tmp, _background_synthesis(configs, area) as background:
        with timed("study engines"):
            studies = [engines.Study(inp.ptm) for inp in inputs]
        results["study_engine"] = studies[0].name
        for inp, eng in zip(inputs, studies):
            entry = {"name": inp.name, "kind": inp.ptm.kind, "width": inp.ptm.width, "height": inp.ptm.height,
                     "scale": inp.ptm.scale.tolist(), "bias": inp.ptm.bias.tolist()}
            if inp.fit_input is not None:
                with timed("fit"):
                    entry["fit"] = fit_section(inp.fit_input, tmp, progress=progress, p=inp.ptm)
                    entry["detail"] = _detail(inp.fit_input, inp.ptm)
            with timed("reflectance"):
                entry["reflectance"] = reflectance_section(inp.name, inp.ptm, inp.fit_input, tmp, progress)
            with timed("mip"):
                entry["mip"] = mip_section(inp.name, inp.ptm, tmp=tmp)
            with timed("compression"):
                entry["compression"] = compression_section(inp.name, inp.ptm, tmp)
            with timed("palette"):
                entry["palette"] = palette_section(inp.name, inp.ptm, tmp)
            with timed("bump"):
                surface = inp.fit_input.surface if inp.fit_input is not None else None
                entry["bump"] = (bump_section(inp.name, surface.normals, "ground truth", tmp) if surface is not None
                                 else bump_section(inp.name, ptm.normals(inp.ptm).normals, "the PTM's", tmp))
            with timed("error budget"):
                entry["budget"] = _budget(inp, eng, lights, progress)
                if inp.ptm.kind == "LRGB":
                    entry["mmx_pair"] = _mmx_pair(inp.ptm, lights)
            with timed("heat maps"):
                heat = {}
                for name in rtl_model.PRESETS:
                    cfg = rtl_model.preset(name)
                    usable = [l for l in grid if not (cfg.texel_light and max(map(abs, l)) >= 2)]
                    st = {l: s for l, s in zip(usable, eng.stats(cfg, usable))}
                    heat[name] = {"max_abs": [st[l].max_abs if l in st else None for l in grid],
                                  "rms": [float(np.sqrt(st[l].sum_sq / st[l].count)) if l in st else None
                                          for l in grid]}
                entry["heat"] = heat
                entry["heat_plot"] = _plots.heat_maps(heat, axis, tmp / f"heat_{inp.name}.png", inp.name)
            results["inputs"].append(entry)
        with timed("parametric"):
            results["parametric"] = parametric_section(tmp, quick)
        with timed("precision sweep"):
            results["sweep"] = _sweep(inputs, studies, configs, lights, progress)
        with timed("float wires"):
            # the quick report's lights (29 in the disk, 8 on the ring): the shader kernel emulates each
            # format in doubles at ~2.6 Mtexel/s, and the full light set would add a minute to make run
            results["float_wires"] = shader_section(inputs, dense_lights(True), "opencl" if studies[0].session is not None
                                                    else "model", progress, quick)
        with timed("synthesis"):
            if background is not None:
                done_before = background.finish()
            results["synthesis"] = _areas(configs, results["sweep"], progress) if area else None
            if background is not None:
                results["synthesis"]["background"] = {"done": done_before, "queued": background.queued}
        results["cheapest"] = {}
        for by in ("bits", "area") if area else ("bits",):
            for part in ("hemisphere", "all"):
                best = _cheapest(results["sweep"], part, by)
                if best:
                    cfg = next(c for c in configs if c.name == best["name"])
                    best = {"name": best["name"], "bits": best["bits"], "max_abs": best[part]["max_abs"],
                            "rms": best[part]["rms"], "config": cfg.as_dict(), "area": best.get("area"),
                            "wires": [w.as_dict() for w in rtl_model.wire_table(cfg)]}
                results["cheapest"][part if by == "bits" else f"{part} by area"] = best
        results["pareto_plot"] = _plots.pareto(results["sweep"] + results["float_wires"]["rows"], tmp / "pareto.png")
        sizes = bench_sizes or ([256, 1024] if quick else [256, 1024, 4096])
        figures = iter(range(1, 1 << 30))
        with timed("throughput"):
            for inp, entry in zip(inputs, results["inputs"]):  # after the background synthesis: nothing beside it
                entry["reflectance"].update(time_normals(inp.ptm))
            # at 4096^2 a numpy engine's frame (1-6 s) is timed once, not in three rounds after a warm-up
            # (~60 s of the report in all); the kernels get every round (ptmsim bench times all alike)
            bench = run_bench(sizes, 0.05 if quick else 0.3, opencl=studies[0].session is not None,
                              one_frame_above=None if quick else 0.5,
                              progress=(lambda fig: progress("throughput", next(figures), None)) if progress else None,
                              storage=not quick, slow_rounds=1 if quick else SLOW_ROUNDS)
            results["throughput"] = {"machine": bench["machine"], "device": bench.get("device"),
                                     "target_cpu": bench.get("target_cpu"), "seed_mpixels_per_s": SEED_MPIXELS,
                                     "figures": [f.as_dict() for f in bench["figures"]],
                                     "upload_seconds": {str(k): v for k, v in bench["upload_seconds"].items()},
                                     "lights_per_pass": _lights_per_pass(studies[0], quick)}
            results["throughput_plots"] = _plots.throughput(results["throughput"], tmp)
        if timing_part is not None:
            with timed("hardware timing"):
                results["hardware"] = hardware_section(timing_part, tmp, results["throughput"], progress=progress)
        results["claims"] = _claims(results)
        (tmp / "results.json").write_text(json.dumps(results, indent=1, allow_nan=False) + "\n")
        (tmp / "index.md").write_text(render_report(results))
    return results


def area_text(row: dict) -> str:
    """A sweep row's area cell: synthesised gate equivalents, ``~`` before an estimate, ``-`` for none."""
    a = row.get("area")
    if not a:
        return "-"
    return f"{'~' if a.get('estimated') else ''}{a['gate_equivalents']:.0f}"


def _lights_per_pass(engine: engines.Study, quick: bool) -> list[dict]:
    """Study-kernel throughput against lights per pass (texel-lights per second)."""
    if engine.session is None:
        return []
    cfg = rtl_model.preset("vlsi")
    rows = []
    for k in (1, 4, 16) if quick else (1, 4, 16, 64):
        lights = [(0.5 * float(np.cos(t)), 0.5 * float(np.sin(t))) for t in np.linspace(0, 6, k)]
        engine.stats(cfg, lights)
        t0, n = time.perf_counter(), 0
        while time.perf_counter() - t0 < (0.05 if quick else 0.3):
            engine.stats(cfg, lights)
            n += 1
        dt = (time.perf_counter() - t0) / n
        rows.append({"lights": k, "seconds": dt,
                     "mtexel_lights_per_s": engine.p.width * engine.p.height * k / dt / 1e6})
    return rows


# ---------------------------------------------------------------------------
# Markdown, from results alone
# ---------------------------------------------------------------------------
def _row(cells) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def _f(x, spec=".3f") -> str:
    return "-" if x is None else format(x, spec)


def _hist(hist: list[int]) -> str:
    """Fractions of errors below -2, at -2..+2 and above +2 LSB, from the full histogram."""
    h = np.asarray(hist, dtype=np.float64)
    mid = rtl_model.HIST_HALF + 1  # the bin of error 0
    parts = [h[:mid - 2].sum(), *h[mid - 2:mid + 3], h[mid + 3:].sum()]
    total = h.sum()
    return " / ".join(f"{100 * p / total:.2f}%" for p in parts)


def render_report(r: dict) -> str:
    env = r["environment"]
    L = ["# ptmsim report", "",
         f"{env['tool']}, {env['date']}. Machine: {env['machine']}. Python {env['python']}, numpy {env['numpy']}, "
         f"pyopencl {env.get('pyopencl') or 'none'}, OpenCL {env.get('opencl_platform')} "
         f"({env.get('opencl_device', 'no device')}). Sweeps and heat maps ran on the {r['study_engine']}."
         + (" Quick mode: smaller light sets and sweep." if r["quick"] else ""), "",
         "Every figure below is read from `results.json` beside this file. Errors are output minus reference in "
         "8-bit output LSBs, over every channel of every texel.", "",
         "Config hashes: " + ", ".join(f"{n} `{h}`" for n, h in env["config_hashes"].items()
                                       if n in rtl_model.PRESETS) + " (every swept config's in results.json).", ""]
    L += ["## Error budget", ""]
    for inp in r["inputs"]:
        L += [f"### {inp['name']} ({inp['kind']} {inp['width']}x{inp['height']})", ""]
        if "fit" in inp:
            o = inp["fit"]["fit"]["overall"]
            L += [f"Fit (PTM against the capture's photographs, {inp['fit']['lights']} lights): RMSE "
                  f"{o['rmse']:.2f} grey levels, PSNR {_db(o['psnr_db'])} dB; per light below.", ""]
        L += [_row(["source", "max", "mean", "RMS", "exact", "PSNR (dB)", "histogram: <-2, -2, -1, 0, +1, +2, >+2"]),
              _row(["---"] + ["---:"] * 5 + ["---"])]
        for name, s in inp["budget"].items():
            L.append(_row([name, s["max_abs"], _f(s["mean"], "+.3f"), _f(s["rms"]), f"{100 * s['exact']:.2f}%",
                           _db(s["psnr_db"]), _hist(s["hist"])]))
        L += ["", f"Over {r['lights']['dense']} lights: a grid in the unit disk and a ring at |l| = 1.5. mmx and "
              "mmx16 clamp L at 255 before the colour multiply, which is most of their error under raking and "
              "extrapolated lights; mmx-wide keeps L to 32767 with the same instruction count.", ""]
    pairs = [inp for inp in r["inputs"] if "mmx_pair" in inp]
    if pairs:
        L += ["## mmx against mmx-wide", "",
              "The seed's MMX datapath clamps L to a byte before PMULLW; mmx-wide (docs/datapath.md) keeps it in a "
              "16-bit lane with PMAXSW, PMULHUW by R x 257 and PAVGW, Pentium III instructions, and rounds its /255. "
              "Absolute error in output LSBs against the canonical reference, every texel and light, and on the "
              "texel-lights whose reference L exceeds 255.5:", "",
              _row(["input", "datapath", "max", "mean", "exact", "L > 255.5: share", "max", "mean"]),
              _row(["---", "---"] + ["---:"] * 6)]
        for inp in pairs:
            m = inp["mmx_pair"]
            share = f"{100 * m['above_255'] / m['texel_lights']:.2f}%"
            for name in ("mmx", "mmx-wide"):
                a, h = m[name]["all"], m[name]["above"]
                L.append(_row([inp["name"], name, a["max_abs"], _f(a["mean_abs"]), f"{100 * a['exact']:.2f}%", share,
                               h["max_abs"] if h else "-", _f(h and h["mean_abs"])]))
        L.append("")
    L += ["## Precision sweep", "",
          "vlsi with one wire changed at a time, a grid over weight width, luminance fraction and colour "
          "normalisation, vlsi-texel term and coefficient widths, and the MMX presets; worst input per column. "
          "Bits: total width of the per-texel wires.", "", f"![Pareto]({r['pareto_plot']})", "",
          _row(["config", "arch", "bits", "area (GE)", "max (|l| <= 1)", "RMS (|l| <= 1)", "max (with |l| = 1.5)",
                "RMS (with |l| = 1.5)"]), _row(["---", "---"] + ["---:"] * 6)]
    for row in sorted(r["sweep"], key=lambda x: (x["bits"], x["name"])):
        h, a = row["hemisphere"], row["all"]
        ge = area_text(row)
        L.append(_row([row["name"], row["arch"], row["bits"], ge, h["max_abs"] if h else "-", _f(h and h["rms"]),
                       a["max_abs"] if a else "-", _f(a and a["rms"])]))
    L += [""]
    syn = r.get("synthesis")
    if syn:
        if syn.get("estimated"):
            margins = ", ".join(f"{a} {100 * syn['loo'][a]:.1f}% (margin {100 * m:.0f}%)" for a, m in syn["margin"].items())
            L += [f"{syn['configs']} configs synthesised, {syn['estimated']} estimated (`~` in the table, faded in "
                  f"the plot): {syn['model']}. Worst leave-one-out error of the estimate: {margins}. Synthesised: "
                  "the presets, every config meeting the accuracy bar, a calibration spread, and every config whose "
                  "estimate less its margin could put it on the Pareto front; so the front and the cheapest by area "
                  "are synthesised figures while each estimate stays within its margin.", ""]
        L += [f"Area: {syn['tool']}, `{syn['flow']}` on the generated RTL of each config ({syn['unit']}); "
              "every stage's logic and the pipeline, delay and frame registers (docs/hdl.md). The presets, and "
              f"on an FPGA (`{next(iter(syn['presets'].values()))['ice40_flow']}`):", "",
              _row(["preset", "latency (cycles)", "GE", "flip-flops", "iCE40 LUT4", "carries", "flip-flops", "SB_MAC16"]),
              _row(["---"] + ["---:"] * 7)]
        for name, pr in syn["presets"].items():
            f = pr["ice40"]
            L.append(_row([name, pr["latency"], f"{pr['gate_equivalents']:.0f}", pr["flip_flops"], f["luts"],
                           f["carries"], f["flip_flops"], f["dsps"]]))
        L.append("")
    for part, where in (("hemisphere", "inside the unit disk"), ("all", "including the extrapolated ring")):
        c = r["cheapest"].get(part)
        if not c:
            L += [f"No swept config reaches max <= 1 LSB and RMS <= 0.5 LSB {where} on every input "
                  "(extrapolated light drives L past the top of the luminance wire, and the clamp decides).", ""]
            continue
        L += [f"Cheapest config with max error <= 1 LSB and RMS <= 0.5 LSB (so mean |error| <= 0.5) {where}, on "
              f"every input: **{c['name']}** ({c['bits']} bits; max {c['max_abs']}, RMS {c['rms']:.3f}). Its wires:",
              "", _row(["stage", "when", "bits", "signed", "format", "rounding", "overflow"]), _row(["---"] * 7)]
        for w in c["wires"]:
            L.append(_row([w["stage"], w["when"], w["bits"], "yes" if w["signed"] else "no",
                           w["text"] + (f" x{w['lanes']}" if w["lanes"] > 1 else ""), w["rounding"], w["overflow"]]))
        L.append("")
    for part, where in (("hemisphere", "inside the unit disk"), ("all", "including the extrapolated ring")):
        c = r["cheapest"].get(f"{part} by area")
        if not c or not c.get("area"):
            continue
        a = c["area"]
        L += [f"Cheapest by synthesised area with the same accuracy {where}: **{c['name']}** "
              f"({a['gate_equivalents']:.0f} GE, {c['bits']} bits; max {c['max_abs']}, RMS {c['rms']:.3f}). Per stage:",
              "", _row(["stage", "transistors", "GE", "share"]), _row(["---", "---:", "---:", "---:"])]
        for name, t in list(a["stages"].items()) + [("(registers)", a["registers"])]:
            L.append(_row([name, t, f"{t / 4:.0f}", f"{100 * t / a['transistors']:.1f}%"]))
        L.append("")
    L += ["", "## Error against light direction", ""]
    for inp in r["inputs"]:
        L += [f"{inp['name']}: worst |error| per light over lu, lv in [-2, 2] (the unit circle drawn):", "",
              f"![heat]({inp['heat_plot']})", ""]
    t = r["throughput"]
    hardware = render_hardware(r["hardware"]) if r.get("hardware") else []  # placed after the throughput table
    device = (f", the kernels on {t['device']}" + (f" (compiling for {t['target_cpu']})" if t.get("target_cpu") else "")
              if t.get("device") else "")
    L += ["## Throughput", "", f"Measured in this run on {t['machine']}{device}; the seed's MMX code did "
          f"{t['seed_mpixels_per_s']} Mpixel/s on a 1 GHz CPU.", "",
          f"![roofline]({r['throughput_plots']['roofline']}) ![scaling]({r['throughput_plots']['scaling']})", "",
          "Of roofline: the median over the interleaved rounds of probe time / engine time, and the lowest and "
          "highest round (how far this run's rounds disagree); loop: the widest registers of the work-item loop "
          "PoCL compiled (zmm 512-bit, ymm, xmm, gpr not vectorised). *(1 frame)*: a host (numpy) engine whose "
          "frame takes over half a second at this size, timed on one frame (`ptmsim bench` times it in rounds)."
          , "",
          _row(["engine", "size", "Mpixel/s", "GB/s", "of roofline", "rounds", "loop", "x seed"]),
          _row(["---"] + ["---:"] * 5 + ["---", "---:"])]
    for f in t["figures"]:
        roof = "-" if f["roofline_fraction"] is None else f"{100 * f['roofline_fraction']:.1f}%"
        rf = f.get("round_fractions") or []
        spread = f"{100 * min(rf):.0f}-{100 * max(rf):.0f}%" if rf else "-"
        L.append(_row([f["engine"] + (" *(1 frame)*" if f.get("single_frame") else ""), f"{f['size']}^2",
                       f"{f['mpixels_per_s']:.1f}", f"{f['gb_per_s']:.2f}", roof, spread,
                       f.get("loop") or "-", f"{f['mpixels_per_s'] / t['seed_mpixels_per_s']:.1f}"]))
    if t["lights_per_pass"]:
        L += ["", "Study on the device (vlsi: eval_ptm and the statistics kernel per light, host frame constants included), lights per call:", "", _row(["lights", "Mtexel-lights/s"]),
              _row(["---:", "---:"])]
        L += [_row([x["lights"], f"{x['mtexel_lights_per_s']:.1f}"]) for x in t["lights_per_pass"]]
    if hardware:
        L += [""] + hardware[:-1]  # the section ends on a blank line, as the next one starts with one
    L += ["", "## Viewer compatibility", "", "How far the viewers' arithmetic sits from the canonical reference "
          "over the study lights inside the unit disk (rows `viewer ...` of each error budget; RTIViewer "
          "clamps any other light onto the disk's edge):", "", _row(["input", "profile", "max", "mean", "exact"]),
          _row(["---", "---", "---:", "---:", "---:"])]
    for inp in r["inputs"]:
        for name, s in inp["budget"].items():
            if name.startswith("viewer"):
                L.append(_row([inp["name"], name.split()[1], s["max_abs"], _f(s["mean"], "+.3f"),
                               f"{100 * s['exact']:.2f}%"]))
    L += ["", "## The seed's claims, measured", ""]
    for c in r["claims"]:
        if c["claim"] == "8-bit coefficients suffice":
            why = (f"quantising to 8 bits moves the output by RMS {c['quantisation_rms']:.3f} LSB (max "
                   f"{c['quantisation_max']}), against a fit error of RMSE {c['fit_rmse']:.2f}")
        elif c["claim"] == "hard shadows soften":
            why = (f"inside cast shadows the fit errs {c['shadow_to_lit_rmse']:.2f}x its error on lit texels "
                   f"(mean over {c['lights']} lights with shadow)")
        else:
            why = (f"the high-pass of the relit PTM correlates {c['highpass_correlation']:.3f} with the "
                   f"photographs' (low-pass {c['lowpass_correlation']:.3f}), mean over lights")
        L.append(f"- **{c['claim']}** ({c['input']}): {c['verdict']}: {why}.")
    L.append("")
    L += render_reflectance(r["inputs"])
    L += render_mip(r["inputs"])
    L += render_compression(r["inputs"])
    L += render_palette(r["inputs"])
    L += render_bump(r["inputs"])
    L += render_parametric(r.get("parametric"))
    L += render_shader(r.get("float_wires"), (r.get("cheapest") or {}).get("hemisphere"))
    fits = [inp["fit"] for inp in r["inputs"] if "fit" in inp]
    if fits:
        L += ["## Fit error per light", ""]
        for fit in fits:
            L += ["#" + line if line.startswith("## ") else line for line in render_fit(fit).split("\n")]
    if r.get("seconds"):
        bg = (r.get("synthesis") or {}).get("background")
        L += ["## Run time", "", "Wall time of each section in this run (synthesis cached by RTL hash and Yosys "
              "version: a rerun pays only for configs it has not synthesised"
              + (f"; {bg['done']} of the {bg['queued']} designs queued at the start (the presets on both flows and "
                 "the area model's calibration spread) were synthesised or found cached at low priority while the "
                 "sections before synthesis ran, the synthesis section did the rest" if bg else "") + "; the "
              "throughput section includes timing the normals of each input for the reflectance table).", "",
              _row(["section", "seconds"]), _row(["---", "---:"])]
        L += [_row([name, f"{sec:.1f}"]) for name, sec in r["seconds"].items()]
        L += [_row(["**total**", f"**{sum(r['seconds'].values()):.1f}**"]), ""]
    return "\n".join(L) + "\n"
