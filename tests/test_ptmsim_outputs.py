"""Every command that writes one file never writes onto its own input (a symlink or a hard link to one
counts), never onto a user's file of another kind or through a symbolic link without --force, and with
--force replaces the link itself, never the file behind it (issue 30). Commands x scenarios."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from ptmsim.cli import main

USER_TEXT = b"a user's notes, not ptmsim's\n"


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    d = tmp_path_factory.mktemp("outputs")
    assert main(["synth", "-o", str(d / "cap"), "--size", "16", "12", "--lights", "8", "--seed", "3"]) == 0
    assert main(["fit", str(d / "cap" / "capture.lp"), "-o", str(d / "in.ptm")]) == 0
    return d


#: command -> (argv before the output name, the input that must survive, the kind it writes)
def _commands(d: Path) -> dict:
    cap = d / "cap" / "capture.lp"
    return {
        "relight": (["relight", str(d / "in.ptm"), "--light", "0.2", "0.1", "-o"], d / "in.ptm", "png"),
        "normals": (["normals", str(d / "in.ptm"), "-o"], d / "in.ptm", "png"),
        "normals --npy": (["normals", str(d / "in.ptm"), "-o", str(d / "n.png"), "--npy"], d / "in.ptm", "npy"),
        "fit": (["fit", str(cap), "-o"], cap, "ptm"),
        "fit (an image)": (["fit", str(cap), "-o"], d / "cap" / "images" / "synth_000.png", "ptm"),
        "compress": (["compress", str(d / "in.ptm"), "--max-error", "4", "-o"], d / "in.ptm", "ptm"),
        "palettise": (["palettise", str(d / "in.ptm"), "--entries", "4", "-o"], d / "in.ptm", "ptm"),
        "bump2ptm": (["bump2ptm", str(d / "cap" / "normals.png"), "-o"], d / "cap" / "normals.png", "ptm"),
    }


COMMANDS = ["relight", "normals", "normals --npy", "fit", "fit (an image)", "compress", "palettise", "bump2ptm"]


def _run(capsys, argv):
    code = main([str(a) for a in argv])
    return code, capsys.readouterr().err


@pytest.mark.parametrize("name", COMMANDS)
def test_its_own_input_is_never_replaced(work, capsys, name):
    argv, src, _ = _commands(work)[name]
    before = src.read_bytes()
    link, hard = work / f"link-{name}", work / f"hard-{name}"
    for p in (link, hard):
        p.unlink(missing_ok=True)
    link.symlink_to(src)
    os.link(src, hard)
    for target in (src, link, hard):
        for force in ([], ["--force"]):
            code, err = _run(capsys, argv + [target] + force)
            assert code == 1 and "is an input of this command" in err and err.count("\n") == 1, (target, err)
    assert src.read_bytes() == before and link.is_symlink()


@pytest.mark.parametrize("name", COMMANDS)
def test_a_users_file_of_another_kind_needs_force(work, tmp_path, capsys, name):
    argv, _, kind = _commands(work)[name]
    target = tmp_path / "user.txt"
    target.write_bytes(USER_TEXT)
    code, err = _run(capsys, argv + [target])
    assert code == 1 and "exists and is not a" in err and "--force" in err and target.read_bytes() == USER_TEXT
    code, err = _run(capsys, argv + [target, "--force"])
    assert code == 0 and target.read_bytes() != USER_TEXT
    code, err = _run(capsys, argv + [target])  # now of the kind it writes: replaced without --force
    assert code == 0, err


@pytest.mark.parametrize("name", COMMANDS)
def test_a_symbolic_link_is_never_written_through(work, tmp_path, capsys, name):
    argv, _, _ = _commands(work)[name]
    behind = tmp_path / "elsewhere.txt"
    behind.write_bytes(USER_TEXT)
    link, dangling = tmp_path / "link.out", tmp_path / "dangling.out"
    link.symlink_to(behind)
    dangling.symlink_to(tmp_path / "nowhere" / "x.out")
    for target in (link, dangling):
        code, err = _run(capsys, argv + [target])
        assert code == 1 and "is a symbolic link" in err and "--force" in err and target.is_symlink(), err
        code, err = _run(capsys, argv + [target, "--force"])  # the link itself is replaced
        assert code == 0 and not target.is_symlink() and target.is_file(), err
    assert behind.read_bytes() == USER_TEXT and not (tmp_path / "nowhere").exists()


def test_the_normal_map_and_its_array_are_two_files(work, capsys):
    png = work / "both.png"
    code, err = _run(capsys, ["normals", work / "in.ptm", "-o", png, "--npy", png])
    assert code == 1 and "is also the PNG's name" in err and not png.exists()


def test_the_api_writers_keep_the_rules(work, tmp_path):
    import ptm

    p = ptm.read_ptm(work / "in.ptm")
    user = tmp_path / "user.txt"
    user.write_bytes(USER_TEXT)
    with pytest.raises(ptm.PtmError, match="is not a .ptm file"):
        ptm.write_ptm(p, user)
    link = tmp_path / "l.ptm"
    link.symlink_to(user)
    with pytest.raises(ptm.PtmError, match="symbolic link"):
        ptm.write_ptm(p, link)
    with pytest.raises(ptm.PtmError, match="is not a PNG image"):
        ptm.write_png(ptm.relight(p, (0, 0)).image, user)
    assert user.read_bytes() == USER_TEXT
    ptm.write_ptm(p, link, force=True)
    assert not link.is_symlink() and user.read_bytes() == USER_TEXT


def test_a_directory_output_never_holds_an_input(work, tmp_path, capsys):
    """Replacing a directory that holds an input would delete it: refused, --force or not."""
    d = tmp_path / "out"
    d.mkdir()
    src = d / "in.ptm"
    src.write_bytes((work / "in.ptm").read_bytes())
    spec = d / "spec.toml"
    spec.write_text(f'base = "vlsi"\n[fields]\nweight_bits = [8]\n[[inputs]]\nptm = "{src}"\n[lights]\nkind = "random"\n'
                    "count = 1\n")
    for argv in (["mip", src, "-o", d], ["golden", "generate", "--ptm", src, "--count", "5", "--out", d],
                 ["report", "--ptm", src, "--quick", "--no-synthetic", "--out", d], ["sweep", spec, "--out", d]):
        for force in ([], ["--force"]):
            code, err = _run(capsys, argv + force)
            assert code == 1 and "holds an input of this command" in err, (argv, err)
    assert src.read_bytes() == (work / "in.ptm").read_bytes()


def _dead_pid() -> int:
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


@pytest.mark.parametrize("name, argv, is_dir", [
    ("relight", ["relight", "{ptm}", "--light", "0", "0", "-o", "{out}"], False),
    ("normals", ["normals", "{ptm}", "-o", "{out}"], False),
    ("fit", ["fit", "{lp}", "-o", "{out}"], False),
    ("compress", ["compress", "{ptm}", "--max-error", "4", "-o", "{out}"], False),
    ("palettise", ["palettise", "{ptm}", "--entries", "4", "-o", "{out}"], False),
    ("bump2ptm", ["bump2ptm", "{normals}", "-o", "{out}"], False),
    ("mip", ["mip", "{ptm}", "-o", "{out}"], True),
    ("synth", ["synth", "-o", "{out}", "--size", "16", "12", "--lights", "6"], True),
    ("golden", ["golden", "generate", "--count", "5", "--out", "{out}"], True),
    ("hdl", ["hdl", "generate", "--datapath", "mmx16", "-o", "{out}"], True),
])
def test_the_next_run_removes_what_a_killed_run_left(work, tmp_path, capsys, name, argv, is_dir):
    """A SIGKILL leaves at most the run's temporary beside the target (tests/test_ptm_atomic.py kills one
    mid-write); the next run of every output command removes it, and never another live run's."""
    out = tmp_path / "out"
    stale = tmp_path / f".out.ptmsim-{_dead_pid()}-0123abcd.tmp"
    live = tmp_path / f".out.ptmsim-{os.getpid()}-4567cdef.tmp"  # this process is alive: kept
    for p in (stale, live):
        p.mkdir() if is_dir else p.write_bytes(b"half a file")
    fill = {"ptm": work / "in.ptm", "lp": work / "cap" / "capture.lp", "normals": work / "cap" / "normals.png",
            "out": out}
    code, err = _run(capsys, [a.format(**fill) for a in argv])
    assert code == 0, err
    assert not stale.exists() and live.exists() and (out.is_dir() if is_dir else out.is_file())
