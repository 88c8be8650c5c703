"""Tasks: a batch of configs on one input under one batch of lights, or the synthesised area of a
batch of configs. A task is a plain picklable value with a content key, and `run_task` a plain
function, so that the same code runs in this process, on a LocalCluster or on a remote worker.

A worker keeps each input resident: the PTM arrives once (scattered by the client) and its study
(`engines.Study`: an OpenCL session, or the numpy model where the worker has no device, the same
statistics bit for bit) is made on first use and kept for every later task on that input.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json

import engines
import ptm
from rtl_model import DatapathConfig, ErrorStats

__all__ = ["Task", "make_tasks", "run_task", "input_digest"]


@dataclasses.dataclass(frozen=True)
class Task:
    key: str
    kind: str  # "study" or "area"
    input_index: int  # -1 for area tasks
    input_digest: str
    config_indices: tuple[int, ...]
    configs: tuple[DatapathConfig, ...]
    light_batch: int
    lights: tuple[tuple[float, float], ...]


def input_digest(p: ptm.Ptm) -> str:
    """The content of a PTM (bytes, scale and bias exactly), so a changed file is never taken for done."""
    h = hashlib.sha256()
    for a in (p.coeffs, p.rgb, p.scale.astype("<f8"), p.bias.astype("<i8")):
        if a is not None:
            h.update(str(a.shape).encode())
            h.update(a.tobytes())
    return h.hexdigest()[:16]


def _key(*parts) -> str:
    return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()[:24]


def make_tasks(configs: list[DatapathConfig], digests: list[str], lights: list[tuple[float, float]],
               configs_per_task: int, lights_per_task: int, area: bool) -> list[Task]:
    """Every (config batch x input x light batch), in that order, then the area batches."""
    tasks = []
    batches = [list(range(i, min(i + configs_per_task, len(configs)))) for i in range(0, len(configs), configs_per_task)]
    light_batches = [tuple(lights[i:i + lights_per_task]) for i in range(0, len(lights), lights_per_task)]
    for idx in batches:
        hashes = [configs[i].config_hash() for i in idx]
        for k, digest in enumerate(digests):
            for b, lb in enumerate(light_batches):
                tasks.append(Task(_key("study", hashes, digest, lb), "study", k, digest, tuple(idx),
                                  tuple(configs[i] for i in idx), b, lb))
        if area:
            tasks.append(Task(_key("area", hashes), "area", -1, "", tuple(idx), tuple(configs[i] for i in idx), 0, ()))
    return tasks


#: Per worker process: input digest -> the input's resident study (the PTM, its OpenCL session or None).
_RESIDENT: dict[str, engines.Study] = {}


def _study(digest: str, p: ptm.Ptm) -> engines.Study:
    if digest not in _RESIDENT:
        _RESIDENT[digest] = engines.Study(p)
    return _RESIDENT[digest]


def _total(stats: list[ErrorStats]) -> dict:
    total = stats[0]
    for s in stats[1:]:
        total = total + s
    return {"count": total.count, "max_abs": total.max_abs, "sum": total.sum, "sum_sq": total.sum_sq,
            "exact": total.exact, "hist": list(total.hist)}


def run_task(task: Task, p: ptm.Ptm | None = None) -> dict:
    """The task's result as plain JSON: per config, summed statistics (integers, so merging light
    batches is exact and order-free) or the refusal; for area tasks, gate equivalents."""
    if task.kind == "area":
        import hdl

        results = []
        for cfg in task.configs:
            try:
                results.append({"area_ge": float(hdl.synthesise(hdl.generate(cfg))["gate_equivalents"])})
            except ptm.PtmError as e:
                results.append({"refused": f"synthesis: {e}"})
        return {"key": task.key, "kind": "area", "results": results}
    study = _study(task.input_digest, p)
    per_config = study.configs(task.configs, list(task.lights))
    results = [{"refused": r} if isinstance(r, str) else _total(r) for r in per_config]
    return {"key": task.key, "kind": "study", "engine": "opencl" if study.engine == "opencl" else "numpy",
            "results": results}
