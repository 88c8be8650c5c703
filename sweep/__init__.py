"""sweep: precision studies the user defines, as a map over (config batch x input x light batch)
on Dask distributed, resumable; the report's precision sweep evaluates through the same function.

Imports `ptm`, `rtl_model`, `kernels` (and `hdl` for area); docs/sweep.md describes the spec.
"""

from ._run import SweepResult, bench_sweep, prepare_inputs, run_sweep
from ._spec import METRICS, InputSpec, LightSpec, Spec, SpecError, expand_configs, light_list, load_spec, parse_spec, \
    study_lights
from ._tasks import Task, input_digest, make_tasks, run_task

__all__ = ["SweepResult", "bench_sweep", "prepare_inputs", "run_sweep",
           "METRICS", "InputSpec", "LightSpec", "Spec", "SpecError", "expand_configs", "light_list", "load_spec",
           "parse_spec", "study_lights",
           "Task", "input_digest", "make_tasks", "run_task"]
