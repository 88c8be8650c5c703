"""Shared fixtures: small PTMs, the synthetic capture, the real capture in ../shared."""

from __future__ import annotations

import numpy as np
import pytest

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

