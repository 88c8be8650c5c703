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
