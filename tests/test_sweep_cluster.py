"""A sweep on a real Dask cluster: a `dask scheduler` and two `dask worker` processes on localhost.
The rows equal a single-process run; a worker killed mid-sweep does not change them; a client
killed mid-sweep leaves stored results that the rerun resumes from."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import sweep

pytestmark = [pytest.mark.cluster, pytest.mark.slow]

DASK = Path(sys.executable).parent / "dask"
SPEC = '''
base = "vlsi"
configs_per_task = 1
lights_per_task = 8
[fields]
weight_bits = [8, 9, 10, 11, 12, 13, 14, 16]
lum_round = ["TRN", "RND"]
[[inputs]]
name = "small"
synthetic = { width = 64, height = 48, lights = 20, seed = 1 }
[lights]
kind = "random"
count = 24
seed = 2
'''


def _wait_for(cond, seconds: float, what: str):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if cond():
            return
        time.sleep(0.1)
    pytest.fail(f"timed out after {seconds} s waiting for {what}")


@pytest.fixture()
def cluster(tmp_path):
    """(address, [worker processes]); everything is killed at the end."""
    sched_file = tmp_path / "scheduler.json"
    env = dict(os.environ, DASK_DISTRIBUTED__LOGGING__DISTRIBUTED="error")
    procs = [subprocess.Popen([str(DASK), "scheduler", "--scheduler-file", str(sched_file), "--port", "0",
                               "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)]
    _wait_for(sched_file.exists, 60, "the scheduler file")
    address = json.loads(sched_file.read_text())["address"]
    workers = [subprocess.Popen([str(DASK), "worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                                 "--name", f"w{i}"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
               for i in range(2)]
    procs += workers
    from distributed import Client

    with Client(address, timeout="30s") as c:
        c.wait_for_workers(2, timeout=60)
    yield address, workers
    for p in procs:
        if p.poll() is None:
            p.kill()
        p.wait()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    return sweep.run_sweep(sweep.parse_spec(SPEC), tmp_path_factory.mktemp("ref") / "out", in_process=True).rows


def test_rows_on_a_cluster_equal_a_single_process_run(cluster, reference, tmp_path):
    address, _ = cluster
    r = sweep.run_sweep(sweep.parse_spec(SPEC), tmp_path / "out", scheduler=address)
    assert r.tasks_run == r.tasks == 48 and r.rows == reference


def test_a_worker_killed_mid_sweep_changes_nothing(cluster, reference, tmp_path):
    address, workers = cluster
    killed = []

    def progress(stage, done, total):
        if stage == "tasks" and done == 3 and not killed:  # results are arriving: some tasks are in flight
            workers[0].send_signal(signal.SIGKILL)
            killed.append(done)

    r = sweep.run_sweep(sweep.parse_spec(SPEC), tmp_path / "out", scheduler=address, progress=progress)
    assert killed and workers[0].wait(10) == -signal.SIGKILL
    assert r.tasks_run == 48 and r.rows == reference


def test_a_killed_client_leaves_results_the_rerun_resumes(cluster, reference, tmp_path):
    address, _ = cluster
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC)
    out = tmp_path / "out"
    cmd = [str(Path(sys.executable).parent / "ptmsim"), "sweep", str(spec), "--out", str(out), "--scheduler", address]
    client = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    def stored_results() -> set[str]:  # a result still being written is a temporary, not a .json
        return {p.name for p in (out / "tasks").iterdir() if p.suffix == ".json"} if (out / "tasks").is_dir() else set()

    _wait_for(lambda: len(stored_results()) >= 5, 120, "five stored results")
    client.send_signal(signal.SIGKILL)
    client.wait()
    stored = stored_results()
    assert 5 <= len(stored) < 48, len(stored)
    assert not (out / "rows.json").exists()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert f"{48 - len(stored)} of 48 tasks run, {len(stored)} resumed" in r.stdout and r.stderr == ""
    assert json.loads((out / "rows.json").read_text())["rows"] == reference
