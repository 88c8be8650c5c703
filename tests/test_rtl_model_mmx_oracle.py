"""The whole mmx and mmx16 datapaths against the same datapaths built from the real intrinsics."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

import ptm
import rtl_model
from tests.helpers import random_ptm
from tests.oracle.build import require_x86_compiler


@pytest.fixture(scope="module")
def oracle(tmp_path_factory):
    return require_x86_compiler(tmp_path_factory.mktemp("mmxdp"), "mmx_datapath.c")


def _run_c(exe, arch, p: ptm.Ptm, fc: rtl_model.FrameConstants) -> np.ndarray:
    head = np.array(list(fc.weights) + [fc.bias_constant, fc.shift] + p.bias.tolist() + [fc.round_offset, 0],
                    dtype="<i8")
    rec = np.zeros((p.height * p.width, 16), dtype=np.uint8)
    rec[:, :6] = p.coeffs.reshape(-1, 6)
    rec[:, 6:9] = p.rgb.reshape(-1, 3)
    r = subprocess.run([str(exe), arch], input=head.tobytes() + rec.tobytes(), capture_output=True, check=True)
    return np.frombuffer(r.stdout, dtype="<i8").reshape(p.height, p.width, 8)


def _check(exe, arch, p, light):
    cfg = rtl_model.preset(arch)
    img, ev = rtl_model.evaluate(p, light, cfg, trace=True)
    c = _run_c(exe, arch, p, ev.frame)
    st = ev.stages
    assert np.array_equal(c[..., 0], st["acc"]), "acc"
    if arch == "mmx":
        assert np.array_equal(c[..., 1], st["lum_acc"]), "lum_acc"
        assert np.array_equal(c[..., 2], st["lum32"]), "lum32"
    assert np.array_equal(c[..., 3], st["lum16"]), "lum16"
    assert np.array_equal(c[..., 4], st["lum8"]), "lum8"
    assert np.array_equal(c[..., 5:8], img), "out"


LIGHTS = [(0.0, 0.0), (0.5, -0.3), (-1.0, 0.0), (0.0, 1.0), (0.9, 0.9), (2.0, -2.0), (-1.4, 0.2)]


@pytest.mark.parametrize("arch", ["mmx", "mmx16"])
def test_random_ptms(oracle, arch):
    rng = np.random.default_rng(11)
    for trial in range(6):
        p = random_ptm(rng, 64, 64).replace(scale=rng.uniform(0.05, 4, 6))
        for light in LIGHTS:
            _check(oracle, arch, p, light)


@pytest.mark.parametrize("arch", ["mmx", "mmx16"])
def test_fitted_synthetic_ptm(oracle, synthetic, arch):
    p = ptm.fit_ptm(synthetic[0])
    for light in LIGHTS:
        _check(oracle, arch, p, light)


@pytest.mark.parametrize("arch", ["mmx", "mmx16"])
def test_fitted_real_capture(oracle, real_capture, arch):
    p = ptm.fit_ptm(real_capture)
    for light in LIGHTS + [tuple(real_capture.lights.directions[i, :2]) for i in range(0, 240, 30)]:
        _check(oracle, arch, p, light)


@pytest.mark.parametrize("arch", ["mmx", "mmx16"])
def test_fixed_shifts_that_saturate(oracle, arch):
    """A fixed weight shift too large for the frame: weights and (mmx16) the adds saturate; still bit-exact."""
    rng = np.random.default_rng(12)
    p = random_ptm(rng, 32, 32).replace(scale=np.full(6, 3.5))
    cfg = rtl_model.preset(arch).replace(weight_shift=14 if arch == "mmx" else 16)
    img, ev = rtl_model.evaluate(p, (1.2, -1.1), cfg, trace=True)
    assert ev.events["weights"] > 0 or ev.events.get("acc", 0) > 0
    c = _run_c(oracle, arch, p, ev.frame)
    assert np.array_equal(c[..., 3], ev.stages["lum16"]) and np.array_equal(c[..., 5:8], img)
