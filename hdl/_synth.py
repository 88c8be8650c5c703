"""Synthesised cost of a generated datapath, with Yosys.

The generic flow is ``synth -top TOP`` (Yosys's internal gate library: $_AND_, $_XOR_, $_MUX_,
flip-flops ...) and ``stat -tech cmos``, whose transistor estimate is the area figure; a gate
equivalent (GE) is a 2-input NAND, 4 transistors. Each stage is a module of its own, so the figure
splits into the stages' logic and the top's registers (pipeline, delay lines, frame registers). The
FPGA flow is ``synth_ice40 -dsp``: LUT4s, carries, flip-flops and SB_MAC16 DSPs.

Results are cached by the sha256 of (the SystemVerilog, the flow, Yosys's version, this module's result
version) under
``$PTMSIM_CACHE`` (default ``~/.cache/ptmsim``)/synth, so a sweep never synthesises a design twice.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import subprocess
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import ptm

from ._design import Design
from ._tools import cache_root, yosys

__all__ = ["synthesise", "synthesise_many", "yosys_version", "FLOWS", "BackgroundSynthesis"]

FLOWS = {
    "generic": "synth -top {top}; tee -q -o {stat} stat -json -tech cmos",
    "ice40": "synth_ice40 -dsp -top {top}; tee -q -o {stat} stat -json",
}
_TRANSISTORS_PER_GE = 4
#: Part of the cache key: bump it whenever what is parsed or stored changes.
_RESULT_VERSION = 3  # 3: stat -json, submodule instances not counted as cells


def yosys_version() -> str:
    out = subprocess.run([yosys(), "-V"], capture_output=True, text=True, check=True).stdout
    return out.strip().splitlines()[0]


def _work_root() -> Path:
    """Where Yosys's work directories go: under the cache (on a disk YoWASP can see), made if missing."""
    root = _cache_dir().parent / "yosys-work"
    root.mkdir(parents=True, exist_ok=True)
    return root


def _cache_dir() -> Path:
    return cache_root() / "synth"


def _parse(text: str) -> dict:
    """Per module of Yosys's ``stat -json``: its own cells by type (submodule instances left out: an
    instance is not a cell), their count, and its own transistor estimate.

    Two layouts are read, both tested (tests/data/yosys_stat_*.json): Yosys 0.23 reports each module's
    own transistors (the top's ends in ``+``: its stage instances are not counted), Yosys 0.71 reports
    a module with submodules including theirs (the top's figure equals the design's). So where a
    module's figure equals the design total and it has submodules, theirs are subtracted."""
    try:
        doc = json.loads(_without_hierarchy_listing(text))
        raw = {name.lstrip("\\"): m for name, m in doc["modules"].items()}
        design_total = _transistors(doc.get("design", {}).get("estimated_num_transistors"))
    except (ValueError, KeyError, AttributeError, TypeError) as e:
        raise ptm.PtmError(f"Yosys's stat -json output is not as expected ({type(e).__name__}: {e})") from None
    modules = {}
    for name, m in raw.items():
        by_type = {t: int(n) for t, n in m.get("num_cells_by_type", {}).items()}
        subs = {t: n for t, n in by_type.items() if t.lstrip("\\") in raw}
        own = {t: n for t, n in by_type.items() if t not in subs}
        modules[name] = {"cells": sum(own.values()), "cells_by_type": own,
                         "transistors": _transistors(m.get("estimated_num_transistors")), "subs": subs}
    # 0.71's layout: every module with submodules counts theirs (a unit inside the top too, as the
    # palette lookup's): its own figure is its total less its instances' totals
    inclusive = {name: m["transistors"] for name, m in modules.items()}
    if any(m["subs"] and m["transistors"] is not None and m["transistors"] == design_total for m in modules.values()):
        for m in modules.values():
            if m["subs"] and m["transistors"] is not None:
                m["transistors"] -= sum(n * (inclusive[t.lstrip("\\")] or 0) for t, n in m["subs"].items())
    for m in modules.values():
        del m["subs"]
    return modules


def _without_hierarchy_listing(text: str) -> str:
    """Yosys 0.23's stat -json writes, for a design more than one level deep, its hierarchy as text lines
    (``name  count``) between ``modules`` and ``design``, which is no JSON: those lines dropped."""
    try:
        json.loads(text)
        return text
    except ValueError:
        return "\n".join(ln for ln in text.splitlines() if not re.fullmatch(r"\s*[\w$\\.]+\s+\d+\s*", ln))


def _transistors(value) -> int | None:
    """``"2592+"`` (some cells not in the cmos table), ``"2336"`` or a number; None when absent."""
    if value is None:
        return None
    return int(str(value).rstrip("+"))


def _flip_flops(cells: dict) -> int:
    return sum(n for t, n in cells.items() if "DFF" in t.upper())


