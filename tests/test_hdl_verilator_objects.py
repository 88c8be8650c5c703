"""Verilator's runtime objects kept between builds (hdl/_verilator_objects.py): a build leaves them in the
cache, the next build links the kept ones instead of compiling its own (shown by a damaged one breaking
its link), and a build with C sources names them so that its runtime commands are every other build's."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

import hdl._sim as sim
import ptm
from hdl import _verilator_objects

pytestmark = pytest.mark.rtl

BENCH = "module tb_hello;\n    initial begin\n        $display(\"PASS hello\");\n        $finish;\n    end\nendmodule\n"


def _build(work: Path, c_sources=()):
    work.mkdir(parents=True, exist_ok=True)
    (work / "tb_hello.sv").write_text(BENCH)
    return sim.build([work / "tb_hello.sv"], "tb_hello", work, simulator="verilator", c_sources=c_sources)


@pytest.mark.slow  # two Verilator builds, the first compiling the runtime (some 8 s)
def test_a_build_keeps_its_runtime_objects_and_the_next_links_them(tmp_path, monkeypatch):
    monkeypatch.setenv("PTMSIM_CACHE", str(tmp_path / "cache"))  # empty: the first build compiles and keeps them
    assert "PASS hello" in sim.run(_build(tmp_path / "one"), tmp_path)
    cache = tmp_path / "cache" / "verilator"
    kept = sorted(cache.glob("verilated-*.o"))
    assert len(kept) == 1 and kept[0].read_bytes() == (tmp_path / "one" / "obj" / "verilated.o").read_bytes()
    # Every kept verilated.o replaced by another object: a build that links the kept objects fails
    # (verilated.cpp's symbols are missing); one that compiled its own would pass.
    shutil.copyfile(next(cache.glob("verilated_threads-*.o")), kept[0])
    with pytest.raises(ptm.PtmError, match="could not build"):
        _build(tmp_path / "two")


def test_c_sources_are_found_relative_to_the_object_directory(tmp_path):
    """An absolute -I of the work directory would put each build's path into every compile command, the
    runtime objects' among them, so no two builds with C sources would share one."""
    work = tmp_path / "w"
    assert sim._c_includes([work / "rtl" / "a.c", work / "rtl" / "b.c"], work / "obj") == ["-CFLAGS", "-I../rtl"]
    assert sim._c_includes([], work / "obj") == []


def test_runtime_commands_are_the_include_directorys_objects_only(tmp_path, monkeypatch):
    root = tmp_path / "root"
    (root / "include").mkdir(parents=True)
    (root / "include" / "verilated.cpp").write_text("")
    (tmp_path / "obj").mkdir()
    out = (f"c++ -O0 -I. -c -o verilated.o {root}/include/verilated.cpp\n"
           "c++ -O0 -I. -c -o Vtb.o Vtb.cpp\n"
           f"c++ -O0 -I. -c -o other.o {tmp_path}/elsewhere/other.cpp\n")

    class Done:
        returncode, stdout = 0, out

    monkeypatch.setattr(_verilator_objects.subprocess, "run", lambda *a, **k: Done())
    commands = _verilator_objects.runtime_commands(tmp_path / "obj", ["make"], root)
    assert list(commands) == ["verilated.o"] and commands["verilated.o"].endswith("include/verilated.cpp")
