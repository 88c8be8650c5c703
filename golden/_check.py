"""Checking a golden-vector set: its manifest's schema, its tree and hashes, the set regenerated and
compared byte for byte, then every output re-evaluated by the OpenCL kernel."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

import ptm
from rtl_model import DatapathConfig

from ._hexfile import decode_hex

__all__ = ["check_golden", "config_from_manifest", "read_manifest", "schema_problems",
           "set_values", "tree_problems", "validate_manifest", "file_entry_problems"]


def read_manifest(directory) -> dict:
    """A set's manifest.json, or a PtmError naming the file and what is wrong with it."""
    path = Path(directory) / "manifest.json"
    try:
        m = json.loads(ptm.read_regular(path, "a manifest.json", label="the manifest"))
    except ValueError as e:
        raise ptm.PtmError(f"cannot read the manifest: {e}", file=str(path)) from None
    if not isinstance(m, dict) or not isinstance(m.get("config"), dict):
        raise ptm.PtmError("not a golden-set manifest (no config object)", file=str(path))
    return m


def config_from_manifest(d: dict) -> DatapathConfig:
    """The DatapathConfig a manifest records: give the whole manifest, or its ``config`` object."""
    if isinstance(d, dict) and isinstance(d.get("config"), dict):
        d = d["config"]
    return DatapathConfig.from_dict(d)


_HEX_META = {"role": str, "stage": str, "lane": int, "bits": int, "signed": bool, "format": str, "sha256": str}


def schema_problems(m, schema: dict) -> list[str]:
    """``m``'s violations of ``schema`` ({key: (type, check or None, what the check wants)}), each naming
    the field; a ``cases`` list is checked to hold contiguous cases adding up to ``vectors``."""
    if not isinstance(m, dict):
        return ["manifest.json: not a JSON object"]
    out = []
    for key, (kind, check, what) in schema.items():
        v = m.get(key)
        if not isinstance(v, kind) or (isinstance(v, bool) and kind is int):
            out.append(f"manifest field {key!r}: missing or not {what or kind.__name__}")
        elif check is not None and not check(v):
            out.append(f"manifest field {key!r}: {what}, got {str(v)[:60]!r}")
    cases, n = m.get("cases"), m.get("vectors")
    if "cases" in schema and isinstance(cases, list) and isinstance(n, int) and not isinstance(n, bool):
        first = 0
        for i, c in enumerate(cases):
            if not (isinstance(c, dict) and c.get("first") == first and isinstance(c.get("count"), int)
                    and not isinstance(c.get("count"), bool) and c["count"] > 0 and isinstance(c.get("kind"), str)):
                out.append(f"manifest field 'cases'[{i}]: needs kind, first = {first} and a positive count")
                break
            first += c["count"]
        else:
            if first != n:
                out.append(f"manifest field 'cases': the cases hold {first} vectors, 'vectors' says {n}")
    return out


_EVALUATION = {"tool": (str, lambda v: v.startswith("ptmsim"), "a ptmsim tool name"), "command": (str, None, ""),
               "seed": (int, lambda v: v >= 0, "a non-negative integer"),
               "count": (int, lambda v: 1 <= v <= 10**7, "an integer in 1..10000000"),
               "vectors": (int, lambda v: v >= 1, "a positive integer"), "datapath": (str, None, ""),
               "config_hash": (str, None, ""), "counts": (dict, None, ""), "thresholds_found": (dict, None, ""),
               "ptm": (dict, lambda v: isinstance(v.get("sha256"), str) and isinstance(v.get("name"), str)
                       and isinstance(v.get("synthetic"), bool), "an object with name, sha256 and synthetic"),
               "config": (dict, None, ""), "cases": (list, None, ""), "files": (dict, None, "")}


def validate_manifest(m) -> list[str]:
    """An evaluation set's manifest against its schema: every violation, each naming the field (empty: valid)."""
    out = schema_problems(m, _EVALUATION)
    if not isinstance(m, dict):
        return out
    cfg = m.get("config")
    if isinstance(cfg, dict):
        try:
            c = config_from_manifest(cfg)
            if m.get("config_hash") != c.config_hash():
                out.append(f"manifest field 'config_hash': {m.get('config_hash')!r} is not the config's "
                           f"{c.config_hash()!r}")
        except ptm.PtmError as e:
            out.append(f"manifest field 'config': {e}")
    files = m.get("files")
    if isinstance(files, dict):
        out += file_entry_problems(files, _HEX_META)
    return out


