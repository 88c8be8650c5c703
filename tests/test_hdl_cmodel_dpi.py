"""The stages' C models as DPI-C functions (hdl/cmodel/stage_dpi.c.in, `hdl._cmodel_stage.stage_c_files`)
and the plain bench that takes its expected values from them (`hdl._tb_sv`, docs/cmodel.md, "The stages"):
the model's order of inputs and outputs without a set equals every preset's set's; the generated wrapper,
built as C and checked as C++ (Verilator's language), equals every computed file of every preset's set
when called once per vector; on Verilator the bench drives the RTL from the model and catches a set's
altered file as the model's mismatch."""

from __future__ import annotations

import ctypes
import re
import shutil
import subprocess

import numpy as np
import pytest

import golden
import hdl
import hdl._plain
import ptm
from hdl._cmodel_stage import STAGE_C_MODELS, model_io, stage_c_files, stage_io
from hdl import _tb_sv
from rtl_model.stage import stage_of

COUNT = 200
#: Every preset of every stage with a C model.
PRESETS = [p for name in STAGE_C_MODELS for p in stage_of(name).presets]


@pytest.fixture(scope="module")
def sets(tmp_path_factory):
    """One set per preset (seed 11): {preset: directory}."""
    root = tmp_path_factory.mktemp("dpi_sets")
    out = {}
    for preset in PRESETS:
        stage = stage_of(preset)
        golden.generate_stage_set(stage.name, stage.preset(preset), root / preset, seed=11, count=COUNT)
        out[preset] = root / preset
    return out


def _cfg(preset):
    return stage_of(preset).preset(preset)


@pytest.mark.parametrize("preset", PRESETS)
def test_the_order_without_a_set_is_the_sets(sets, preset):
    """model_io (a set built in memory) and stage_io (the set on disk) agree stem by stem, and the design
    has a port for every input the model reads and every output it writes."""
    ins, outs, entries = model_io(_cfg(preset))
    set_ins, set_outs, manifest = stage_io(sets[preset])
    assert [s for s, _, _ in ins] == set_ins and [s for s, _, _ in outs] == set_outs
    for stem, bits, signed in ins + outs:
        meta = manifest["files"][f"{stem}.hex"]
        assert (bits, signed) == (meta["bits"], meta["signed"]), stem
    assert entries == (2 ** _cfg(preset).table_bits + 1 if preset == "specular" else 0)
    files = {p.file for p in hdl.generate(_cfg(preset)).ports if p.file}
    assert {s for s, _, _ in ins + outs} <= files


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """Each preset's C files, compiled as one shared library (C99, -Werror): {preset: ctypes.CDLL}."""
    root = tmp_path_factory.mktemp("dpi_build")
    gcc = shutil.which("gcc") or shutil.which("cc")
    out = {}
    for preset in PRESETS:
        d = root / preset
        d.mkdir()
        files = stage_c_files(_cfg(preset))
        for name, text in files.items():
            (d / name).write_text(text)
        sources = [str(d / n) for n in files if n.endswith(".c")]
        subprocess.run([gcc, "-std=c99", "-O1", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC", f"-I{d}",
                        "-o", str(d / "lib.so"), *sources], check=True, capture_output=True)
        out[preset] = (ctypes.CDLL(str(d / "lib.so")), d)
    return out


@pytest.mark.parametrize("preset", PRESETS)
def test_the_dpi_function_equals_every_computed_file(built, sets, preset):
    cfg = _cfg(preset)
    name = cfg.stage.name
    lib, _ = built[preset]
    fn = getattr(lib, f"ptm_{name}_texel")
    p64 = ctypes.POINTER(ctypes.c_longlong)
    fn.argtypes, fn.restype = [p64, p64, p64], ctypes.c_int
    ins, outs, entries = model_io(cfg)
    d = sets[preset]
    manifest = golden.read_manifest(d)

    def read(stem):
        meta = manifest["files"][f"{stem}.hex"]
        return golden.decode_hex((d / f"{stem}.hex").read_bytes(), meta["bits"], meta["signed"]).astype(np.int64)

    x = np.stack([read(s) for s, _, _ in ins], axis=1)
    cases = read("table_case") if entries else np.zeros(len(x), np.int64)
    table = np.zeros(max(1, entries), np.int64)
    got = np.zeros((len(x), len(outs)), np.int64)
    out = np.zeros(len(outs), np.int64)
    for i in range(len(x)):
        if entries and (i == 0 or cases[i] != cases[i - 1]):
            table[:] = read(f"pow_table_{int(cases[i]):03d}")
        row = np.ascontiguousarray(x[i])
        n = fn(row.ctypes.data_as(p64), table.ctypes.data_as(p64), out.ctypes.data_as(p64))
        assert n == len(outs), (i, n)
        got[i] = out
    for k, (stem, bits, _) in enumerate(outs):
        mask = (1 << bits) - 1
        assert np.array_equal(got[:, k] & mask, read(stem) & mask), stem


