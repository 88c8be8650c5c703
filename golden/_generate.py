"""Writing a golden-vector set: per-stage `$readmemh` files, manifest.json and golden.npz."""

from __future__ import annotations

import functools
import hashlib
import json
import os
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

import ptm
import rtl_model
from rtl_model import DatapathConfig, Format

from ._cases import Group, corner_groups, ptm_groups, random_groups, threshold_groups
from ._hexfile import encode_hex, encode_hex_parts

__all__ = ["TOOL", "VectorSet", "build_vectors", "default_ptm", "ptm_digest", "write_golden", "generate"]

TOOL = "ptmsim 0.1.0"
# Traced stages that are datapath inputs or registers rather than expected values.
_INPUT_STAGES = {"light": "in_light", "scale": "ptm_scale"}


class VectorSet:
    """All vectors of a set, stage by stage: ``files`` maps a file stem to
    (role, stage, lane, Format or (bits, signed, text), values (N,))."""

    def __init__(self, cfg: DatapathConfig, groups: list[Group]):
        self.cfg = cfg
        self.groups = groups
        self.files: dict[str, tuple] = {}
        self.kinds: list[tuple[str, int, int]] = []
        sizes = [g.coeffs.shape[0] for g in groups]
        self.count = int(sum(sizes))
        self.group_starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        wires = {w.stage: w for w in rtl_model.wire_table(cfg)}
        for g, first, k in zip(groups, self.group_starts, sizes):
            if self.kinds and self.kinds[-1][0] == g.kind:
                kind, a, n = self.kinds[-1]
                self.kinds[-1] = (kind, a, n + k)
            else:
                self.kinds.append((g.kind, int(first), k))
            _, ev = rtl_model.evaluate(g.as_ptm(), g.light(cfg), cfg, trace=True)

            def add(stem, role, stage, lane, fmt, values):
                if stem not in self.files:  # one preallocated column per file, as narrow as the wire
                    bits = fmt.bits if isinstance(fmt, Format) else fmt[0]  # (bits, signed, text, offset)
                    dtype = np.int16 if bits < 16 else np.int32 if bits < 32 else np.int64
                    self.files[stem] = (role, stage, lane, fmt, np.empty(self.count, dtype))
                self.files[stem][4][first:first + k] = values

            for i in range(6):
                add(f"in_coeff_{i}", "input", "coeff", i, Format.u(8), g.coeffs[:, i])
            for i in range(3):
                add(f"in_rgb_{i}", "input", "rgb", i, Format.u(8), g.rgb[:, i])
            if ev.frame is not None:  # every frame register of the wire table, one line per vector
                for stem_w in (w for w in wires.values() if w.when == "frame"):
                    value = ev.frame.register(stem_w.stage)
                    fmt = stem_w.format(ev.frame.shift)
                    fmt = fmt if not stem_w.shifted else (fmt.bits, fmt.signed, stem_w.text, stem_w.frac)
                    if stem_w.lanes > 1:
                        for i in range(stem_w.lanes):
                            add(f"frame_{stem_w.stage}_{i}", "frame", stem_w.stage, i, fmt, value[i])
                    else:
                        add(f"frame_{stem_w.stage}", "frame", stem_w.stage, 0, fmt, value)
            if cfg.texel_light:
                for i in range(6):
                    add(f"ptm_bias_{i}", "frame", "bias", i, Format.u(8), int(g.bias[i]))
            for stage, value in ev.stages.items():
                fmt = ev.formats[stage]
                if wires[stage].shifted:  # fraction set by the frame's shift
                    fmt = (fmt.bits, fmt.signed, wires[stage].text, wires[stage].frac)
                v = value.reshape(k, -1) if stage != "scale" else np.broadcast_to(value, (k, 6))
                prefix = _INPUT_STAGES.get(stage, f"exp_{stage}")
                role = "input" if stage in _INPUT_STAGES else "expected"
                if v.shape[1] == 1:
                    add(prefix, role, stage, 0, fmt, v[:, 0])
                else:
                    for lane in range(v.shape[1]):
                        add(f"{prefix}_{lane}", role, stage, lane, fmt, v[:, lane])


