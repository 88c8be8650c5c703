"""Running a sweep: inputs prepared once on the client, tasks mapped over Dask distributed (a
LocalCluster by default, or a scheduler the user started), each result stored atomically as it
arrives, rows assembled in the spec's order whatever order the tasks finished in.
"""

from __future__ import annotations

import contextlib
import dataclasses
import enum
import io
import json
import logging
import os
import time
from pathlib import Path

import numpy as np

import ptm
import rtl_model
from ._render import pareto_png, render_index
from ._spec import Spec, expand_configs, light_list
from ._tasks import Task, input_digest, make_tasks, run_task

__all__ = ["SweepResult", "prepare_inputs", "run_sweep", "bench_sweep"]


@dataclasses.dataclass(frozen=True)
class SweepResult:
    rows: list[dict]
    skipped: list[dict]
    tasks: int
    tasks_run: int
    out: Path | None


def prepare_inputs(spec: Spec, progress=None) -> list[tuple[str, ptm.Ptm]]:
    """(name, PTM) per input: files read, captures and the synthetic capture fitted, here once."""
    out = []
    for k, inp in enumerate(spec.inputs):
        if progress:
            progress("inputs", k, len(spec.inputs))
        if inp.kind == "ptm":
            p = ptm.read_ptm(inp.path)
        elif inp.kind == "capture":
            p = ptm.fit_ptm(ptm.load_capture(inp.path), inp.params["ptm_kind"])
        else:
            q = inp.params
            capture, _ = ptm.synth_capture(q["width"], q["height"], q["lights"], seed=q["seed"])
            p = ptm.fit_ptm(capture, q["ptm_kind"])
        out.append((inp.name, p))
    if progress:
        progress("inputs", len(spec.inputs), len(spec.inputs))
    return out


class _Store:
    """DIR/tasks/<key>.json, one per finished task, each written atomically."""

    def __init__(self, out: Path, spec: Spec, force: bool):
        self.dir = out / "tasks"
        resume = ptm.claim_directory(out, "sweep", {"spec": spec.digest()}, force=force)
        self.dir.mkdir(exist_ok=True)
        self.resumed = resume

    def load(self, key: str) -> dict | None:
        try:
            r = json.loads((self.dir / f"{key}.json").read_text())
        except (OSError, ValueError):
            return None  # missing or damaged: run it (again)
        return r if isinstance(r, dict) and r.get("key") == key else None

    def save(self, result: dict) -> None:
        ptm.atomic_write_bytes(self.dir / f"{result['key']}.json", json.dumps(result).encode())


