"""`ptmsim sweep`: a precision study you define (TOML spec), resumable, on Dask distributed."""

from __future__ import annotations

import json
from pathlib import Path

import ptm

from .._args import BARS, EXIT_OK, bounded_int, force_arg

NAME = "sweep"
HELP = "a precision study you define (TOML spec), resumable, on Dask distributed"
DESCRIPTION = ("Evaluate every config of SPEC.toml's design space (a grid or a seeded random sample over datapath "
               'fields) on its inputs (PTM files, captures to fit, the synthetic capture) under its lights, against the '
               'float64 reference. Tasks (a batch of configs x one input x a batch of lights) run on a Dask LocalCluster'
               ' of --workers processes, or on the cluster at --scheduler. Each finished task is stored in DIR at once, '
               'so the same command after a kill resumes. Writes rows.parquet, rows.csv and rows.json (one row per '
               'config and input), pareto.png and index.md. docs/sweep.md describes the spec; examples/sweep-small.toml '
               'is one.')


def add_arguments(s) -> None:
    s.add_argument("spec", metavar="SPEC.toml", help="the sweep specification")
    s.add_argument("--out", metavar="DIR", help="output folder (needed unless --bench)")
    where = s.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="a running Dask scheduler, e.g. tcp://host:8786 (started with `dask scheduler`, "
                            "workers with `dask worker ADDRESS`)")
    where.add_argument("--workers", type=bounded_int("--workers", 1, 256), default=None, metavar="N",
                       help="LocalCluster worker processes, 1..256 (default: one per core)")
    where.add_argument("--in-process", action="store_true", help="no Dask: run every task in this process")
    s.add_argument("--bench", action="store_true",
                   help="instead of writing results: tasks per second in this process and on a 2-worker "
                        "LocalCluster (scaling efficiency), and the scheduler's overhead per task")
    s.add_argument("--json", action="store_true", help="with --bench, print the figures as JSON")
    force_arg(s)


def run(a) -> int:
    import reports
    import sweep

    spec = sweep.load_spec(a.spec)
    if a.bench:
        if a.scheduler or a.in_process or a.out:
            raise ptm.PtmError("--bench measures this machine: it takes no --out, --scheduler or --in-process")
        workers = a.workers or 2
        r = sweep.bench_sweep(spec, workers=workers, progress=BARS)
        r["machine"] = reports.machine_name()
        if a.json:
            print(json.dumps(r, indent=2))
            return EXIT_OK
        print(f"machine: {r['machine']}")
        print(f"{r['tasks']} tasks in this process: {r['in_process_tasks_per_s']:.2f} tasks/s (baseline; "
              f"{r['cpu_ms_per_task']:.1f} ms CPU per task, {r['in_process_cores_used']:.2f} cores busy)")
        print(f"{r['tasks']} tasks on a {workers}-worker LocalCluster: {r['cluster_tasks_per_s']:.2f} tasks/s, "
              f"{r['speedup']:.2f}x the baseline, scaling efficiency {100 * r['efficiency']:.0f}%")
        print(f"CPU-bound ceiling on {r['cores']} cores: {r['cpu_bound_tasks_per_s']:.2f} tasks/s; the cluster "
              f"reaches {100 * r['fraction_of_cpu_bound']:.0f}% of it")
        print(f"scheduler overhead: {r['overhead_ms_per_task']:.2f} ms per task (no-op tasks)")
        return EXIT_OK
    if not a.out:
        raise ptm.PtmError("give --out DIR for the results (or --bench to measure)")
    ptm.refuse_inputs_inside(Path(a.out), [a.spec] + [i.path for i in spec.inputs])
    result = sweep.run_sweep(spec, a.out, scheduler=a.scheduler, workers=a.workers, in_process=a.in_process,
                             force=a.force, progress=BARS)
    refused = sum(1 for r in result.rows if r.get("refused"))
    print(f"{len(result.rows)} rows ({refused} refused), {len(result.skipped)} points skipped as invalid; "
          f"{result.tasks_run} of {result.tasks} tasks run"
          + (f", {result.tasks - result.tasks_run} resumed from {a.out}" if result.tasks_run < result.tasks else ""))
    print(f"wrote {Path(a.out) / 'index.md'}")
    return EXIT_OK