@functools.lru_cache(maxsize=8)
def default_ptm(seed: int, kind: str = "LRGB") -> ptm.Ptm:
    """The PTM whose texels make the ``ptm`` case when none is given: the synthetic capture's, fitted (an
    LRGB PTM, or with ``kind`` "RGB" one polynomial per channel). Made once per (seed, kind) and shared:
    its arrays are read-only (a set's vectors and its manifest's digest both need it: 0.08 s each)."""
    capture, _ = ptm.synth_capture(64, 48, 50, seed)
    p = ptm.fit_ptm(capture, kind)
    for a in (p.coeffs, p.rgb, p.scale, p.bias):
        if a is not None:
            a.setflags(write=False)
    return p


def ptm_digest(p: ptm.Ptm) -> str:
    """sha256 of a PTM's content (kind, size, coefficients, colour, scale, bias), whatever file it came from."""
    h = hashlib.sha256(f"{p.kind} {p.width}x{p.height}\n".encode())
    for a in (p.coeffs, p.rgb, np.asarray(p.scale, "<f8"), np.asarray(p.bias, "<i8")):
        if a is not None:
            h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def build_vectors(cfg: DatapathConfig, seed: int, count: int, p: ptm.Ptm | None) -> tuple[VectorSet, dict]:
    """The corner, threshold, random and PTM vectors of ``cfg`` for ``seed``."""
    rng = np.random.default_rng(seed)
    corners = corner_groups(cfg)
    thresholds, found = threshold_groups(cfg, rng, corners)
    randoms = random_groups(cfg, rng, count)
    ptms = ptm_groups(cfg, default_ptm(seed) if p is None else p, rng, max(1, count // 4))
    return VectorSet(cfg, corners + thresholds + randoms + ptms), found


def _fmt_fields(fmt) -> dict:
    """Machine-readable format: bits, signed, and either int_bits/frac_bits, or for a wire whose binary
    point moves with the frame's weight shift F, ``frac_bits_from_shift`` (fraction = F + that, F per
    vector in frame_weight_shift.hex)."""
    if isinstance(fmt, Format):
        return {"bits": fmt.bits, "signed": fmt.signed, "format": str(fmt), "int_bits": fmt.int_bits,
                "frac_bits": fmt.frac_bits, "shifted": False}
    bits, signed, text, offset = fmt
    return {"bits": bits, "signed": signed, "format": text, "shifted": True, "frac_bits_from_shift": offset,
            "shift_file": "frame_weight_shift.hex"}


def write_golden(vs: VectorSet, out: str | Path, seed: int, command: str, thresholds: dict,
                 npz: bool = False, force: bool = False, count: int | None = None, source_ptm: dict | None = None) -> dict:
    """Write the set into ``out`` atomically; return the manifest.

    ``source.npz`` keeps what the hex files cannot: each group's float64 scale and
    light (and per-texel lights), for re-evaluation by the checker. With ``npz``,
    ``stages.npz`` holds every file's values for Python consumers too."""
    cfg = vs.cfg
    files_meta = {}
    with ptm.atomic_directory(out, "golden", force) as tmp:
        def put(name, data: bytes, meta: dict) -> None:
            (tmp / name).write_bytes(data)
            files_meta[name] = dict(meta, sha256=hashlib.sha256(data).hexdigest())

        stages = {}

        def one_file(item):
            stem, (role, stage, lane, fmt, values) = item
            meta = _fmt_fields(fmt)
            header = [f"ptmsim golden vectors: {role} {stage} lane {lane}, {'signed' if meta['signed'] else 'unsigned'}"
                      f" {meta['bits']} bits ({meta['format']}), two's complement masked, one vector per line",
                      f"command: {command}", f"seed {seed}, datapath {cfg.name}, config hash {cfg.config_hash()}, "
                      f"{vs.count} vectors"]
            head, body = encode_hex_parts(values, meta["bits"], header)
            digest = hashlib.sha256(head)
            digest.update(memoryview(body).cast("B"))
            with open(tmp / f"{stem}.hex", "wb") as f:
                f.write(head)
                f.write(memoryview(body).cast("B"))
            return stem, values, dict(meta, role=role, stage=stage, lane=lane, sha256=digest.hexdigest())

        # numpy, file writes and sha256 release the GIL: the files are made on every core.
        with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
            for stem, values, meta in pool.map(one_file, sorted(vs.files.items())):
                files_meta[f"{stem}.hex"] = meta
                stages[stem] = values
        source = {"group_starts": vs.group_starts,
                  "scale": np.array([g.scale for g in vs.groups]), "bias": np.array([g.bias for g in vs.groups])}
        if cfg.texel_light:
            source.update(lu=np.concatenate([g.lu for g in vs.groups]), lv=np.concatenate([g.lv for g in vs.groups]))
        else:
            source.update(lu=np.array([g.lu[0] for g in vs.groups]), lv=np.array([g.lv[0] for g in vs.groups]))
        put("source.npz", _npz_bytes(source), {"role": "source"})
        if npz:
            put("stages.npz", _npz_bytes(stages), {"role": "python"})
        manifest = {
            "tool": TOOL, "command": command, "seed": seed, "count": count, "vectors": vs.count,
            "ptm": source_ptm,
            "datapath": cfg.name, "config": cfg.as_dict(), "config_hash": cfg.config_hash(),
            "cases": [{"kind": k, "first": a, "count": n} for k, a, n in vs.kinds],
            "counts": {k: sum(n for kk, _, n in vs.kinds if kk == k) for k in ("corner", "threshold", "random", "ptm")},
            "thresholds_found": thresholds,
            "files": files_meta,
        }
        (tmp / "manifest.json").write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    return manifest


def _npz_bytes(arrays: dict) -> bytes:
    import io

    buf = io.BytesIO()
    np.savez(buf, **arrays)  # uncompressed: zlib took 3/4 of the generation time
    return buf.getvalue()


def generate(cfg: DatapathConfig, out, seed: int = 0, count: int = 1000, p: ptm.Ptm | None = None,
             command: str = "", npz: bool = False, force: bool = False, ptm_name: str | None = None) -> tuple[dict, float]:
    """Build and write a set; return the manifest and the seconds it took. An existing ``out`` is
    replaced only if empty or a previous set, or with ``force``. The manifest records the PTM of the
    ``ptm`` case by its content (`ptm_digest`) and ``ptm_name``, never by a path, so the same PTM gives
    the same set wherever it lies."""
    t0 = time.perf_counter()
    vs, found = build_vectors(cfg, seed, count, p)
    source = {"synthetic": p is None, "name": "synthetic" if p is None else (ptm_name or "in-memory PTM"),
              "sha256": ptm_digest(default_ptm(seed) if p is None else p)}
    manifest = write_golden(vs, out, seed, command or f"golden.generate(datapath={cfg.name}, seed={seed})", found,
                            npz, force, count, source)
    return manifest, time.perf_counter() - t0


def wire_file(unit: str, stem: str, wire: str, lane: int, values, fmt, command: str, summary: str
              ) -> tuple[bytes, dict]:
    """One wire lane's `$readmemh` file of a golden set (``unit`` names the datapath in its header,
    ``summary`` is its last header line) and its manifest entry."""
    header = [f"ptmsim golden vectors ({unit}): {stem}, {'signed' if fmt.signed else 'unsigned'} "
              f"{fmt.bits} bits ({fmt}), two's complement masked, one vector per line",
              f"command: {command}", summary]
    data = encode_hex(values, fmt.bits, header)
    return data, {"wire": wire, "lane": lane, "bits": fmt.bits, "signed": fmt.signed, "format": str(fmt),
                  "sha256": hashlib.sha256(data).hexdigest()}


def write_set(out, files: dict[str, bytes], manifest: dict, force: bool = False) -> None:
    """A non-evaluation set's files and manifest.json, written into ``out`` atomically (the directory appears
    whole or not at all; one ptmsim did not write is refused without ``force``)."""
    with ptm.atomic_directory(out, "golden", force) as tmp:
        for name, data in files.items():
            (tmp / name).write_bytes(data)
        (tmp / "manifest.json").write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