def file_entry_problems(files: dict, hex_fields: dict) -> list[str]:
    """The ``files`` object's violations: every entry an object with a sha256 (a hex file's with
    ``hex_fields`` too), every name a plain relative path inside the set (the checker opens no other)."""
    out = []
    for name, meta in files.items():
        parts = name.replace("\\", "/").split("/")
        if not name or "\0" in name or name.startswith("/") or any(x in ("", ".", "..") for x in parts):
            out.append(f"manifest field 'files'[{name[:60]!r}]: not a file inside the set's directory")
            continue
        if not isinstance(meta, dict) or not isinstance(meta.get("sha256"), str):
            out.append(f"manifest field 'files'[{name!r}]: needs an object with a sha256")
            continue
        if name.endswith(".hex"):
            for key, kind in hex_fields.items():
                v = meta.get(key)
                if not isinstance(v, kind) or (kind is int and isinstance(v, bool)):
                    out.append(f"manifest field 'files'[{name!r}][{key!r}]: missing or not {kind.__name__}")
    return out[:20]


def tree_problems(directory: Path, files: dict) -> list[str]:
    """A set's tree against its manifest's ``files`` (name -> {"sha256": ...}): every file missing,
    every file (or empty directory) anywhere not listed, every file whose sha256 differs."""
    listed = set(files)
    present = {p.relative_to(directory).as_posix() for p in directory.rglob("*")
               if not p.is_dir() or not any(p.iterdir())} - {"manifest.json", ptm.OUTPUT_MARKER}
    problems = [f"missing file: {name}" for name in sorted(listed - present)]
    problems += [f"extra file not in the manifest: {name}" for name in sorted(present - listed)]
    for name in sorted(listed & present):
        path = directory / name
        if path.is_symlink() or not path.is_file():  # a set's files are its own: nothing outside is opened
            problems.append(f"not a regular file of the set: {name}")
        elif hashlib.sha256(path.read_bytes()).hexdigest() != files[name].get("sha256"):
            problems.append(f"changed file (sha256 differs): {name}")
    return problems


def set_values(directory: Path, files: dict, stem: str):
    """One hex file of a set, by its stem, decoded with the width and signedness its manifest entry gives."""
    from ._hexfile import decode_hex

    meta = files[f"{stem}.hex"]
    return decode_hex((Path(directory) / f"{stem}.hex").read_bytes(), meta["bits"], meta["signed"])


def check_golden(directory: str | Path, use_kernel: bool = True, ptm_file: str | Path | None = None) -> list[str]:
    """Problems found (empty: the set is intact and regenerates to the same bytes).

    In order: the manifest against its schema; the tree (no file missing, none extra anywhere, every
    sha256); then the set regenerated from what the manifest records (config, seed, count, and the
    PTM by its content hash: ``ptm_file`` when the set was made from one) and compared file by file,
    byte for byte, manifest included; then, with ``use_kernel``, every vector's output re-evaluated by
    the OpenCL kernel, an engine independent of the one that made the set."""
    directory = Path(directory)
    manifest = read_manifest(directory)
    problems = validate_manifest(manifest)
    if problems:
        return problems
    problems = tree_problems(directory, manifest["files"])
    if problems:
        return problems
    problems = _headers_agree(directory, manifest)
    if problems:
        return problems
    problems = _regenerate_and_compare(directory, manifest, ptm_file)
    if problems or not use_kernel:
        return problems
    return _kernel_outputs(directory, manifest)


def _headers_agree(directory: Path, manifest: dict) -> list[str]:
    """Each hex file's header records the command, seed, datapath, config hash and vector count that
    made it; a manifest field that disagrees with them is named."""
    import re

    want = {"command": manifest["command"], "seed": str(manifest["seed"]), "datapath": manifest["datapath"],
            "config_hash": manifest["config_hash"], "vectors": str(manifest["vectors"])}
    for name in sorted(n for n in manifest["files"] if n.endswith(".hex")):
        head = (directory / name).read_bytes()[:4096].decode("utf-8", "replace").splitlines()[:3]
        got = {}
        if len(head) == 3 and head[1].startswith("// command: "):
            got["command"] = head[1][len("// command: "):]
            m = re.match(r"^// seed (\S+), datapath (\S+), config hash (\S+), (\S+) vectors$", head[2])
            if m:
                got.update(seed=m.group(1), datapath=m.group(2), config_hash=m.group(3), vectors=m.group(4))
        for key, value in want.items():
            if key in got and got[key] != value:
                return [f"manifest field {key!r} says {value[:80]!r}, but {name} (and its header) was made with "
                        f"{got[key][:80]!r}"]
            if key not in got:
                return [f"file {name}: its header does not record the {key} that made it"]
    return []