def synthesise(design: Design, flow: str = "generic", cache: bool = True, nice: int = 0) -> dict:
    """The synthesised cost of ``design``: totals, and per stage (logic) plus the top's registers; ``nice``:
    run Yosys at that lower priority (through ``nice``, where there is one)."""
    if flow not in FLOWS:
        raise ptm.PtmError(f"unknown synthesis flow {flow!r}; choose one of {', '.join(FLOWS)}")
    command = yosys()
    version = yosys_version()
    key = hashlib.sha256("\0".join([design.sv, FLOWS[flow], version, str(_RESULT_VERSION)]).encode()).hexdigest()
    path = _cache_dir() / f"{key}.json"
    cached = read_cached(path) if cache else None
    if cached is not None:
        return cached
    # Relative names in the work directory: YoWASP's Yosys sees the directory it runs in, not /tmp.
    with tempfile.TemporaryDirectory(prefix="ptmsim_yosys_", dir=_work_root()) as tmp:
        src = Path(tmp) / f"{design.top}.sv"
        src.write_text(design.sv)
        stat = Path(tmp) / "stat.json"
        script = f"read_verilog -sv {src.name}; " + FLOWS[flow].format(top=design.top, stat=stat.name)
        t0 = time.perf_counter()
        niced = ["nice", "-n", str(nice)] if nice and shutil.which("nice") else []
        r = subprocess.run(niced + [command, "-q", "-p", script], capture_output=True, text=True, cwd=tmp)
        seconds = time.perf_counter() - t0
        if r.returncode != 0:
            raise ptm.PtmError(f"yosys failed on {design.top} ({flow} flow): {(r.stderr or r.stdout).strip()[-400:]}")
        modules = _parse(stat.read_text())
    top = modules.get(design.top, {"cells": 0, "cells_by_type": {}, "transistors": 0})
    prefix = design.top + "__"
    stages = {name[len(prefix):]: m for name, m in modules.items() if name.startswith(prefix)}
    total_cells = dict(top["cells_by_type"])
    for m in stages.values():
        for t, n in m["cells_by_type"].items():
            total_cells[t] = total_cells.get(t, 0) + n
    result = {"flow": flow, "script": FLOWS[flow].format(top=design.top, stat="stat.json"), "yosys": version,
              "seconds": seconds, "top": design.top, "config_hash": design.cfg.config_hash(),
              "cells": sum(total_cells.values()), "cells_by_type": total_cells,
              "flip_flops": _flip_flops(total_cells),
              "registers": {"cells": top["cells"], "flip_flops": _flip_flops(top["cells_by_type"]),
                            "transistors": top["transistors"]},
              "stages": {name: {"cells": m["cells"], "transistors": m["transistors"]} for name, m in stages.items()}}
    if flow == "generic":
        transistors = (top["transistors"] or 0) + sum(m["transistors"] or 0 for m in stages.values())
        result.update(transistors=transistors, gate_equivalents=transistors / _TRANSISTORS_PER_GE)
    else:
        c = total_cells
        result.update(luts=c.get("SB_LUT4", 0), carries=c.get("SB_CARRY", 0), dsps=c.get("SB_MAC16", 0))
    if cache:
        write_cached(path, result)
    return result


def read_cached(path: Path) -> dict | None:
    """A cached result, or None when there is none or it is damaged (then it is made again)."""
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def write_cached(path: Path, result: dict) -> None:
    """Store a result atomically: a concurrent reader sees the whole file or none."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp_path = path.with_suffix(f".{os.getpid()}.tmp")
    tmp_path.write_text(json.dumps(result))
    os.replace(tmp_path, path)


def synthesise_many(designs: list[Design], flow: str = "generic", progress=None) -> list[dict]:
    """`synthesise` on every design, one Yosys process per core; ``progress()`` after each."""
    def one(d):
        r = synthesise(d, flow)
        if progress:
            progress()
        return r

    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        return list(pool.map(one, designs))


class BackgroundSynthesis:
    """Designs synthesised one at a time at low priority (nice 10) while the caller does other work (a
    report's single-threaded sections leave a core idle): the results land in the cache, where the
    caller's own `synthesise` calls find them. `finish` waits for the synthesis running and drops the
    ones not started, which the caller's calls then do on every core. A background failure is not
    raised: the caller's own call of that design meets it again and reports it."""

    NICE = 10

    def __init__(self, jobs: list[tuple[Design, str]]):
        self.queued = len(jobs)
        self._pool = ThreadPoolExecutor(max_workers=1)
        self._futures = [self._pool.submit(synthesise, d, flow, True, self.NICE) for d, flow in jobs]

    def finish(self) -> int:
        """Stop taking designs; wait for the one running; the number synthesised (or found cached)."""
        for f in self._futures:
            f.cancel()
        self._pool.shutdown(wait=True)
        return sum(1 for f in self._futures if not f.cancelled() and f.exception() is None)