@pytest.mark.parametrize("preset", PRESETS)
def test_the_c_files_compile_as_cxx(built, preset):
    """Verilator builds a bench's C files as C++ (with -Werror here: a cast C allows and C++ warns of)."""
    _, d = built[preset]
    gxx = shutil.which("g++") or shutil.which("c++")
    for src in sorted(d.glob("*.c")):
        r = subprocess.run([gxx, "-x", "c++", "-std=c++17", "-fsyntax-only", "-Wall", "-Wextra", "-Werror", f"-I{d}",
                            str(src)], capture_output=True, text=True)
        assert r.returncode == 0, (src.name, r.stderr[-1500:])


def test_the_bench_imports_the_stage_model():
    text = _tb_sv.testbench(hdl.generate(_cfg("specular")), model=True)
    ins, outs, entries = model_io(_cfg("specular"))
    assert (f"import \"DPI-C\" function int ptm_specular_texel(input longint in_values[{len(ins)}], "
            f"input longint table_values[{entries}], output longint out_values[{len(outs)}]);") in text


def test_a_design_without_a_port_the_model_reads_is_refused():
    """The gain model reads one_minus_g, a frame wire the RTL computes and observes: a design with its
    result ports only cannot feed it, and says so naming the file."""
    with pytest.raises(ptm.PtmError, match="one_minus_g"):
        _tb_sv.testbench(hdl.generate(_cfg("gain"), observe=False), model=True)
    # the specular unit's model reads inputs only: a result-only design still runs it, comparing out
    text = _tb_sv.testbench(hdl.generate(_cfg("specular"), observe=False), model=True)
    assert "MODEL MISMATCH vector %0d out_0" in text and "MODEL MISMATCH vector %0d dot" not in text


def _alter(src, dst, stem, bits):
    shutil.copytree(src, dst)
    f = dst / f"{stem}.hex"
    lines = f.read_text().splitlines()
    i = next(k for k, ln in enumerate(lines) if not ln.startswith("//"))
    lines[i] = format((int(lines[i], 16) + 1) % (1 << bits), f"0{len(lines[i])}x")
    f.write_text("\n".join(lines) + "\n")


@pytest.mark.rtl
@pytest.mark.slow  # a Verilator build each (some 15 s)
@pytest.mark.parametrize("preset,flow_control,cuts", [("specular", True, 1), ("gain", False, 0)])
def test_the_model_drives_the_stage_rtl_through_dpi_on_verilator(sets, tmp_path, preset, flow_control, cuts):
    """The specular unit (its ROM reloaded per case, a pipeline cut, flow control and backpressure) and the
    gain stage (its one_minus_g a frame wire the model reads from the set) pass with the model's expected
    values, every observed wire of every vector compared (a stalled vector again on each cycle it waits);
    an altered file is the model's mismatch, not the RTL's."""
    cfg = _cfg(preset)
    design = hdl.generate(cfg, cuts=cuts, flow_control=flow_control)
    command = hdl._plain.build_plain_bench(design, sets[preset], tmp_path / "build", model=True)
    out = hdl._plain.run_built_bench(command, sets[preset])
    n = golden.read_manifest(sets[preset])["vectors"]
    _, outs, _ = model_io(cfg)
    assert f"MODEL {n * len(outs)} values of {n} vectors equal the set's files" in out, out[-1500:]
    comparisons = int(re.search(rf"PASS {n} vectors, (\d+) stage comparisons", out).group(1))
    once = n * sum(p.role == "expected" for p in design.ports)
    assert comparisons >= once if flow_control else comparisons == once, out[-1500:]
    stem, bits = outs[-1][0], outs[-1][1]
    _alter(sets[preset], tmp_path / "altered", stem, bits)
    out = hdl._plain.run_built_bench(command, tmp_path / "altered")
    assert f"MODEL MISMATCH vector 0 {stem}" in out and "PASS" not in out, out[-1500:]