def _regenerate_and_compare(directory: Path, manifest: dict, ptm_file) -> list[str]:
    import tempfile

    from ._generate import build_vectors, ptm_digest, write_golden

    src = manifest["ptm"]
    if src["synthetic"]:
        p = None
    elif ptm_file is None:
        return [f"the set was made from the PTM {src['name']!r} (content sha256 {src['sha256'][:16]}...): give it "
                "with --ptm to regenerate the set and check it"]
    else:
        p = ptm.read_ptm(ptm_file)
        if ptm_digest(p) != src["sha256"]:
            return [f"{ptm_file} is not the PTM the set was made from ({src['name']!r}, content sha256 "
                    f"{src['sha256'][:16]}...)"]
    cfg = config_from_manifest(manifest["config"])
    vs, found = build_vectors(cfg, manifest["seed"], manifest["count"], p)
    with tempfile.TemporaryDirectory(prefix="ptmsim_golden_check_") as tmp:
        again = Path(tmp) / "set"
        write_golden(vs, again, manifest["seed"], manifest["command"], found, "stages.npz" in manifest["files"],
                     count=manifest["count"], source_ptm=src)
        fresh = json.loads((again / "manifest.json").read_text())
        problems = []
        for key in sorted(set(fresh) | set(manifest)):
            if key == "files":
                continue
            if fresh.get(key) != manifest.get(key):
                problems.append(f"manifest field {key!r}: the set's {str(manifest.get(key))[:80]!r} is not what its "
                                f"config, seed and count make ({str(fresh.get(key))[:80]!r})")
        differing = []
        for name in sorted(set(fresh["files"]) | set(manifest["files"])):
            a, b = manifest["files"].get(name), fresh["files"].get(name)
            if a is None or b is None:
                problems.append(f"file {name}: {'not made' if b is None else 'missing from the set'} when regenerated")
                continue
            for key in sorted(set(a) | set(b)):
                if key != "sha256" and a.get(key) != b.get(key):
                    problems.append(f"manifest field 'files'[{name!r}][{key!r}]: the set says {a.get(key)!r}, "
                                    f"regenerated {b.get(key)!r}")
            if (directory / name).read_bytes() != (again / name).read_bytes():
                differing.append(f"file {name}: its bytes differ from the regenerated set's"
                                 f"{_first_line_diff(directory / name, again / name)}")
        problems += differing[:5]
        if len(differing) > 5:
            problems.append(f"... and {len(differing) - 5} more files differ")
        return problems


def _first_line_diff(a: Path, b: Path) -> str:
    if a.suffix != ".hex":
        return ""
    la, lb = a.read_bytes().splitlines(), b.read_bytes().splitlines()
    for i, (x, y) in enumerate(zip(la, lb)):
        if x != y:
            return f" (first at line {i + 1}: {x[:60].decode(errors='replace')!r}, regenerated " \
                   f"{y[:60].decode(errors='replace')!r})"
    return f" ({len(la)} lines against {len(lb)})"


def _kernel_outputs(directory: Path, manifest: dict) -> list[str]:
    """Every vector's output from the OpenCL kernel against the exp_out files."""
    import kernels

    cfg = config_from_manifest(manifest["config"])
    src = np.load(directory / "source.npz")
    n = manifest["vectors"]
    files = {name[:-4]: decode_hex((directory / name).read_bytes(), meta["bits"], meta["signed"])
             for name, meta in manifest["files"].items() if name.endswith(".hex")
             and (name.startswith("in_") or name.startswith("exp_out"))}
    coeffs = np.stack([files[f"in_coeff_{i}"] for i in range(6)], axis=1).astype(np.uint8)
    rgb = np.stack([files[f"in_rgb_{i}"] for i in range(3)], axis=1).astype(np.uint8)
    starts = list(src["group_starts"]) + [n]
    for gi, (a, b) in enumerate(zip(starts[:-1], starts[1:])):
        k = b - a
        p = ptm.Ptm(coeffs[a:b].reshape(1, k, 6), rgb[a:b].reshape(1, k, 3), src["scale"][gi], src["bias"][gi])
        light = ((src["lu"][a:b].reshape(1, k), src["lv"][a:b].reshape(1, k)) if cfg.texel_light
                 else (float(src["lu"][gi]), float(src["lv"][gi])))
        expected_out = np.stack([files[f"exp_out_{i}"][a:b] for i in range(3)], axis=1)
        kimg = kernels.Session(p).evaluate(light, cfg)
        bad = np.flatnonzero(np.any(kimg.reshape(k, 3) != expected_out, axis=1))
        if bad.size:
            i = int(bad[0])
            return [f"vector {a + i}: stage out: files have {expected_out[i].tolist()}, the OpenCL kernel gives "
                    f"{kimg.reshape(k, 3)[i].tolist()}"]
    return []
