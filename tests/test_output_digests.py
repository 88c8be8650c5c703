"""Nothing a user sees changes unless a change means it to: every golden set, relit image, normal map,
mip level, wire table and generated RTL of `tests/output_digests.py`, against the digests recorded in
tests/data/output_digests.json (recorded before the stage-protocol redesign, issue 22)."""

from __future__ import annotations

import json

import pytest

from tests import output_digests

pytestmark = pytest.mark.slow


def test_every_output_is_as_recorded(tmp_path):
    recorded = json.loads(output_digests.RECORD.read_text())
    digests = output_digests.compute(tmp_path)
    assert set(digests) == set(recorded)
    differing = sorted(k for k in digests if digests[k] != recorded[k])
    assert not differing, f"{len(differing)} outputs changed: {differing[:10]}"
