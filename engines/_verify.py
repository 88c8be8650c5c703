"""Every engine side by side on one PTM: the model against the kernel bit for bit, both against the float64
reference with the model's error bound (what `ptmsim verify` reports)."""

from __future__ import annotations

import math

import numpy as np

import ptm
import rtl_model
from rtl_model import DatapathConfig

__all__ = ["verify_lights", "verify_datapath"]


def verify_lights(n: int) -> list[tuple[float, float]]:
    """0, the rim of the unit disk and an extrapolated ring, interleaved, n in all."""
    if n < 1:
        raise ptm.PtmError(f"--lights must be at least 1, got {n}")
    lights = [(0.0, 0.0)]
    k = 1
    while len(lights) < n:
        r = (0.5, 1.0, 1.8)[k % 3]
        t = 2.399963 * k  # golden angle: no two lights share an azimuth
        lights.append((r * math.cos(t), r * math.sin(t)))
        k += 1
    return lights[:n]


def verify_datapath(p: ptm.Ptm, cfg: DatapathConfig, lights, session=None) -> dict:
    """One datapath under ``lights`` (vlsi-texel: those its light wire holds): ``bit_exact`` and the
    kernel's ``mismatches`` (a report naming the first differing texel and stage each), the model's
    ``errors`` against the reference over every texel (an `ErrorStats`), ``worst_in_domain`` (the largest
    error where the bound applies) and ``bound_lsb`` (the largest bound), ``lights`` used."""
    import kernels

    session = session or kernels.Session(p)
    usable = [l for l in lights if not (cfg.texel_light and max(map(abs, l)) >= 2)]
    mismatches = [r for r in (kernels.compare(session, light, cfg) for light in usable) if r]
    stats, worst_bound, worst_in_domain = None, 0, 0
    for light in usable:
        ev = rtl_model.run(p, light, cfg)
        ref = ptm.relight(p, light)
        st = rtl_model.error_stats(ev.image, ref.image)
        stats = st if stats is None else stats + st
        bound = rtl_model.error_bound(cfg, p, light)
        worst_bound = max(worst_bound, bound.lsb)
        mask = bound.in_domain(ref.luminance, ev.events)
        if mask.any():
            err = np.abs(ev.image.astype(np.int64) - ref.image)[mask]
            worst_in_domain = max(worst_in_domain, int(err.max()))
    return {"datapath": cfg.name, "config_hash": cfg.config_hash(), "lights": len(usable), "bit_exact": not mismatches,
            "mismatches": mismatches, "errors": stats, "worst_in_domain": worst_in_domain, "bound_lsb": worst_bound}
