"""Running a sweep: rows against an independent computation, resuming, outputs, refusals, and the
same rows from a LocalCluster as from this process."""

from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest

import ptm
import rtl_model
import sweep
from ptmsim.cli import main

SPEC = '''
base = "vlsi"
configs_per_task = 2
lights_per_task = 5
metrics = ["max_abs", "mean", "rms", "exact", "psnr_db", "hist"]
[fields]
weight_bits = [8, 12]
lum_frac_bits = [0, 4]
product_bits = [14, 18]
[[inputs]]
name = "tiny"
synthetic = { width = 24, height = 18, lights = 20, seed = 3 }
[lights]
kind = "random"
count = 12
seed = 5
radius = 1.2
'''


@pytest.fixture(scope="module")
def spec():
    return sweep.parse_spec(SPEC)


@pytest.fixture(scope="module")
def in_process(spec, tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "run"
    return sweep.run_sweep(spec, out, in_process=True)


def test_rows_are_the_numpy_models_statistics(spec, in_process):
    """The tasks ran on the OpenCL study kernel; the expectation is the numpy model and the float
    reference, image by image."""
    (name, p), = sweep.prepare_inputs(spec)
    lights = sweep.light_list(spec.lights)
    configs, skipped = sweep.expand_configs(spec)
    assert [r["config"] for r in in_process.rows] == [c.name for c in configs]
    assert [s["config"] for s in skipped] == ["weight_bits=8,lum_frac_bits=0,product_bits=18",
                                              "weight_bits=8,lum_frac_bits=4,product_bits=18"]
    for cfg, row in zip(configs, in_process.rows):
        err = np.concatenate([(rtl_model.evaluate(p, l, cfg).astype(int) - ptm.relight(p, l).image).ravel()
                              for l in lights])
        assert row["count"] == err.size and row["max_abs"] == np.abs(err).max()
        assert row["mean"] == err.sum() / err.size and row["exact"] == np.mean(err == 0)
        assert row["rms"] == pytest.approx(np.sqrt(np.mean(err.astype(float) ** 2)), rel=1e-12)
        assert sum(row["hist"]) == err.size and row["input"] == name and row["lights"] == 12
        assert row["weight_bits"] == cfg.weight_bits and row["lum_round"] == cfg.lum_round.name


def test_outputs_agree_with_the_rows(in_process):
    out = in_process.out
    data = json.loads((out / "rows.json").read_text())
    assert data["rows"] == in_process.rows and data["skipped"] == in_process.skipped
    table = pq.read_table(out / "rows.parquet").to_pylist()
    assert [r["config"] for r in table] == [r["config"] for r in in_process.rows]
    assert table[0]["hist"] == in_process.rows[0]["hist"] and table[0]["rms"] == in_process.rows[0]["rms"]
    csv = (out / "rows.csv").read_text().splitlines()
    assert len(csv) == 1 + len(in_process.rows) and csv[0].startswith('"config","config_hash","bits"')
    index = (out / "index.md").read_text()
    assert "Pareto front on bits and rms" in index and "weight_bits=8,lum_frac_bits=0,product_bits=18" in index
    assert (out / "pareto.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_rerun_resumes_and_a_lost_or_damaged_result_is_recomputed(spec, in_process, tmp_path):
    import shutil

    out = tmp_path / "copy"
    shutil.copytree(in_process.out, out)
    again = sweep.run_sweep(spec, out, in_process=True)
    assert again.tasks_run == 0 and again.rows == in_process.rows
    files = sorted((out / "tasks").iterdir())
    files[0].unlink()
    files[1].write_text('{"key": "truncat')
    again = sweep.run_sweep(spec, out, in_process=True)
    assert again.tasks_run == 2 and again.rows == in_process.rows


def test_a_directory_that_is_not_this_sweep_is_refused(spec, in_process, tmp_path):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    with pytest.raises(ptm.PtmError, match="not an output of ptmsim sweep"):
        sweep.run_sweep(spec, foreign, in_process=True)
    assert (foreign / "notes.txt").read_text() == "keep me"
    other = sweep.parse_spec(SPEC.replace("[8, 12]", "[8, 10]"))
    with pytest.raises(ptm.PtmError, match="another job"):
        sweep.run_sweep(other, in_process.out, in_process=True)
    r = sweep.run_sweep(other, foreign, in_process=True, force=True)
    assert not (foreign / "notes.txt").exists() and r.tasks_run == r.tasks


def test_a_config_an_input_refuses_is_a_row_with_the_reason(tmp_path, rng):
    p = ptm.Ptm(rng.integers(0, 256, (4, 5, 6), dtype=np.uint8), rng.integers(0, 256, (4, 5, 3), dtype=np.uint8),
                np.ones(6), np.array([0, 0, 0, 0, 0, 300]))  # mmx16 needs every bias in a byte
    ptm.write_ptm(p, tmp_path / "wide_bias.ptm")
    spec = sweep.parse_spec("base = 'mmx16'\n[[inputs]]\nptm = 'wide_bias.ptm'\n[lights]\nkind = 'random'\ncount = 3",
                            base_dir=tmp_path)
    r = sweep.run_sweep(spec, tmp_path / "out", in_process=True)
    assert len(r.rows) == 1 and "bias in 0..255" in r.rows[0]["refused"] and "max_abs" not in r.rows[0]
    assert "Refused on this input (1)" in (tmp_path / "out" / "index.md").read_text()


def test_area_is_the_synthesised_gate_count(tmp_path):
    import hdl

    spec = sweep.parse_spec("base = 'vlsi'\nmetrics = ['max_abs', 'rms', 'area']\n[[inputs]]\n"
                            "synthetic = {width = 16, height = 12, lights = 12}\n[lights]\nkind = 'random'\ncount = 2")
    r = sweep.run_sweep(spec, tmp_path / "out", in_process=True)
    want = hdl.synthesise(hdl.generate(rtl_model.preset("vlsi")))["gate_equivalents"]
    assert r.rows[0]["area_ge"] == want
    assert "Pareto front on area (GE) and rms" in (tmp_path / "out" / "index.md").read_text()


def test_a_local_cluster_gives_the_same_rows(spec, in_process, tmp_path):
    r = sweep.run_sweep(spec, tmp_path / "cluster", workers=2)
    assert r.tasks_run == r.tasks and r.rows == in_process.rows
    assert (tmp_path / "cluster" / "rows.parquet").read_bytes() == (in_process.out / "rows.parquet").read_bytes()


def test_the_command_line(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--in-process"]) == 0
    out = capsys.readouterr().out
    assert "6 rows (0 refused), 2 points skipped as invalid; 9 of 9 tasks run" in out
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--in-process"]) == 0
    assert "0 of 9 tasks run, 9 resumed from" in capsys.readouterr().out
    assert main(["sweep", str(spec)]) == 1
    assert "give --out DIR" in capsys.readouterr().err


@pytest.mark.slow
def test_the_shipped_small_example_runs(tmp_path):
    """examples/sweep-small.toml, as the README runs it (in this process here, to keep the suite quick)."""
    from tests.helpers import REPO, require_real_capture

    r = sweep.run_sweep(sweep.load_spec(REPO / "examples" / "sweep-small.toml"), tmp_path / "o", in_process=True)
    assert len(r.rows) == 24 and not r.skipped and all(row["refused"] is None for row in r.rows)
    require_real_capture()  # sweep-wide.toml reads the real capture beside the clone
    wide = sweep.load_spec(REPO / "examples" / "sweep-wide.toml")  # parses; its run is the user's
    configs, skipped = sweep.expand_configs(wide)
    assert len(configs) + len(skipped) == 600


@pytest.mark.parametrize("metrics", [["exact"], ["psnr_db"], ["mean", "hist"], ["hist"]])
def test_any_set_of_metrics_renders(tmp_path, metrics):
    """The front and plot take the first error metric the spec measures (once: KeyError 'max_abs' with
    metrics = ["exact"]); with none but the histogram there is no front, and the index says so."""
    text = SPEC.replace('metrics = ["max_abs", "mean", "rms", "exact", "psnr_db", "hist"]', f"metrics = {metrics}")
    result = sweep.run_sweep(sweep.parse_spec(text), tmp_path / "out", in_process=True)
    index = (tmp_path / "out" / "index.md").read_text()
    assert result.rows and (tmp_path / "out" / "pareto.png").stat().st_size > 0
    if metrics == ["hist"]:
        assert "No Pareto front" in index
    else:
        assert f"Pareto front on bits and {metrics[0]}" in index


@pytest.mark.cluster
def test_two_local_clusters_at_once_warn_nothing():
    """A sweep's cluster beside another on the machine (another sweep, a user's Dask): no port warning."""
    import warnings

    from sweep._run import _quiet_cluster

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with _quiet_cluster(1) as a, _quiet_cluster(1) as b:
            assert a.scheduler_address != b.scheduler_address
