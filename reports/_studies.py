"""Small precision studies behind design choices in docs/datapath.md."""

from __future__ import annotations

import numpy as np

import ptm
import rtl_model
from sweep import study_lights  # one definition: the sweep's light set "study"

__all__ = ["study_lights", "weight_shift_study"]


def weight_shift_study(p: ptm.Ptm, archs=("mmx", "vlsi"), lights=None) -> list[dict]:
    """Per-frame weight shift against the best fixed one that holds |l| = 2, per architecture.

    The fixed shift is the largest F with ``4 * max(scale) * 2^F <= 32767.5``
    (|m| reaches 4 at |l| = 2). Errors are against the canonical reference on
    the texels inside each frame's error-bound domain.
    """
    lights = lights or study_lights()
    fixed = int(np.floor(np.log2(32767.5 / (4 * float(np.max(np.abs(p.scale)))))))
    rows = []
    for arch in archs:
        base = rtl_model.preset(arch)
        for label, cfg in (("per frame", base), (f"fixed {fixed}", base.replace(weight_shift=fixed))):
            errs, weight_err = [], []
            for light in lights:
                img, ev = rtl_model.evaluate(p, light, cfg, trace=True)
                ref = ptm.relight(p, light)
                bound = rtl_model.error_bound(cfg, p, light)
                mask = bound.in_domain(ref.luminance, ev.events)
                errs.append(np.abs(img.astype(np.int64) - ref.image)[mask].ravel())
                weight_err.append(bound.parts["weights"])
            e = np.concatenate(errs)
            rows.append({"arch": arch, "shift": label, "mean_lsb": float(e.mean()), "max_lsb": int(e.max()),
                         "exact_fraction": float(np.mean(e == 0)), "weight_error_mean": float(np.mean(weight_err)),
                         "weight_error_max": float(np.max(weight_err))})
    return rows
