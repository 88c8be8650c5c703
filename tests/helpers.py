"""Helpers the tests share: paths, small PTMs, the real capture."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import ptm

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("PTMSIM_SHARED", REPO.parent / "shared"))
REAL_CAPTURE = SHARED / "data" / "rti" / "loewenkopf_klein" / "dirs.lp"


def random_ptm(rng: np.random.Generator, h: int = 5, w: int = 7, kind: str = "LRGB") -> ptm.Ptm:
    shape = (h, w, 6) if kind == "LRGB" else (h, w, 3, 6)
    return ptm.Ptm(
        coeffs=rng.integers(0, 256, shape, dtype=np.uint8),
        rgb=rng.integers(0, 256, (h, w, 3), dtype=np.uint8) if kind == "LRGB" else None,
        scale=rng.uniform(0.1, 3.0, 6),
        bias=rng.integers(0, 256, 6),
    )


def require_real_capture() -> Path:
    """The real RTI capture's .lp beside the clone. CI always has it (a miss
    there fails); on a developer's machine without ../shared the test skips."""
    if not REAL_CAPTURE.exists():
        if os.environ.get("CI"):
            pytest.fail(f"the real capture {REAL_CAPTURE} is missing on CI")
        pytest.skip(f"real capture not found at {REAL_CAPTURE} (set PTMSIM_SHARED)")
    return REAL_CAPTURE


def examples(n: int) -> int:
    """Hypothesis examples for a property: n in `make test`, n x PTMSIM_SOAK in `make soak`."""
    return n * int(os.environ.get("PTMSIM_SOAK", "1"))


def model_equals_oracle(p: ptm.Ptm, light, cfg):
    """The numpy model equals the scalar oracle stage by stage on every texel (None if the model refuses)."""
    import rtl_model
    from rtl_model import ConfigError, _scalar

    try:
        img, ev = rtl_model.evaluate(p, light, cfg, trace=True)
    except ConfigError:
        # The model refused this PTM or frame (e.g. a scale outside scale_fmt); the oracle must not silently
        # produce a result the model says is impossible, so there is nothing to compare.
        return None
    lrgb = p.kind == "LRGB"
    for y in range(p.height):
        for x in range(p.width):
            coeffs = p.coeffs[y, x].tolist()
            rgb = p.rgb[y, x].tolist() if lrgb else None
            o = _scalar.texel_stages(cfg, coeffs, rgb, p.scale.tolist(), p.bias.tolist(), light)
            where = f"{cfg.name} {p.kind} light {light} texel ({y}, {x})"
            assert img[y, x].tolist() == o["out"], where
            if "frame" in o:
                fr = o["frame"]
                assert (ev.frame.shift, list(ev.frame.weights), ev.frame.bias_constant, ev.frame.round_offset,
                        ev.frame.shift_qualified, ev.events["weights"]) == \
                       (fr["shift"], fr["weights"], fr["bias_constant"], fr["round_offset"], fr["qualified"],
                        fr["weight_saturations"]), where
            else:
                assert ev.stages["light"][y, x].tolist() == o["light"], where
                assert ev.stages["terms"][y, x].tolist() == o["terms"], where
                assert ev.stages["scale"].tolist() == o["scale"], where
            for k, chan in enumerate(o["channels"]):
                for name, want in chan.items():
                    got = ev.stages[name][y, x] if lrgb else ev.stages[name][y, x, k]
                    assert np.asarray(got).tolist() == want, f"{where} channel {k} stage {name}"
            for name, want in o.items():  # the colour stages, one value per channel
                if name not in ("frame", "channels", "light", "terms", "scale", "out"):
                    assert ev.stages[name][y, x].tolist() == want, f"{where} stage {name}"
    return ev


def stage_set_wires(stage, cfg, directory) -> dict:
    """A stage's golden set's wires, each (k,) or (k, lanes), as `Stage.thresholds` takes them."""
    import golden
    from golden._check import set_values

    files = golden.read_manifest(directory)["files"]
    out = {}
    for w in stage.wires(cfg):
        if w.lanes == 1 and f"{w.stage}.hex" in files:
            out[w.stage] = set_values(directory, files, w.stage)
        elif w.lanes > 1 and f"{w.stage}_0.hex" in files:
            out[w.stage] = np.stack([set_values(directory, files, f"{w.stage}_{i}") for i in range(w.lanes)], axis=1)
    return out
