"""Golden vectors for the byte mip-map datapath (rtl_model.mip; docs/mipmaps.md): every sum 0..1020
at least once (each rounding tie among them), the bytes' ends, seeded random blocks; a $readmemh file
per wire and lane, a manifest, and the checker (regenerate and compare byte for byte)."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

import ptm
from rtl_model import Rounding
from rtl_model import mip as fixed

from ._check import tree_problems
from ._generate import TOOL, write_set
from ._hexfile import encode_hex

__all__ = ["generate_mip", "check_mip_golden"]


def _quads(seed: int, count: int) -> tuple[np.ndarray, list[dict]]:
    rng = np.random.default_rng(seed)
    sums = np.arange(1021)
    # one block per sum, its bytes spread as evenly as the sum allows (every sum reachable)
    base = np.stack([(sums + k) // 4 for k in range(4)], axis=1)
    ends = np.array([[0, 0, 0, 0], [255, 255, 255, 255], [255, 0, 0, 0], [0, 255, 255, 255], [1, 0, 0, 1],
                     [255, 254, 255, 254]], np.int64)
    rand = rng.integers(0, 256, (max(0, count), 4))
    cases, first = [], 0
    for kind, a in (("sums", base), ("corner", ends), ("random", rand)):
        cases.append({"kind": kind, "first": first, "count": int(a.shape[0])})
        first += a.shape[0]
    return np.concatenate([base, ends, rand]).astype(np.uint8), cases


def _build(cfg: fixed.MipConfig, seed: int, count: int, command: str) -> tuple[dict[str, bytes], dict]:
    quads, cases = _quads(seed, count)
    st = fixed.run_mip(cfg, quads)
    wires = {w.stage: w.format() for w in fixed.mip_wires(cfg)}
    columns = {f"in_{k}": ("in", st["in"][:, k]) for k in range(4)}
    columns.update(sum=("sum", st["sum"]), out=("out", st["out"]))
    files, meta = {}, {}
    n = quads.shape[0]
    for stem, (w, v) in sorted(columns.items()):
        fmt = wires[w]
        head = [f"ptmsim golden vectors (byte mip datapath): {stem}, unsigned {fmt.bits} bits ({fmt}), one vector "
                "per line", f"command: {command}", f"seed {seed}, datapath {cfg.name}, {n} vectors"]
        data = encode_hex(v, fmt.bits, head)
        files[f"{stem}.hex"] = data
        meta[f"{stem}.hex"] = {"wire": w, "bits": fmt.bits, "signed": False, "format": str(fmt),
                               "sha256": hashlib.sha256(data).hexdigest()}
    manifest = {"tool": TOOL, "kind": "mip", "command": command, "seed": seed, "count": count, "vectors": n,
                "datapath": cfg.name, "config": {"name": cfg.name, "rounding": cfg.rounding.name}, "cases": cases,
                "files": meta}
    return files, manifest


def generate_mip(cfg: fixed.MipConfig, out, seed: int = 0, count: int = 1000, command: str = "",
                 force: bool = False) -> dict:
    files, manifest = _build(cfg, seed, count, command or f"golden.generate_mip({cfg.name}, seed={seed})")
    write_set(out, files, manifest, force)
    return manifest


def check_mip_golden(directory: str | Path, manifest: dict) -> list[str]:
    """Problems in a mip set: files missing, extra or changed; then regenerated and compared."""
    directory = Path(directory)
    try:
        cfg = fixed.MipConfig(name=str(manifest["config"]["name"]), rounding=Rounding[manifest["config"]["rounding"]])
        files, seed, count = manifest["files"], int(manifest["seed"]), int(manifest["count"])
    except (KeyError, TypeError, ValueError) as e:
        return [f"manifest: {e}"]
    problems = tree_problems(directory, files)
    if problems:
        return problems
    again, m2 = _build(cfg, seed, count, manifest["command"])
    problems += [f"regenerated {n} differs" for n, d in again.items() if (directory / n).read_bytes() != d]
    if m2 != manifest:
        problems.append("the regenerated manifest differs")
    return problems
