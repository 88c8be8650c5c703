"""Every numeric argument has a documented finite range, every float spelling is a number, contradictory
options are refused, and no library warning is printed raw."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import ptm
from ptmsim.cli import main
from tests.helpers import random_ptm


@pytest.fixture
def ptm_file(tmp_path):
    f = tmp_path / "p.ptm"
    ptm.write_ptm(random_ptm(np.random.default_rng(0), 4, 5), f, "LRGB")
    return f


def _cli(capsys, *argv):
    try:
        code = main(list(argv))
    except SystemExit as e:  # argparse's refusals
        code = e.code
    cap = capsys.readouterr()
    return code, cap.out, cap.err


@pytest.mark.parametrize("argv, text", [
    (["bench", "--seconds", "nan"], "--seconds"), (["bench", "--seconds", "inf"], "--seconds"),
    (["bench", "--seconds", "1e308"], "0.001..60"), (["bench", "--sizes", "0"], "8..8192"),
    (["synth", "-o", "x", "--lights", "1000000"], "6..1000"), (["synth", "-o", "x", "--seed", "-1"], "0..9223"),
    (["synth", "-o", "x", "--size", "100000", "10"], "8..8192"),
    (["golden", "generate", "--out", "x", "--count", str(10**12)], "1..10000000"),
    (["golden", "generate", "--out", "x", "--seed", "-1"], "--seed"),
    (["report", "--seed", "-1"], "--seed"), (["verify", "--lights", "0"], "1..1000"),
    (["fit", "c.lp", "-o", "x.ptm", "--quality", "0"], "1..100"),
    (["--max-texels", "0", "info", "x.ptm"], "--max-texels"),
])
def test_out_of_range_arguments_are_refused_with_their_range(capsys, argv, text):
    code, out, err = _cli(capsys, *argv)
    assert code == 2 and text in err and "Traceback" not in err


def test_every_float_spelling_is_a_number(ptm_file, tmp_path, capsys):
    for spelling in ("-1e-3", "-0.001", "-.001", "-1E-03", "1e-3"):
        code, out, err = _cli(capsys, "relight", str(ptm_file), "--light", spelling, "0", "-o", str(tmp_path / "x.png"))
        assert code == 0, (spelling, err)
        assert "(-0.001, 0)" in out or "(0.001, 0)" in out


def test_lights_beyond_the_accepted_range_are_refused_everywhere(ptm_file, tmp_path, capsys):
    for engine in ("reference", "model", "opencl"):
        extra = [] if engine == "reference" else ["--datapath", "mmx16"]
        code, _, err = _cli(capsys, "relight", str(ptm_file), "--light", "1e153", "0", "--engine", engine, *extra,
                            "-o", str(tmp_path / "x.png"))
        assert code == 2 and "--light" in err
    with pytest.raises(ptm.PtmError, match="at most 1000"):
        ptm.relight(random_ptm(np.random.default_rng(0), 2, 2), (1e154, 0.0))
    # the seed's extrapolation, |l| up to 10 and beyond, is accepted, without a warning
    code, _, err = _cli(capsys, "relight", str(ptm_file), "--light", "10", "-10", "-o", str(tmp_path / "x.png"))
    assert code == 0 and err == ""


def test_the_reference_engine_refuses_datapath_options(ptm_file, tmp_path, capsys):
    code, _, err = _cli(capsys, "relight", str(ptm_file), "--light", "0", "0", "--datapath", "mmx",
                        "-o", str(tmp_path / "x.png"))
    assert code == 1 and "--datapath configures a datapath engine" in err
    assert not (tmp_path / "x.png").exists()


def test_a_library_warning_is_one_line_of_ours(capsys, monkeypatch):
    import warnings

    from ptmsim.commands import datapath

    def warns(a):
        warnings.warn("something\ndeep inside", RuntimeWarning)
        return 0

    monkeypatch.setattr(datapath, "run_list", warns)
    code, _, err = _cli(capsys, "datapath", "list")
    assert code == 0 and err == "ptmsim: warning: RuntimeWarning: something\n"


def test_no_domain_room_draws_progress(tmp_path):
    from tests.helpers import REPO

    for room in ("ptm", "rtl_model", "kernels", "golden", "hdl", "reports"):
        for f in (REPO / room).rglob("*.py"):
            assert "tqdm" not in f.read_text(), f"{f} imports tqdm: rooms take a progress callback"


def test_progress_only_on_a_terminal_and_warnings_on_stderr(tmp_path):
    import subprocess
    import sys

    from tests.helpers import REPO

    env = {"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"}
    r = subprocess.run([sys.executable, "-m", "ptmsim", "synth", "--size", "32", "24", "--lights", "8", "-o",
                        str(tmp_path / "cap")], capture_output=True, text=True, env=env)
    r = subprocess.run([sys.executable, "-m", "ptmsim", "fit", str(tmp_path / "cap" / "capture.lp"), "-o",
                        str(tmp_path / "x.ptm")], capture_output=True, text=True, env=env)
    assert r.returncode == 0 and "\r" not in r.stderr and r.stderr == "" and r.stdout.startswith("wrote ")
    r = subprocess.run([sys.executable, "-m", "ptmsim", "golden", "generate", "--datapath", "mmx", "--count", "50",
                        "--out", str(tmp_path / "g")], capture_output=True, text=True, env=env)
    assert r.returncode == 0 and "vectors/s" in r.stdout and "thresholds not reachable" not in r.stdout
    assert r.stderr.startswith("ptmsim: warning: thresholds not reachable") and "\r" not in r.stderr


def test_json_on_info_datapath_show_and_verify(ptm_file, capsys):
    import json

    code, out, _ = _cli(capsys, "info", str(ptm_file), "--json")
    doc = json.loads(out)
    assert code == 0 and doc["format"] == "PTM_FORMAT_LRGB" and (doc["width"], doc["height"]) == (5, 4)
    assert sum(part["bytes"] for part in doc["layout"]) == doc["file_bytes"] - doc["header_bytes"]
    code, out, _ = _cli(capsys, "datapath", "show", "mmx-wide", "--json", "--ptm", str(ptm_file))
    doc = json.loads(out)
    assert code == 0 and doc["arch"] == "mmx-wide" and doc["wires"][0]["stage"] == "weight_shift"
    assert doc["bound"]["lsb"] >= 1
    code, out, _ = _cli(capsys, "verify", "--ptm", str(ptm_file), "--lights", "3", "--datapath", "vlsi", "mmx",
                        "--json")
    doc = json.loads(out)
    assert code == 0 and [r["datapath"] for r in doc["datapaths"]] == ["vlsi", "mmx"]
    assert all(r["bit_exact"] and r["errors"]["count"] == 3 * 4 * 5 * 3 for r in doc["datapaths"])


def test_an_lp_file_with_a_byte_order_mark_reads(tmp_path):
    f = tmp_path / "bom.lp"
    f.write_bytes("\ufeff2\nimg0.png 0 0 1\nimg1.png 0.5 0 0.8\n".encode("utf-8"))
    ls = ptm.read_lp(f)
    assert len(ls) == 2 and ls.paths == ("img0.png", "img1.png")
    f.write_bytes("\ufeff2\nimg0.png 0 0 1\nimg1.png 0,5 0 0.8\n".encode("utf-8"))
    with pytest.raises(ptm.PtmError) as e:
        ptm.read_lp(f)
    assert (e.value.file, e.value.line, e.value.field) == (str(f), 3, "light")


def test_help_and_refusal_give_one_range(tmp_path, capsys):
    """synth's help said 2..8192 and its refusal 8..8192 (issue 33): one range, from ptm.SYNTH_SIZES."""
    lo, hi = ptm.SYNTH_SIZES
    with pytest.raises(SystemExit):
        main(["synth", "--help"])
    assert f"each side {lo}..{hi}" in capsys.readouterr().out
    with pytest.raises(SystemExit) as e:
        main(["synth", "-o", str(tmp_path / "s"), "--size", str(lo - 1), "9"])
    assert e.value.code == 2 and f"not an integer in {lo}..{hi}" in capsys.readouterr().err


