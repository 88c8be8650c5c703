"""Checking a golden-vector set: hashes, then every vector re-evaluated by rtl_model and the kernel."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

import ptm
import rtl_model
from rtl_model import DatapathConfig, Format, Overflow, Rounding

from ._hexfile import decode_hex

__all__ = ["check_golden", "config_from_manifest", "read_manifest"]


def read_manifest(directory) -> dict:
    """A set's manifest.json, or a PtmError naming the file and what is wrong with it."""
    path = Path(directory) / "manifest.json"
    try:
        m = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise ptm.PtmError(f"cannot read the manifest: {e}", file=str(path)) from None
    if not isinstance(m, dict) or not isinstance(m.get("config"), dict):
        raise ptm.PtmError("not a golden-set manifest (no config object)", file=str(path))
    return m


def config_from_manifest(d: dict) -> DatapathConfig:
    """The DatapathConfig a manifest records: give the whole manifest, or its ``config`` object."""
    if isinstance(d, dict) and isinstance(d.get("config"), dict):
        d = d["config"]
    fields = {}
    for k, v in d.items():
        if k.endswith("_round"):
            v = Rounding.parse(v)
        elif k.endswith("_overflow"):
            v = Overflow.parse(v)
        elif k.endswith("_fmt"):
            v = Format.parse(v)
        fields[k] = v
    try:
        return DatapathConfig(**fields)
    except TypeError as e:
        raise ptm.PtmError(f"the manifest's config is not a datapath config: {e}", field="config") from None


def check_golden(directory: str | Path, use_kernel: bool = True) -> list[str]:
    """Problems found (empty: the set is intact and every vector re-evaluates to its files)."""
    directory = Path(directory)
    try:
        manifest = json.loads((directory / "manifest.json").read_text())
    except (OSError, ValueError) as e:
        raise ptm.PtmError(f"cannot read manifest.json: {e}", file=str(directory)) from None
    problems = []
    listed = set(manifest["files"])
    present = {p.name for p in directory.iterdir() if p.is_file()} - {"manifest.json", ptm.OUTPUT_MARKER}
    for name in sorted(listed - present):
        problems.append(f"missing file: {name}")
    for name in sorted(present - listed):
        problems.append(f"extra file not in the manifest: {name}")
    for name in sorted(listed & present):
        if hashlib.sha256((directory / name).read_bytes()).hexdigest() != manifest["files"][name]["sha256"]:
            problems.append(f"changed file (sha256 differs): {name}")
    if problems:
        return problems
    cfg = config_from_manifest(manifest["config"])
    src = np.load(directory / "source.npz")
    n = manifest["vectors"]
    files = {name[:-4]: (meta, decode_hex((directory / name).read_bytes(), meta["bits"], meta["signed"]))
             for name, meta in manifest["files"].items() if name.endswith(".hex")}
    coeffs = np.stack([files[f"in_coeff_{i}"][1] for i in range(6)], axis=1).astype(np.uint8)
    rgb = np.stack([files[f"in_rgb_{i}"][1] for i in range(3)], axis=1).astype(np.uint8)
    starts = list(src["group_starts"]) + [n]
    session_cache = None
    for gi, (a, b) in enumerate(zip(starts[:-1], starts[1:])):
        k = b - a
        p = ptm.Ptm(coeffs[a:b].reshape(1, k, 6), rgb[a:b].reshape(1, k, 3), src["scale"][gi], src["bias"][gi])
        light = ((src["lu"][a:b].reshape(1, k), src["lv"][a:b].reshape(1, k)) if cfg.texel_light
                 else (float(src["lu"][gi]), float(src["lv"][gi])))
        img, ev = rtl_model.evaluate(p, light, cfg, trace=True)
        expected_out = np.stack([files[f"exp_out_{i}"][1][a:b] for i in range(3)], axis=1)
        for stem, (meta, values) in sorted(files.items()):
            if meta["role"] != "expected":
                continue
            stage, lane = meta["stage"], meta["lane"]
            model = ev.stages[stage].reshape(k, -1)[:, lane]
            bad = np.flatnonzero(model != values[a:b])
            if bad.size:
                i = int(bad[0])
                problems.append(f"vector {a + i}: stage {stage} lane {lane}: file {stem}.hex has "
                                f"{int(values[a + i])}, rtl_model gives {int(model[i])}")
                return problems
        if use_kernel:
            import kernels

            kimg = kernels.Session(p, session_cache).evaluate(light, cfg)
            bad = np.flatnonzero(np.any(kimg.reshape(k, 3) != expected_out, axis=1))
            if bad.size:
                i = int(bad[0])
                problems.append(f"vector {a + i}: stage out: files have {expected_out[i].tolist()}, the OpenCL kernel "
                                f"gives {kimg.reshape(k, 3)[i].tolist()}")
                return problems
    return problems
