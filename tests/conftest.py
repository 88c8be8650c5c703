"""Shared fixtures: the OpenCL context, the synthetic capture and its fitted
PTMs, the real capture in ../shared and its fitted PTM.

Fitted PTMs are shared across the session, so their arrays are made
read-only: a test that modifies one fails instead of corrupting the others."""

from __future__ import annotations

import numpy as np
import pytest

import kernels
import ptm
from tests.helpers import require_real_capture


@pytest.fixture
def rng():
    return np.random.default_rng(1234)


@pytest.fixture(scope="session")
def synthetic():
    """The embedded default at a test-friendly size: (Capture, Surface)."""
    return ptm.synth_capture(96, 72, 50, seed=0)


@pytest.fixture(scope="session")
def real_capture():
    return ptm.load_capture(require_real_capture())



def _read_only(p: ptm.Ptm) -> ptm.Ptm:
    for a in (p.coeffs, p.rgb, p.scale, p.bias):
        if a is not None:
            a.flags.writeable = False
    return p


@pytest.fixture(scope="session")
def golden_sets(tmp_path_factory):
    """One golden set per evaluation preset (seed 7, 600 random vectors), made once per run and shared by
    the golden and RTL tests: {preset: directory}. Read-only by convention: copy one to damage it."""
    import golden
    import rtl_model

    out = {}
    for name in rtl_model.PRESETS:
        d = tmp_path_factory.mktemp(name.replace("-", "_")) / "set"
        golden.generate(rtl_model.preset(name), d, seed=7, count=600)
        out[name] = d
    return out


@pytest.fixture(scope="session")
def synth_cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("synth_cache")


@pytest.fixture
def synth_cache(synth_cache_dir, monkeypatch):
    """PTMSIM_CACHE for one test, on the run's one Yosys cache: each design is synthesised once per run."""
    monkeypatch.setenv("PTMSIM_CACHE", str(synth_cache_dir))
    return synth_cache_dir


@pytest.fixture(scope="session")
def ctx():
    # pyopencl[pocl] is a dependency: a machine without a device fails here, it does not skip.
    return kernels.get_context()


@pytest.fixture(scope="session")
def fitted(synthetic):
    """The synthetic capture fitted both ways: {"LRGB": Ptm, "RGB": Ptm}."""
    return {kind: _read_only(ptm.fit_ptm(synthetic[0], kind)) for kind in ("LRGB", "RGB")}


@pytest.fixture(scope="session")
def real_fitted(real_capture):
    """The real capture fitted as LRGB."""
    return _read_only(ptm.fit_ptm(real_capture))
