"""The MMX datapaths against the same datapaths built from the real intrinsics.

The C program (tests/oracle/mmx_datapath.c) runs the instructions on this
CPU; its frame constants come from tests/oracle/frames.py, a separate reading
of the doc's shift rules, and are checked against the model's too.
"""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

import ptm
import rtl_model
from tests.helpers import random_ptm
from tests.oracle import frames
from tests.oracle.build import require_x86_compiler

ARCHS = ["mmx", "mmx-wide", "mmx16"]


@pytest.fixture(scope="module")
def oracle(tmp_path_factory):
    return require_x86_compiler(tmp_path_factory.mktemp("mmxdp"), "mmx_datapath.c")


def _run_c(exe, arch, p: ptm.Ptm, fr: dict) -> np.ndarray:
    head = np.array(list(fr["weights"]) + [fr["bias_constant"], fr["shift"]] + p.bias.tolist()
                    + [fr["round_offset"], 0], dtype="<i8")
    rec = np.zeros((p.height * p.width, 16), dtype=np.uint8)
    rec[:, :6] = p.coeffs.reshape(-1, 6)
    rec[:, 6:9] = p.rgb.reshape(-1, 3)
    r = subprocess.run([str(exe), arch], input=head.tobytes() + rec.tobytes(), capture_output=True, check=True)
    return np.frombuffer(r.stdout, dtype="<i8").reshape(p.height, p.width, 11)


def _check(exe, arch, p, light, cfg=None):
    cfg = cfg or rtl_model.preset(arch)
    img, ev = rtl_model.evaluate(p, light, cfg, trace=True)
    fr = frames.frame(arch, p.scale, p.bias, *light, lum_round=cfg.lum_round.name, weight_shift=cfg.weight_shift)
    assert (list(ev.frame.weights), ev.frame.bias_constant, ev.frame.shift, ev.frame.round_offset) == \
           (fr["weights"], fr["bias_constant"], fr["shift"], fr["round_offset"]), f"{arch} frame constants at {light}"
    c = _run_c(exe, arch, p, fr)
    st = ev.stages
    assert np.array_equal(c[..., 0], st["acc"]), "acc"
    if arch != "mmx16":
        assert np.array_equal(c[..., 1], st["lum_acc"]), "lum_acc"
        assert np.array_equal(c[..., 2], st["lum32"]), "lum32"
    assert np.array_equal(c[..., 3], st["lum16"]), "lum16"
    assert np.array_equal(c[..., 4], st["lum_pos" if arch == "mmx-wide" else "lum8"]), "lum8 / lum_pos"
    assert np.array_equal(c[..., 5:8], img), "out"
    assert np.array_equal(c[..., 8:11], st["color_product"]), "color_product"
    return ev


LIGHTS = [(0.0, 0.0), (0.5, -0.3), (-1.0, 0.0), (0.0, 1.0), (0.9, 0.9), (2.0, -2.0), (-1.4, 0.2)]


@pytest.mark.parametrize("arch", ARCHS)
def test_random_ptms(oracle, arch):
    rng = np.random.default_rng(11)
    for trial in range(6):
        p = random_ptm(rng, 64, 64).replace(scale=rng.uniform(0.05, 4, 6))
        for light in LIGHTS:
            _check(oracle, arch, p, light)


@pytest.mark.parametrize("arch", ARCHS)
def test_fitted_synthetic_ptm(oracle, arch, fitted):
    p = fitted["LRGB"]
    for light in LIGHTS:
        _check(oracle, arch, p, light)


@pytest.mark.parametrize("arch", ARCHS)
def test_fitted_real_capture(oracle, real_capture, arch, real_fitted):
    p = real_fitted
    for light in LIGHTS + [tuple(real_capture.lights.directions[i, :2]) for i in range(0, 240, 30)]:
        _check(oracle, arch, p, light)


@pytest.mark.parametrize("arch", ARCHS)
def test_fixed_shifts_that_saturate(oracle, arch):
    """A fixed weight shift too large for the frame: weights and (mmx16) the adds saturate; still bit-exact."""
    rng = np.random.default_rng(12)
    p = random_ptm(rng, 32, 32).replace(scale=np.full(6, 3.5))
    cfg = rtl_model.preset(arch).replace(weight_shift=14 if arch != "mmx16" else 16)
    ev = _check(oracle, arch, p, (1.2, -1.1), cfg)
    assert ev.events["weights"] > 0 or ev.events.get("acc", 0) > 0


@pytest.mark.parametrize("arch", ["mmx", "mmx-wide"])
def test_biases_that_make_psubd_wrap(oracle, arch):
    """A fixed shift with a bias far outside 0..255: PSUBD wraps on the CPU, and the model wraps the
    same way and counts it (the per-frame shift would have avoided it)."""
    rng = np.random.default_rng(13)
    p = random_ptm(rng, 16, 16).replace(bias=np.array([0, 0, 0, 0, 0, -131071]), scale=np.full(6, 1.0))
    ev = _check(oracle, arch, p, (0.0, 0.0), rtl_model.preset(arch).replace(weight_shift=14))
    assert ev.events["lum_acc"] > 0
    per_frame = _check(oracle, arch, p, (0.0, 0.0))
    assert per_frame.events["lum_acc"] == 0 and per_frame.frame.shift < 14