@pytest.mark.parametrize("value", ["nan", "-1", "1.5", "0", "", " 5", "1" * 30])
def test_a_bad_max_texels_variable_is_refused_as_the_option_is(monkeypatch, capsys, value, ptm_file):
    monkeypatch.setenv("PTMSIM_MAX_TEXELS", value)
    code, _, err = _cli(capsys, "info", str(ptm_file))
    assert code == 1 and err.startswith("ptmsim: error: PTMSIM_MAX_TEXELS: ") and err.count("\n") == 1


def test_a_huge_light_vector_is_normalised_without_a_warning(tmp_path, capsys):
    """(0, 0, 1e300) is overhead: once refused as "cannot be normalised" with a RuntimeWarning printed."""
    lights = ptm.parse_lp("6\na 0 0 1e300\nb 0.1 0 1\nc 0 0.1 1\nd .1 .1 1\ne -.1 0 1\nf 0 -.1 1\n")
    assert np.allclose(lights.directions[0], [0, 0, 1])
    lp = tmp_path / "l.lp"
    lp.write_text("6\n0 0 1e300\n1e-310 0 0\n0 1e300 1e300\n.1 .1 1\n-.1 0 1\n0 -.1 1\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.allclose(ptm.read_lp(lp).directions[2], [0, np.sqrt(0.5), np.sqrt(0.5)])
