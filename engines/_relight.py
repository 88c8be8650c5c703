"""A PTM relit by any engine, with the seed's operations around it (diffuse gain, specular enhancement,
palette lookups): what `ptmsim relight` computes, and a sentence saying how."""

from __future__ import annotations

import dataclasses

import numpy as np

import ptm
import rtl_model

from ._dispatch import evaluate, gain_ptm, lookup, shader_image, specular_image

__all__ = ["Relit", "relight"]


@dataclasses.dataclass(frozen=True)
class Relit:
    """``image`` uint8 (H, W, 3); ``ptm`` the PTM evaluated (after a diffuse gain, the transformed one);
    ``how``: what ran, in words (events included)."""

    image: np.ndarray
    ptm: ptm.Ptm
    how: str


def relight(p: ptm.Ptm, light, engine: str = "reference", cfg=None, profile: str = "canonical",
            diffuse_gain: float | None = None, gain_cfg=None, specular=None, specular_cfg=None,
            specular_model: str = "additive", pow_mode: str = "double") -> Relit:
    """``p`` under ``light``: the reference (``profile``; ``diffuse_gain`` or ``specular`` (kd, ks, n) in
    float64), or a datapath engine on ``cfg`` (a `DatapathConfig`, or a `LookupConfig` for a palettised
    PTM) with the diffuse gain by ``gain_cfg``'s fixed-point stage (else in float64, re-quantised) or the
    specular enhancement by ``specular_cfg``'s unit. The rtiviewer and jpview profiles' diffuse gain and
    specular enhancement are those viewers' own (``pow_mode`` its build's pow); ``specular_model`` is the canonical
    reference's highlight form."""
    if engine == "reference" and profile == "rtiviewer" and (specular or diffuse_gain is not None):
        if specular:
            kd, ks, n = specular
            return Relit(ptm.rtiviewer_specular(p, *light, kd, ks, int(n), pow_mode), p,
                         f"RTIViewer's specular enhancement kd {kd:g}, ks {ks:g}, exponent {n} (float32, pow "
                         f"{pow_mode})")
        return Relit(ptm.rtiviewer_diffuse_gain(p, *light, diffuse_gain), p,
                     f"RTIViewer's diffuse gain {diffuse_gain:g} (float32)")
    if engine == "reference" and profile == "jpview" and (specular or diffuse_gain is not None):
        if specular:
            kd, ks, n = specular
            return Relit(ptm.jpview_specular(p, *light, kd, ks, int(n)), p,
                         f"jpview's specular enhancement kd {kd:g}, ks {ks:g}, exponent {n} (its float and int "
                         "arithmetic)")
        return Relit(ptm.jpview_diffuse_gain(p, *light, diffuse_gain), p,
                     f"jpview's diffuse gain {diffuse_gain:g} (its float and int arithmetic)")
    if engine == "reference":
        if specular:
            return Relit(ptm.specular(p, tuple(light), *specular, model=specular_model), p,
                         "specular enhancement kd {:g}, ks {:g}, n {:g}".format(*specular) + f", {specular_model}")
        if diffuse_gain is not None:
            return Relit(ptm.relight_float(ptm.diffuse_gain(p, diffuse_gain), tuple(light)), p,
                         f"diffuse gain {diffuse_gain:g}, float64")
        return Relit(ptm.relight(p, tuple(light), profile).image, p, f"profile {profile}")
    if specular:
        image, events = specular_image(p, specular_cfg, tuple(light), *specular, cfg, engine)
        return Relit(image, p, "specular enhancement kd {:g}, ks {:g}, n {:g}".format(*specular)
                     + f" by the fixed-point unit {specular_cfg.name} on the {engine} datapath {cfg.name} "
                     f"({events['invalid']} texels without an interior maximum from float64; {events['out']} output "
                     "bytes saturated)")
    if isinstance(cfg, rtl_model.shader.ShaderConfig):
        if diffuse_gain is not None:
            raise ptm.PtmError(f"{cfg.name} evaluates the PTM in float wires; --diffuse-gain is not built for it")
        image, events, bound = shader_image(p, tuple(light), cfg, engine)
        covered = bound.covers(events)
        return Relit(image, p, f"{engine} shader datapath {cfg.name} (vertex {rtl_model.float_format_spec(cfg.vertex_fmt)}, "
                     f"fragment {rtl_model.float_format_spec(cfg.fragment_fmt)}, {cfg.rounding.name}"
                     f"{', contracted' if cfg.contract else ''})"
                     + (", overflow events " + ", ".join(f"{k} {v}" for k, v in events.items()) if events else "")
                     + (f", within {bound.lsb} LSB of float64 (bound)" if covered
                        else ", outside the error bound's domain (an overflow)"))
    if isinstance(cfg, rtl_model.lookup.LookupConfig):
        image, entry, texel = lookup(p, tuple(light), cfg, engine)
        return Relit(image, p, f"{engine} lookup datapath {cfg.name} over {p.palette.entries} entries"
                     + (f", overflow events per entry {entry}" if entry else "")
                     + (f", per texel {texel}" if texel else ""))
    gain_events = None
    if diffuse_gain is not None and gain_cfg is not None:
        p, gain_events = gain_ptm(p, gain_cfg, diffuse_gain, engine)
    elif diffuse_gain is not None:
        p = ptm.diffuse_gain_ptm(p, diffuse_gain)  # re-quantised: any datapath runs it
    image, events = evaluate(p, tuple(light), cfg, engine)
    sat = {k: v for k, v in events.items() if v}
    how = f"{engine} datapath {cfg.name} ({cfg.config_hash()})" + (f", overflow events {sat}" if sat else "")
    if gain_events is not None:
        how += (f", diffuse gain {diffuse_gain:g} by the fixed-point stage {gain_cfg.name} ({gain_events['invalid']} "
                f"texels without an interior maximum from float64, {gain_events['out']} saturated words)")
    elif diffuse_gain is not None:
        how += f", diffuse gain {diffuse_gain:g} (coefficients re-quantised)"
    return Relit(image, p, how)
