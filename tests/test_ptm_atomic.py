"""Outputs never destroy what ptmsim did not write, survive a kill, get normal permissions, and name
the user's path when the disk is full."""

from __future__ import annotations

import errno
import json
import os
import signal
import stat
import subprocess
import sys
import time

import numpy as np
import pytest

import ptm
from ptmsim.cli import main
from tests.helpers import random_ptm


def _cli(capsys, *argv):
    code = main(list(argv))
    cap = capsys.readouterr()
    return code, cap.out, cap.err


# -- 8, 9: a directory output replaces only its own kind ---------------------------------------------
@pytest.mark.parametrize("command", [
    ["synth", "--size", "16", "12", "--lights", "6", "-o"],
    ["golden", "generate", "--datapath", "vlsi", "--count", "50", "--out"],
    ["hdl", "generate", "--datapath", "mmx", "-o"],
])
def test_a_directory_that_is_not_ours_is_refused(tmp_path, capsys, command):
    d = tmp_path / "mine"
    d.mkdir()
    (d / "thesis.tex").write_text("years of work")
    code, out, err = _cli(capsys, *command, str(d))
    assert code == 1 and "is not an output of ptmsim" in err and "--force" in err and str(d) in err
    assert (d / "thesis.tex").read_text() == "years of work" and sorted(p.name for p in d.iterdir()) == ["thesis.tex"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]  # no temporary left beside it
    assert _cli(capsys, *command, str(d), "--force")[0] == 0
    assert not (d / "thesis.tex").exists() and (d / ptm.OUTPUT_MARKER).exists()
    assert _cli(capsys, *command, str(d))[0] == 0  # a previous output of the same command is replaced


def test_another_commands_output_is_refused_and_an_empty_directory_is_used(tmp_path, capsys):
    d = tmp_path / "out"
    d.mkdir()
    assert _cli(capsys, "hdl", "generate", "--datapath", "mmx", "-o", str(d))[0] == 0  # empty: fine
    code, _, err = _cli(capsys, "synth", "--size", "16", "12", "--lights", "6", "-o", str(d))
    assert code == 1 and "not an output of ptmsim synth" in err
    assert (d / "ptm_mmx.sv").exists()


def test_a_regular_file_is_never_replaced_by_a_directory(tmp_path, capsys):
    f = tmp_path / "notes.txt"
    f.write_text("keep")
    code, _, err = _cli(capsys, "synth", "--size", "16", "12", "--lights", "6", "-o", str(f))
    assert code == 1 and "is not a directory" in err
    assert f.read_text() == "keep" and sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


