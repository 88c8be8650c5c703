"""The one place an engine is chosen: the float64 reference (ptm), the bit-accurate model (rtl_model) or
the OpenCL kernels (kernels), for the evaluation datapaths and every registered stage."""

from __future__ import annotations

import dataclasses

import numpy as np

import ptm
import rtl_model
from rtl_model import ConfigError, DatapathConfig, StageResult

__all__ = ["ENGINES", "DATAPATH_ENGINES", "evaluate", "run_stage", "run_stage_ptm", "normals_map", "NormalsMap",
           "gain_ptm", "specular_image", "lookup", "shader_image"]

#: Every engine: the float64 reference, the numpy model, the OpenCL kernels.
ENGINES = ("reference", "model", "opencl")
#: The engines that run a fixed-point datapath.
DATAPATH_ENGINES = ("model", "opencl")


def _datapath_engine(engine: str) -> str:
    if engine not in DATAPATH_ENGINES:
        raise ConfigError(f"engine {engine!r} runs no fixed-point datapath: choose one of {', '.join(DATAPATH_ENGINES)}",
                          field="engine")
    return engine


def evaluate(p: ptm.Ptm, light, cfg: DatapathConfig, engine: str) -> tuple[np.ndarray, dict]:
    """An evaluation datapath's uint8 (H, W, 3) image and its overflow events, by ``engine``."""
    if _datapath_engine(engine) == "model":
        ev = rtl_model.run(p, light, cfg)
        return ev.image, ev.events
    import kernels

    return kernels.Session(p).run(light, cfg)


def run_stage(name: str, engine: str, cfg, *inputs) -> StageResult:
    """A stage on its own inputs (as a testbench drives it), by ``engine``: the model's `Stage.run`
    untraced, or its kernel."""
    stage = rtl_model.stage(name)
    if _datapath_engine(engine) == "model":
        return stage.run(cfg, *inputs)
    import kernels

    return kernels.stage_kernel(name).run(cfg, *inputs)


def run_stage_ptm(name: str, engine: str, cfg, p: ptm.Ptm, **frame) -> StageResult:
    """A stage on a whole PTM (and the frame's parameters), by ``engine``."""
    stage = rtl_model.stage(name)
    if _datapath_engine(engine) == "model":
        return stage.run_ptm(cfg, p, **frame)
    import kernels

    return kernels.stage_kernel(name).run_ptm(cfg, p, **frame)


@dataclasses.dataclass(frozen=True)
class NormalsMap:
    """``image``: the normal map's bytes (H, W, 3); ``normals``: unit vectors (H, W, 3) float64, the
    datapath's where ``valid`` and the float64 rim maximum's elsewhere; ``events``: the datapath's."""

    image: np.ndarray
    normals: np.ndarray
    valid: np.ndarray
    events: dict


def normals_map(p: ptm.Ptm, cfg, engine: str, reference: np.ndarray) -> NormalsMap:
    """The normals datapath on a PTM (an RGB one by a channels-3 config) by ``engine``, its texels out of the
    hardware's scope (the rim
    maxima) from ``reference`` (the float64 normals, (H, W, 3))."""
    model = _datapath_engine(engine) == "model"
    r = run_stage_ptm("normals", engine, cfg, p, carry=model)
    if model:  # the quotients themselves: the normal as the datapath holds it
        raw = np.concatenate([r.carry["quot"], r.carry["z"][..., None]], axis=-1).astype(np.float64)
    else:  # the kernel returns the bytes only
        raw = r.out.astype(np.float64) / 127.5 - 1.0
    valid = r.valid[..., None]
    image = np.where(valid, r.out, ptm.normal_map_bytes(reference, 8))
    fixed = raw / np.maximum(np.linalg.norm(raw, axis=-1, keepdims=True), 1e-300)
    return NormalsMap(image, np.where(valid, fixed, reference), r.valid, r.events)


def gain_ptm(p: ptm.Ptm, cfg, g: float, engine: str) -> tuple[ptm.Ptm, dict]:
    """An LRGB PTM's diffuse gain through the normals datapath and the fixed-point gain stage (by
    ``engine``), the texels out of the hardware's scope filled from `ptm.diffuse_gain`, quantised to 8
    bits (`ptm.quantise`) for any evaluation datapath; returns (the PTM, events {"out", "invalid", "quot"})."""
    res = run_stage_ptm("gain", engine, cfg, p, g=g)
    words = res.out.astype(np.float64) / 2.0 ** cfg.out_frac  # exact: |out| < 2^62
    invalid = ~res.valid
    if invalid.any():
        words[invalid] = ptm.diffuse_gain(p, g).coeffs[invalid]
    events = {k: res.events[k] for k in ("out", "invalid", "quot")}
    return ptm.quantise(ptm.FloatPtm(words, p.rgb.astype(np.float64))), events


def specular_image(p: ptm.Ptm, cfg, light, kd: float, ks: float, n: float, datapath: DatapathConfig,
                   engine: str) -> tuple[np.ndarray, dict]:
    """An LRGB PTM's specular enhancement in fixed point by ``engine``: the evaluation ``datapath``'s
    image as the diffuse bytes, the normals datapath's N, the specular unit; texels without an interior
    maximum from `ptm.specular`'s float64 highlight on the same diffuse bytes. Returns (uint8 (H, W, 3),
    events: the unit's, "diffuse": the datapath's non-zero ones)."""
    res = run_stage_ptm("specular", engine, cfg, p, light=light, kd=kd, ks=ks, n=n, datapath=datapath)
    diffuse = res.carry["diffuse"]
    image = res.out.copy()
    invalid = ~res.valid
    if invalid.any():
        lu, lv = rtl_model.specular.chain_light(cfg, p, light, kd, ks, n)
        normals = ptm.normals(p).normals
        hl = 255.0 * ks * ptm.specular_power(normals, lu, lv, n)
        fill = np.floor(kd * diffuse.astype(np.float64) + hl[..., None] + 0.5)
        image[invalid] = np.clip(fill, 0, 255).astype(np.uint8)[invalid]
    dev = res.carry.get("diffuse_events", {})
    return image, dict(res.events, diffuse={k: v for k, v in dev.items() if v})


def lookup(p: ptm.Ptm, light, cfg, engine: str) -> tuple[np.ndarray, dict, dict]:
    """A palette lookup datapath on a palettised PTM by ``engine``: (the image, the non-zero events
    counted per entry, those counted per texel)."""
    r = run_stage_ptm("lookup", engine, cfg, p, light=light)
    entry, texel = rtl_model.lookup.split_events(cfg, p.palette.colour_in_table, r.events, p.palette.kind == "RGB")
    return r.out, {k: v for k, v in entry.items() if v}, {k: v for k, v in texel.items() if v}


def shader_image(p: ptm.Ptm, light, cfg, engine: str) -> tuple[np.ndarray, dict, "rtl_model.shader.ShaderBound"]:
    """The shader datapath (float wires) on a PTM by ``engine``: (the image, the non-zero events, the frame's
    error bound against the float64 reference)."""
    r = run_stage_ptm("shader", engine, cfg, p, light=tuple(light))
    lu, lv = (float(x) for x in light)
    bound = rtl_model.shader.shader_bound(cfg, p.scale, p.bias, lu, lv, int(p.rgb.max()) if p.kind == "LRGB" else None)
    return r.out, {k: v for k, v in r.events.items() if v}, bound
