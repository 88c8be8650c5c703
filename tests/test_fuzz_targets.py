"""The fuzz targets of `make soak` (tests/fuzz/) stay alive in the normal suite: every committed seed of
every target runs through it (each is a valid input of its parser), and so do a few seeded mutations of
each (only PtmError may come out)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.fuzz.targets import TARGETS, seeds


@pytest.mark.parametrize("target", list(TARGETS))
def test_every_seed_and_its_mutations_run(target):
    files = seeds(target)
    assert files, f"no seeds for {target}"
    rng = np.random.default_rng(0)
    for f in files:
        data = f.read_bytes()
        TARGETS[target](data)
        for _ in range(20):
            b = bytearray(data)
            for pos in rng.integers(0, len(b), 3):
                b[pos] = int(rng.integers(0, 256))
            TARGETS[target](bytes(b[: int(rng.integers(1, len(b) + 1))]))