# -- 10: temporaries of killed runs are cleaned ------------------------------------------------------
def test_stale_temporaries_of_dead_processes_are_removed_and_live_ones_kept(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()
    stale_dir = tmp_path / f".cap.ptmsim-{dead}-abcd.tmp"
    stale_dir.mkdir()
    (stale_dir / "x.png").write_bytes(b"half")
    stale_file = tmp_path / f".out.png.ptmsim-{dead}-ef01.tmp"
    stale_file.write_bytes(b"half")
    live = tmp_path / f".cap.ptmsim-{os.getppid()}-9999.tmp"  # a running process's (our parent)
    live.mkdir()
    ptm.write_capture(ptm.synth_capture(16, 12, 6, 0)[0], tmp_path / "cap")
    ptm.write_png(np.zeros((2, 2, 3), np.uint8), tmp_path / "out.png")
    assert not stale_dir.exists() and not stale_file.exists() and live.exists()


@pytest.mark.slow
def test_a_killed_run_leaves_no_more_than_its_temporary_and_the_next_run_cleans_it(tmp_path):
    out = tmp_path / "set"
    env = dict(os.environ, PYTHONPATH=os.getcwd())
    proc = subprocess.Popen([sys.executable, "-m", "ptmsim", "golden", "generate", "--datapath", "vlsi",
                             "--count", "3000000", "--out", str(out)], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not any(p.name.endswith(".tmp") for p in tmp_path.iterdir()):
        time.sleep(0.05)
    time.sleep(0.5)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    left = [p.name for p in tmp_path.iterdir()]
    assert not out.exists() and len(left) == 1 and left[0].startswith(f".set.ptmsim-{proc.pid}-"), left
    assert main(["golden", "generate", "--datapath", "vlsi", "--count", "50", "--out", str(out)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["set"]


# -- 11: permissions as a plain write gives them ----------------------------------------------------
def test_outputs_get_the_permissions_a_plain_write_gives(tmp_path):
    old = os.umask(0o022)
    try:
        ptm.write_png(np.zeros((2, 2, 3), np.uint8), tmp_path / "a.png")
        assert stat.S_IMODE((tmp_path / "a.png").stat().st_mode) == 0o644
        (tmp_path / "b.png").write_bytes(b"")
        os.chmod(tmp_path / "b.png", 0o640)
        ptm.write_png(np.zeros((2, 2, 3), np.uint8), tmp_path / "b.png")
        assert stat.S_IMODE((tmp_path / "b.png").stat().st_mode) == 0o640  # an overwritten file keeps its mode
        ptm.write_capture(ptm.synth_capture(16, 12, 6, 0)[0], tmp_path / "cap")
        assert stat.S_IMODE((tmp_path / "cap").stat().st_mode) == 0o755
        assert stat.S_IMODE((tmp_path / "cap" / "capture.lp").stat().st_mode) == 0o644
    finally:
        os.umask(old)


# -- 12: every message names the user's path ------------------------------------------------------
def test_a_full_disk_names_the_output(tmp_path, capsys, monkeypatch):
    p = random_ptm(np.random.default_rng(0), 4, 4)
    ptm.write_ptm(p, tmp_path / "p.ptm", "LRGB")

    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", full)
    code, _, err = _cli(capsys, "relight", str(tmp_path / "p.ptm"), "--light", "0", "0", "-o", str(tmp_path / "x.png"))
    assert code == 1 and str(tmp_path / "x.png") in err and "no space left" in err
    assert sorted(q.name for q in tmp_path.iterdir()) == ["p.ptm"]


def test_a_file_output_at_a_directory_names_it(tmp_path, capsys):
    p = random_ptm(np.random.default_rng(0), 4, 4)
    ptm.write_ptm(p, tmp_path / "p.ptm", "LRGB")
    (tmp_path / "d").mkdir()
    code, _, err = _cli(capsys, "relight", str(tmp_path / "p.ptm"), "--light", "0", "0", "-o", str(tmp_path / "d"))
    assert code == 1 and f"{tmp_path / 'd'}: is a directory" in err and ".tmp" not in err


def test_fit_with_too_few_lights_names_the_capture(tmp_path, capsys):
    lp = ptm.write_capture(ptm.synth_capture(16, 12, 6, 0)[0], tmp_path / "cap")
    text = lp.read_text().splitlines()
    lp.write_text("\n".join([str(len(text[1:5]))] + text[1:5]) + "\n")  # 4 lights
    code, _, err = _cli(capsys, "fit", str(lp), "-o", str(tmp_path / "x.ptm"))
    assert code == 1 and str(lp) in err and "at least 6" in err


# -- issue 33: reruns keep what the user added; the final swap judges the target again ----------------
def _output(directory, files=("a.txt",)):
    with ptm.atomic_directory(directory, "test") as tmp:
        for name in files:
            (tmp / name).write_text(name)


def test_a_rerun_refuses_to_delete_files_the_user_added(tmp_path):
    d = tmp_path / "out"
    _output(d)
    (d / "notes.md").write_text("mine")
    with pytest.raises(ptm.PtmError, match=r"holds 1 files it did not write \(notes.md\)"):
        _output(d)
    assert (d / "notes.md").read_text() == "mine"
    with ptm.atomic_directory(d, "test", force=True) as tmp:
        (tmp / "b.txt").write_text("b")
    assert sorted(p.name for p in d.iterdir() if p.name != ptm.OUTPUT_MARKER) == ["b.txt"]
    _output(d)  # only its own files: replaced without --force
    marker = json.loads((d / ptm.OUTPUT_MARKER).read_text())
    assert marker["files"] == ["a.txt"] and marker["command"] == "test"


def test_an_earlier_output_without_a_file_list_is_still_replaceable(tmp_path):
    d = tmp_path / "old"
    d.mkdir()
    (d / ptm.OUTPUT_MARKER).write_text(json.dumps({"command": "test", "tool": "ptmsim"}))
    (d / "x.txt").write_text("x")
    _output(d)
    assert (d / "a.txt").exists() and not (d / "x.txt").exists()


def test_a_directory_that_appears_during_the_run_is_never_replaced(tmp_path):
    d = tmp_path / "race"
    with pytest.raises(ptm.PtmError, match="appeared or changed during the run"):
        with ptm.atomic_directory(d, "test") as tmp:
            (tmp / "a.txt").write_text("ours")
            d.mkdir()  # someone else makes it, and puts a file there, while the run works
            (d / "theirs.txt").write_text("theirs")
    assert (d / "theirs.txt").read_text() == "theirs" and not (d / "a.txt").exists()
    assert [p for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temporary left


def test_a_user_file_added_to_an_earlier_output_during_the_run_is_kept(tmp_path):
    d = tmp_path / "race2"
    _output(d)
    with pytest.raises(ptm.PtmError, match="did not write"):
        with ptm.atomic_directory(d, "test") as tmp:
            (tmp / "a.txt").write_text("new")
            (d / "theirs.txt").write_text("theirs")  # added while the rerun works
    assert (d / "theirs.txt").read_text() == "theirs" and (d / "a.txt").read_text() == "a.txt"
    assert [p for p in tmp_path.iterdir() if p.name.startswith(".")] == []
    _output(tmp_path / "fresh")  # and a plain first run still lands
    assert (tmp_path / "fresh" / "a.txt").exists()


def test_the_commands_keep_files_the_user_added(tmp_path, capsys):
    from ptmsim.cli import main

    out = tmp_path / "cap"
    assert main(["synth", "-o", str(out), "--size", "16", "12", "--lights", "6"]) == 0
    (out / "my notes.txt").write_text("mine")
    assert main(["synth", "-o", str(out), "--size", "16", "12", "--lights", "6"]) == 1
    err = capsys.readouterr().err
    assert "files it did not write (my notes.txt)" in err and (out / "my notes.txt").exists()
