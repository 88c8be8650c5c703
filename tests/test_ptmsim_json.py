"""Every command that offers --json prints one whole JSON document, on a normal input and on the smallest
edge inputs (one texel, one light, a spec with no valid point); where it refuses, stdout holds nothing
and stderr one line (issue 32: `sweep --bench --json` once ended in a traceback)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import ptm
from ptmsim.cli import main
from tests.helpers import random_ptm


def _json(capsys, *argv: str, code: int = 0):
    """The command's exit status is ``code``; its stdout one JSON document (status 0) or empty (a refusal,
    with one line on stderr, no traceback)."""
    got = main(list(argv))
    out, err = capsys.readouterr()
    assert got == code, (argv, err)
    if code == 0:
        return json.loads(out)
    assert out == "" and err.startswith("ptmsim: error: ") and err.count("\n") == 1 and "Traceback" not in err, err
    return None


@pytest.fixture(scope="module")
def ptms(tmp_path_factory):
    d = tmp_path_factory.mktemp("json")
    rng = np.random.default_rng(4)
    files = {"one": d / "one.ptm", "small": d / "small.ptm"}
    ptm.write_ptm(random_ptm(rng, 1, 1), files["one"])  # one texel
    ptm.write_ptm(random_ptm(rng, 6, 5), files["small"])
    return files


@pytest.mark.parametrize("size", ["one", "small"])
def test_info(ptms, capsys, size):
    doc = _json(capsys, "info", str(ptms[size]), "--json")
    assert doc["width"] * doc["height"] == (1 if size == "one" else 30) and doc["layout"]


@pytest.mark.parametrize("size", ["one", "small"])
@pytest.mark.parametrize("preset", ["mmx", "vlsi-texel", "vlsi-lut"])
def test_datapath_show(ptms, capsys, size, preset):
    doc = _json(capsys, "datapath", "show", preset, "--ptm", str(ptms[size]), "--json")
    assert doc["datapath"] == preset and doc["wires"]


@pytest.mark.parametrize("size", ["one", "small"])
@pytest.mark.parametrize("lights", ["1", "3"])
def test_verify(ptms, capsys, size, lights):
    doc = _json(capsys, "verify", "--ptm", str(ptms[size]), "--lights", lights, "--datapath", "mmx", "vlsi-texel",
                "--json")
    assert len(doc["lights"]) == int(lights) and all(r["bit_exact"] for r in doc["datapaths"])


def test_golden_check(tmp_path, capsys):
    assert main(["golden", "generate", "--datapath", "mmx", "--count", "1", "--out", str(tmp_path / "g")]) == 0
    capsys.readouterr()
    doc = _json(capsys, "golden", "check", str(tmp_path / "g"), "--json")
    assert doc["ok"] and doc["problems"] == []
    (tmp_path / "g" / "stray.hex").write_text("00\n")
    assert main(["golden", "check", str(tmp_path / "g"), "--json"]) == 1  # a failed check is still one document
    doc = json.loads(capsys.readouterr().out)
    assert not doc["ok"] and any("stray.hex" in p for p in doc["problems"])
    _json(capsys, "golden", "check", str(tmp_path / "nothing"), "--json", code=1)


@pytest.mark.parametrize("sizes", [["8"], ["8", "16"]])
def test_bench(capsys, sizes):
    doc = _json(capsys, "bench", "--sizes", *sizes, "--seconds", "0.001", "--no-opencl", "--json")
    assert {f["size"] for f in doc["figures"]} == {int(s) for s in sizes}


@pytest.mark.slow
def test_bench_explain(capsys):
    doc = _json(capsys, "bench", "--explain", "probe", "--sizes", "8", "--seconds", "0.01", "--json")
    assert doc["engine"] == "probe"


NO_VALID_POINT = '''
base = "mmx"
[fields]
weight_bits = [8]
[[inputs]]
name = "tiny"
synthetic = { width = 16, height = 12, lights = 8, seed = 1 }
[lights]
kind = "random"
count = 2
'''


def test_sweep_bench_refuses_a_spec_with_no_valid_point_before_timing(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(NO_VALID_POINT)
    _json(capsys, "sweep", str(spec), "--bench", "--workers", "1", "--json", code=1)
    assert main(["sweep", str(spec), "--bench", "--workers", "1"]) == 1
    assert "no point of the spec makes a valid datapath" in capsys.readouterr().err
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o")]) == 1  # a plain run alike
    assert "no point of the spec makes a valid datapath" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.cluster
def test_sweep_bench_on_one_config_and_one_light(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(NO_VALID_POINT.replace('base = "mmx"\n[fields]\nweight_bits = [8]', 'base = "vlsi"\n[fields]\n'
                                           'weight_bits = [8]').replace("count = 2", "count = 1"))
    doc = _json(capsys, "sweep", str(spec), "--bench", "--workers", "1", "--json")
    assert doc["tasks"] == 1 and doc["in_process_tasks_per_s"] > 0 and doc["rounds"] == 3
    # one round's figures: the fraction, speedup and efficiency are those of the rates printed beside them
    assert doc["fraction_of_cpu_bound"] == pytest.approx(doc["cluster_tasks_per_s"] / doc["cpu_bound_tasks_per_s"])
    assert doc["speedup"] == pytest.approx(doc["cluster_tasks_per_s"] / doc["in_process_tasks_per_s"])
    assert doc["efficiency"] == pytest.approx(doc["speedup"] / doc["workers"])
    assert doc["cpu_bound_tasks_per_s"] == pytest.approx(doc["cores"] / (doc["cpu_ms_per_task"] / 1e3))


def test_bench_takes_the_engines_it_is_asked_for(capsys):
    """--engines: any subset by registry name, each with the probe it is measured against (issue 27)."""
    doc = _json(capsys, "bench", "--sizes", "8", "--seconds", "0.001", "--engines", "mmx16", "gain", "--json")
    names = {f["engine"] for f in doc["figures"]}
    assert names == {"numpy model mmx16", "opencl mmx16", "opencl mmx16 RGB PTM", "opencl roofline probe",
                     "opencl roofline probe (RGB PTM)", "numpy float64 diffuse gain", "numpy model gain stage",
                     "opencl gain stage", "opencl roofline probe (gain)"}
    for f in doc["figures"]:
        if f["roofline_probe"]:
            assert f["roofline_probe"] in names
    _json(capsys, "bench", "--sizes", "8", "--engines", "nonesuch", "--json", code=1)
