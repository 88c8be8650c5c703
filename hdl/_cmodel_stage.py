"""The C reference models of the stages after the evaluator (hdl/cmodel/stage_<name>.c,
docs/cmodel.md, "The stages"): one C file per stage, each written from its section of the docs, each
proved on the stage's golden sets through ctypes.

The interface every stage's model shares (C99, ``int64_t`` throughout):

    int ptm_<name>_wires(const int64_t *params, const int64_t *in, const int64_t *table, int64_t *out);

- ``params``: the stage config's fields as integers, in the order ``hdl._cmodel_<name>.c_params(cfg)``
  gives them (the C file's header comment lists them);
- ``in``: one vector's inputs, the set's files in `stage_io`'s order (the wires the stage does not
  compute: its per-PTM and frame registers and its ``in``/``in_*`` wires, lanes in order);
- ``table``: the vector's ROM (a table stage's case, ``pow_table_NNN``), NULL for a stage without one;
- ``out``: every wire the stage computes, in the wire table's order, lanes flattened; a signed wire's
  value is negative where it is negative.
It returns how many values it wrote, or -1 for params it does not accept.
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np

import ptm
from golden import decode_hex
from rtl_model.stage import stage_of

__all__ = ["STAGE_C_MODELS", "StageCModel", "stage_io", "stage_c_source"]

CMODEL_DIR = Path(__file__).resolve().parent / "cmodel"
#: The stages with a C model, by stage name (the file hdl/cmodel/stage_<name>.c).
STAGE_C_MODELS = ("mip", "gain", "specular", "normals")
#: Files of a table stage's set that are the ROM's, not a vector's.
_TABLE_WIRES = ("pow_table", "table_case")


def stage_c_source(name: str) -> Path:
    return CMODEL_DIR / f"stage_{name}.c"


def stage_io(directory) -> tuple[list[str], list[str], dict]:
    """(input stems, output stems, manifest) of the stage set in ``directory``: outputs are the texel
    wires the stage computes in its wire table's order, inputs every other vector file (registers and
    ``in``/``in_*`` wires) in the same order, the set's wires the table does not list (an ``in_*`` the stage
    reads) first; each lane by lane."""
    directory = Path(directory)
    manifest = json.loads((directory / "manifest.json").read_text())
    stage = stage_of(manifest["datapath"])
    if stage is None:
        raise ptm.PtmError(f"{directory}: {manifest['datapath']} is not a stage's set")
    cfg = stage.config_from_dict(manifest["config"])
    order = {w.stage: (k, w) for k, w in enumerate(stage.wires(cfg))}
    files = [(n[:-4], m) for n, m in manifest["files"].items() if n.endswith(".hex") and m["wire"] not in _TABLE_WIRES]

    def key(item):
        stem, meta = item
        k = order.get(meta["wire"], (-1, None))[0]
        return (k, meta["wire"], meta.get("lane", 0))

    outputs, inputs = [], []
    for stem, meta in sorted(files, key=key):
        w = order.get(meta["wire"], (None, None))[1]
        read = meta["wire"] == "in" or meta["wire"].startswith("in_")  # the stage's inputs, not "index"
        computed = w is not None and w.when == "texel" and not read
        (outputs if computed else inputs).append(stem)
    return inputs, outputs, manifest


class StageCModel:
    """A stage's C model built as a shared library in ``work`` (gcc or cc; a PtmError naming what is
    missing or what the compiler said)."""

    def __init__(self, name: str, work, source: str | None = None):
        """``source``: another text of the stage's C file (a mutant), compiled instead."""
        if name not in STAGE_C_MODELS:
            raise ptm.PtmError(f"no C model for the {name} stage (there are: {', '.join(STAGE_C_MODELS)})")
        compiler = shutil.which("gcc") or shutil.which("cc")
        if compiler is None:
            raise ptm.PtmError("the C model needs a C compiler (gcc or cc) on PATH")
        self.name = name
        self.params = importlib.import_module(f"hdl._cmodel_{name}").c_params
        text = stage_c_source(name).read_text() if source is None else source
        digest = hashlib.sha256(text.encode()).hexdigest()[:12]
        work = Path(work)
        lib = work / f"libstage_{name}_{digest}.so"
        if not lib.exists():
            work.mkdir(parents=True, exist_ok=True)
            src = work / f"stage_{name}_{digest}.c"
            src.write_text(text)
            r = subprocess.run([compiler, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC",
                                "-o", str(lib), str(src), "-lm"], capture_output=True, text=True)
            if r.returncode != 0:
                raise ptm.PtmError(f"{compiler} could not build the {name} C model: "
                                   f"{(r.stderr or r.stdout).strip()[-800:]}")
        self.fn = getattr(ctypes.CDLL(str(lib)), f"ptm_{name}_wires")
        p64 = ctypes.POINTER(ctypes.c_int64)
        self.fn.argtypes = [p64, p64, p64, p64]
        self.fn.restype = ctypes.c_int

    def run_set(self, directory) -> dict[str, np.ndarray]:
        """Every output file's values (stem -> int64 per vector) for the set in ``directory``, computed
        from its input files (and its ROM tables, case by case)."""
        directory = Path(directory)
        inputs, outputs, manifest = stage_io(directory)
        stage = stage_of(manifest["datapath"])
        cfg = stage.config_from_dict(manifest["config"])
        files = manifest["files"]

        def read(stem):
            meta = files[f"{stem}.hex"]
            return decode_hex((directory / f"{stem}.hex").read_bytes(), meta["bits"], meta["signed"]).astype(np.int64)

        params = np.ascontiguousarray(self.params(cfg), np.int64)
        n = manifest["vectors"]
        x = np.ascontiguousarray(np.stack([read(s) for s in inputs], axis=1) if inputs else np.zeros((n, 0)), np.int64)
        cases = read("table_case") if "table_case.hex" in files else None
        tables: dict[int, np.ndarray] = {}
        out = np.zeros((n, len(outputs)), np.int64)
        buf = np.zeros(max(64, 2 * len(outputs)), np.int64)
        p64 = ctypes.POINTER(ctypes.c_int64)
        pp, pb = params.ctypes.data_as(p64), buf.ctypes.data_as(p64)
        for i in range(n):
            table = None
            if cases is not None:
                c = int(cases[i])
                if c not in tables:
                    tables[c] = np.ascontiguousarray(read(f"pow_table_{c:03d}"), np.int64)
                table = tables[c].ctypes.data_as(p64)
            got = self.fn(pp, x[i].ctypes.data_as(p64), table, pb)
            if got != len(outputs):
                raise ptm.PtmError(f"the {self.name} C model wrote {got} values for vector {i} of {directory}, "
                                   f"not {len(outputs)} ({', '.join(outputs)})")
            out[i] = buf[: len(outputs)]
        return {stem: out[:, k] for k, stem in enumerate(outputs)}

    def check_set(self, directory) -> dict[str, int]:
        """Mismatching vectors per output file of the set (empty: the model equals every file), each
        file compared at its own bits (a signed file holds the value's low bits, as the model's
        negative values give them)."""
        directory = Path(directory)
        manifest = json.loads((Path(directory) / "manifest.json").read_text())
        got = self.run_set(directory)
        bad = {}
        for stem, values in got.items():
            meta = manifest["files"][f"{stem}.hex"]
            want = decode_hex((directory / f"{stem}.hex").read_bytes(), meta["bits"], meta["signed"]).astype(np.int64)
            n = int(np.count_nonzero(values != want))
            if n:
                bad[stem] = n
        return bad