def _quiet_cluster(workers: int):
    from distributed import LocalCluster

    # One single-threaded worker process per core: the tasks are numpy and OpenCL work that holds
    # the GIL for long stretches, and each worker keeps its own OpenCL context.
    # dashboard_address=None still binds the scheduler's HTTP server to :8787, and a second cluster on
    # the machine then warns that the port is taken: ":0" takes any free port.
    # Each worker's PoCL gets its share of the cores (POCL_MAX_PTHREAD_COUNT, read when a worker first
    # builds a kernel): with PoCL's default, one thread per core in every worker, 2 workers ran 4 threads
    # on 2 cores and reached 64% of the 2-core ceiling (docs/sweep.md).
    share = str(max(1, (os.cpu_count() or 1) // max(1, workers)))
    env = {"POCL_MAX_PTHREAD_COUNT": os.environ.get("POCL_MAX_PTHREAD_COUNT", share)}
    return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                        silence_logs=logging.ERROR, env=env)


@contextlib.contextmanager
def _client(scheduler: str | None, workers: int | None):
    from distributed import Client

    logging.getLogger("distributed").setLevel(logging.ERROR)
    if scheduler:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as e:
            raise ptm.PtmError(f"cannot reach the Dask scheduler at {scheduler}: {e}", field="--scheduler") from None
        with client:
            yield client
        return
    with _quiet_cluster(workers or os.cpu_count() or 1) as cluster, Client(cluster) as client:
        yield client


def _execute(tasks: list[Task], inputs, scheduler, workers, in_process, on_result) -> None:
    if in_process:
        for t in tasks:
            on_result(run_task(t, inputs[t.input_index][1] if t.input_index >= 0 else None))
        return
    from distributed import as_completed

    with _client(scheduler, workers) as client:
        # Inputs travel to every worker once; tasks carry a reference, not the arrays.
        needed = sorted({t.input_index for t in tasks if t.input_index >= 0})
        data = {k: client.scatter(inputs[k][1], broadcast=True, hash=False) for k in needed}
        futures = [client.submit(run_task, t, data[t.input_index] if t.input_index >= 0 else None, pure=False,
                                 retries=3) for t in tasks]
        for fut in as_completed(futures):
            on_result(fut.result())


def _merge(results: list[dict]) -> dict:
    """Summed statistics of one config over its light batches, or its first refusal."""
    for r in results:
        if "refused" in r:
            return {"refused": r["refused"]}
    hist = np.sum([r["hist"] for r in results], axis=0).astype(int).tolist()
    return {"count": sum(r["count"] for r in results), "max_abs": max(r["max_abs"] for r in results),
            "sum": sum(r["sum"] for r in results), "sum_sq": sum(r["sum_sq"] for r in results),
            "exact": sum(r["exact"] for r in results), "hist": hist}


def _config_columns(cfg) -> dict:
    """Every field but the name, as plain values: modes by name, formats as s4.12, float formats as their
    --set text (e5m10,ftz)."""
    def plain(v):
        if isinstance(v, enum.Enum):
            return v.name
        if isinstance(v, rtl_model.FloatFormat):
            return rtl_model.float_format_spec(v)
        return str(v) if isinstance(v, rtl_model.Format) else v

    return {f.name: plain(getattr(cfg, f.name)) for f in dataclasses.fields(cfg) if f.name != "name"}


def _bits(cfg) -> int:
    """The per-texel wires' bits x lanes: an architecture's, or the shader datapath's (inputs excluded)."""
    if isinstance(cfg, rtl_model.shader.ShaderConfig):
        return rtl_model.STAGES["shader"].bits(cfg)
    return rtl_model.datapath_bits(cfg)


def _row(spec: Spec, cfg, inp_name: str, digest: str, n_lights: int, merged: dict, area: dict | None) -> dict:
    row = {"config": cfg.name, "config_hash": cfg.config_hash(), "bits": _bits(cfg),
           "input": inp_name, "input_digest": digest, "lights": n_lights, **_config_columns(cfg)}
    if "refused" in merged:
        row["refused"] = merged["refused"]
        return row
    n = merged["count"]
    mse = merged["sum_sq"] / n
    stats = {"max_abs": merged["max_abs"], "mean": merged["sum"] / n, "rms": float(np.sqrt(mse)),
             "exact": merged["exact"] / n, "psnr_db": None if mse == 0 else float(10 * np.log10(255.0**2 / mse)),
             "hist": merged["hist"]}
    row["count"] = n
    row.update({m: stats[m] for m in spec.metrics if m in stats})
    if "area" in spec.metrics:
        row["area_ge"] = None if area is None else area.get("area_ge")
        if area is not None and "refused" in area:
            row["area_refused"] = area["refused"]
    row["refused"] = None
    return row


def _assemble(spec, configs, inputs, digests, lights, tasks, results) -> list[dict]:
    by_config_input: dict[tuple[int, int], list[dict]] = {}
    area: dict[int, dict] = {}
    for t in tasks:  # in task order, so merges never depend on arrival order (they are integer sums anyway)
        res = results[t.key]["results"]
        for i, r in zip(t.config_indices, res):
            if t.kind == "area":
                area[i] = r
            else:
                by_config_input.setdefault((i, t.input_index), []).append(r)
    rows = []
    for i, cfg in enumerate(configs):
        for k, (name, _) in enumerate(inputs):
            rows.append(_row(spec, cfg, name, digests[k], len(lights), _merge(by_config_input[(i, k)]), area.get(i)))
    return rows


def _write_table(rows: list[dict], out: Path) -> None:
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    cols = list(dict.fromkeys(k for r in rows for k in r))
    table = pa.table({c: [r.get(c) for r in rows] for c in cols})
    buf = pa.BufferOutputStream()
    pq.write_table(table, buf)
    ptm.atomic_write_bytes(out / "rows.parquet", buf.getvalue().to_pybytes())
    # CSV has no lists: the histogram goes in as JSON text
    flat = pa.table({c: [json.dumps(r.get(c)) if isinstance(r.get(c), list) else r.get(c) for r in rows]
                     for c in cols})
    sink = io.BytesIO()
    pacsv.write_csv(flat, sink)
    ptm.atomic_write_bytes(out / "rows.csv", sink.getvalue())


def valid_configs(spec: Spec) -> tuple[list, list[dict]]:
    """The spec's valid configs and the points skipped as invalid; refused, naming the first reasons,
    when no point is valid (a run and a benchmark alike, before anything is timed or written)."""
    configs, skipped = expand_configs(spec)
    if not configs:
        raise ptm.PtmError("no point of the spec makes a valid datapath: "
                           + "; ".join(f"{s['config']}: {s['reason']}" for s in skipped[:3]), file=spec.source)
    return configs, skipped


def run_sweep(spec: Spec, out: str | os.PathLike | None, *, scheduler: str | None = None, workers: int | None = None,
              in_process: bool = False, force: bool = False, progress=None) -> SweepResult:
    """Run ``spec``; with ``out``, results are stored in it as they arrive (a rerun resumes) and
    the rows, plot and index written at the end. ``progress(stage, done, total)``."""
    configs, skipped = valid_configs(spec)
    lights = light_list(spec.lights)
    out = Path(out) if out is not None else None
    store = _Store(out, spec, force) if out is not None else None
    inputs = prepare_inputs(spec, progress)
    digests = [input_digest(p) for _, p in inputs]
    tasks = make_tasks(configs, digests, lights, spec.configs_per_task, spec.lights_per_task, "area" in spec.metrics)
    results = {}
    if store is not None:
        for t in tasks:
            r = store.load(t.key)
            if r is not None:
                results[t.key] = r
    todo = [t for t in tasks if t.key not in results]
    done = len(tasks) - len(todo)
    if progress:
        progress("tasks", done, len(tasks))

    def on_result(r: dict) -> None:
        nonlocal done
        results[r["key"]] = r
        if store is not None:
            store.save(r)
        done += 1
        if progress:
            progress("tasks", done, len(tasks))

    if todo:
        _execute(todo, inputs, scheduler, workers, in_process, on_result)
    rows = _assemble(spec, configs, inputs, digests, lights, tasks, results)
    if out is not None:
        data = {"tool": "ptmsim 0.1.0", "spec_file": Path(spec.source).name, "spec": spec.canonical(),
                "spec_digest": spec.digest(),
                "configs": len(configs), "inputs": [n for n, _ in inputs], "lights": len(lights),
                "tasks": len(tasks), "skipped": skipped, "rows": rows}
        ptm.atomic_write_bytes(out / "rows.json", (json.dumps(data, indent=1) + "\n").encode())
        _write_table(rows, out)
        ptm.atomic_write_bytes(out / "pareto.png", pareto_png(data))
        ptm.atomic_write_bytes(out / "index.md", render_index(data).encode())
    return SweepResult(rows, skipped, len(tasks), len(todo), out)


def _noop(x):
    return x


def bench_sweep(spec: Spec, workers: int = 2, progress=None) -> dict:
    """Tasks per second of the spec's study tasks in this process and on a ``workers``-worker
    LocalCluster, in steady state: this process and every worker run every task once to warm up (OpenCL
    contexts, kernel builds, the input resident on each worker), then three rounds, each of three passes in this process
    and three on the cluster (submitted together), every figure the median round's; the scaling
    efficiency, the CPU-bound ceiling, and the scheduler's overhead per task, from no-op tasks."""
    from distributed import Client, wait

    configs, _ = valid_configs(spec)
    lights = light_list(spec.lights)
    inputs = prepare_inputs(spec, progress)
    digests = [input_digest(p) for _, p in inputs]
    tasks = make_tasks(configs, digests, lights, spec.configs_per_task, spec.lights_per_task, False)

    passes, rounds = 3, 3

    def in_process(n):
        for _ in range(n):
            for t in tasks:
                run_task(t, inputs[t.input_index][1])

    def timed(fn):
        """The wall time of ``passes`` passes, and the CPU time of this process in them (every thread,
        PoCL's included)."""
        t0, c0 = time.perf_counter(), time.process_time()
        fn(passes)
        return time.perf_counter() - t0, time.process_time() - c0

    with _quiet_cluster(workers) as cluster, Client(cluster) as client:
        data = {k: client.scatter(p, broadcast=True, hash=False) for k, (_, p) in enumerate(inputs)}

        def on_cluster(n):
            # the passes submitted at once, as a sweep's tasks are: a pass waited for on its own ends with one
            # worker idle behind the other's last task (6 tasks on 2 workers), which a sweep of many tasks
            # does not have
            wait([client.submit(run_task, t, data[t.input_index], pure=False) for _ in range(n) for t in tasks])

        in_process(1)
        # every task once on every worker: a worker builds the kernels of the configs it is given, and a timed
        # pass that handed one a task it had not run before timed a kernel build (0.2 s each here)
        wait([client.submit(run_task, t, data[t.input_index], pure=False, workers=[w])
              for w in client.scheduler_info()["workers"] for t in tasks])
        # In-process and cluster side by side, round after round, each figure the median over rounds: this
        # machine's speed drifts by 1.5x between runs (69 and 99 ms of CPU per task minutes apart), so a
        # ceiling from one moment and a cluster rate from another compared two machines.
        measured = []
        for _ in range(rounds):
            local, cpu = timed(in_process)
            distributed, _ = timed(on_cluster)
            measured.append((local, cpu, distributed))
        n_noop = 400
        t0 = time.perf_counter()
        wait([client.submit(_noop, i, pure=False) for i in range(n_noop)])
        overhead = (time.perf_counter() - t0) / n_noop
    n = passes * len(tasks)
    cores = os.cpu_count() or 1
    # The in-process run already uses more than one core (PoCL runs each kernel on every core), so
    # the honest ceiling for any scheduler here is the machine's cores over the CPU time of a task. Every
    # figure is the median round's (by its fraction of that ceiling), so they agree with one another.
    local, cpu, distributed = sorted(measured, key=lambda m: (n / m[2]) / (cores * n / m[1]))[len(measured) // 2]
    in_proc_rate, cluster_rate, cpu_per_task = n / local, n / distributed, cpu / n
    ceiling = cores / cpu_per_task
    fraction, speedup = cluster_rate / ceiling, cluster_rate / in_proc_rate
    return {"tasks": len(tasks), "in_process_tasks_per_s": in_proc_rate,
            "in_process_cores_used": cpu_per_task * in_proc_rate, "cluster_tasks_per_s": cluster_rate,
            "workers": workers, "cores": cores, "speedup": speedup, "efficiency": speedup / workers, "cpu_ms_per_task": 1e3 * cpu_per_task,
            "cpu_bound_tasks_per_s": ceiling, "fraction_of_cpu_bound": fraction, "rounds": rounds,
            "overhead_ms_per_task": 1e3 * overhead}
