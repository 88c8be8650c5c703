"""One fuzz target per parser of user input: each takes the bytes of a file and must end in a result or
a `PtmError` (one line for the user), never any other exception. `make soak` drives them with atheris
(coverage-guided, from the committed seeds in tests/fuzz/corpus/<target>/); tests/test_fuzz_targets.py
runs each over its seeds in the normal suite, so a target cannot rot."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import ptm

CORPUS = Path(__file__).resolve().parent / "corpus"


def fuzz_ptm(data: bytes) -> None:
    """A .ptm file of any format: header, payload, palettes, JPEG and JPEG-LS planes."""
    try:
        p = ptm.parse_ptm(data)
    except ptm.PtmError:
        return
    assert p.coeffs.size <= 18 * len(data) * 64  # what parses is no larger than the file could hold


def fuzz_lp(data: bytes) -> None:
    """An .lp light file (the bytes as `read_lp` reads them)."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return
    try:
        ptm.parse_lp(text, name="fuzz.lp")
    except ptm.PtmError:
        return


def fuzz_sweep(data: bytes) -> None:
    """A sweep spec (TOML): parsed and, where it parses, its configs expanded."""
    import sweep

    try:
        spec = sweep.parse_spec(data.decode("utf-8", "replace"), base_dir=tempfile.gettempdir())
        if spec.mode == "grid" and len(spec.fields) <= 3:
            sweep.expand_configs(spec)
    except ptm.PtmError:
        return


def fuzz_manifest(data: bytes) -> None:
    """A golden set's manifest.json, judged before any file is read, as `golden check` judges it: the
    evaluation schema (no kind) or the stage kind's, every files entry, the config."""
    from golden import validate_manifest
    from golden._stage_set import manifest_problems

    try:
        m = json.loads(data.decode("utf-8", "replace"))
    except ValueError:
        return
    try:
        if isinstance(m, dict) and "kind" in m:
            manifest_problems(m)
        else:
            validate_manifest(m)
    except ptm.PtmError:
        return


TARGETS = {"ptm": fuzz_ptm, "lp": fuzz_lp, "sweep": fuzz_sweep, "manifest": fuzz_manifest}


def seeds(target: str) -> list[Path]:
    return sorted((CORPUS / target).iterdir())
