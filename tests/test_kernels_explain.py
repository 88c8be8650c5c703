"""`kernels.explain`: the work-item loop PoCL compiled, found, counted and timed."""

from __future__ import annotations

import pytest

import kernels
from kernels._explain import _loops
from ptmsim.cli import main

pytestmark = pytest.mark.slow


def _pip_pocl() -> bool:
    """Whether the kernels run on pip's PoCL (3.0, LLVM 14), whose code these tests pin down; on a CPU its
    LLVM does not know (AMD Zen 5) they run on Debian's (3.1, LLVM 15), whose vectoriser leaves mmx's
    work-item loop scalar ("instruction return type cannot be vectorized") and whose mmx16 multiplies
    without vpmulhw: there the tests hold the explanation to saying so (docs/kernels.md, "Devices")."""
    return "debian" not in kernels.get_context().devices[0].platform.version.lower()


def test_loop_finder_reads_the_induction_step():
    ins = [(0x10, "vmovdqu8", "ymm1, ymmword ptr [rdi + rax]"), (0x16, "vpaddb", "zmm1, zmm1, zmm2"),
           (0x1c, "vpaddb", "xmm1, xmm1, xmm2"), (0x20, "add", "rax, 0x20"), (0x24, "cmp", "rax, 0x1000"),
           (0x28, "jne", "0x10"), (0x2a, "inc", "r14"), (0x2d, "jmp", "0x2a"), (0x30, "ret", "")]
    loops = _loops(ins)
    assert [(l.start, l.instructions, l.texels_per_iteration) for l in loops] == [(0x10, 6, 32), (0x2a, 2, 1)]
    first = loops[0]
    assert first.by_width == {"ymm": 1, "zmm": 1, "xmm": 1, "gpr": 3} and first.memory == 1
    assert first.vector == 3 and first.widest == "zmm"


@pytest.mark.parametrize("engine", ["mmx", "float32"])
def test_vectorised_engines_show_a_vector_work_item_loop(engine):
    e = kernels.explain(engine, 128, seconds=0.05)
    loop = e.engine_code.work_item_loop
    assert e.engine_code.kernel == ("eval_float" if engine == "float32" else "eval_ptm")
    if engine == "mmx" and not _pip_pocl():
        sm = e.summary()
        assert not sm["vectorised"] and loop.texels_per_iteration == 1
        assert "loop not vectorized: instruction return type cannot be vectorized" in e.remarks
        return
    assert loop.texels_per_iteration >= 8 and loop.widest in ("ymm", "zmm")
    assert any(r.startswith("vectorized loop") for r in e.remarks)
    sm = e.summary()
    assert sm["vectorised"] and sm["instructions_per_texel"] == loop.instructions / loop.texels_per_iteration
    assert e.mpixels_per_s > 0 and e.probe_mpixels_per_s > 0


def test_explain_command(capsys):
    assert main(["bench", "--explain", "mmx16", "--sizes", "64", "--seconds", "0.1", "--listing"]) == 0
    out = capsys.readouterr().out
    assert "work-item loop:" in out and "vectorised" in out and "of its roofline probe" in out
    if _pip_pocl():
        assert "vpmulhw" in out  # mmx16's PMULHW as the 16-bit multiply-high, not a 32-bit multiply and shift
    assert "on one core (PoCL on one thread)" in out
    from kernels._explain import llvm_cpus, target_cpu

    cpu = target_cpu(kernels.get_context().devices[0].version)
    if cpu not in llvm_cpus():  # this host's CPU is newer than the installed LLVM: the line says so
        assert "  port model: none (" in out
        pytest.skip(f"PoCL's target CPU {cpu!r} is not among the CPUs the installed llvm-mca models; the port "
                    "model's absence was printed with its reason")
    assert f"port model (llvm-mca -mcpu={cpu}:" in out and "x the port model" in out


#: PoCL's device strings on the CPUs the project has met, and the LLVM CPU each names.
DEVICES = {"OpenCL 3.0 PoCL HSTR: pthread-x86_64-unknown-linux-gnu-rocketlake": "rocketlake",
           "OpenCL 3.0 PoCL HSTR: pthread-x86_64-unknown-linux-gnu-skylake-avx512": "skylake-avx512",
           "OpenCL 3.0 PoCL HSTR: pthread-x86_64-unknown-linux-gnu-icelake-server": "icelake-server",
           "OpenCL 3.0 PoCL HSTR: pthread-x86_64-unknown-linux-gnu-znver3": "znver3",
           "OpenCL 3.0 PoCL HSTR: pthread-x86_64-unknown-linux-gnu-x86-64-v4": "x86-64-v4",
           "OpenCL 3.0 PoCL HSTR: pthread-x86_64-pc-linux-gnu-x86-64": "x86-64",
           "OpenCL 3.0 PoCL HSTR: pthread-x86_64-unknown-linux-gnu-generic": "generic"}


def test_llvm_mca_lists_the_cpus_the_names_are_read_against():
    from kernels._explain import llvm_cpus

    known = llvm_cpus()
    if not known:  # a machine without root has no llvm-mca; --explain then says so (tests/test_pip_only.py)
        pytest.skip("llvm-mca is not installed (make tools installs Debian's llvm with root)")
    assert {"skylake-avx512", "icelake-server", "x86-64", "rocketlake"} <= set(known)


@pytest.mark.parametrize("device, cpu", list(DEVICES.items()))
def test_the_target_cpu_is_the_name_llvm_knows(device, cpu):
    """LLVM's CPU names hold hyphens (skylake-avx512, x86-64-v4): the longest known name that ends the device
    string, from llvm-mca's own list; without one, what follows the four-part target triple."""
    from kernels._explain import target_cpu

    assert target_cpu(device) == cpu
    assert target_cpu(device, known=()) == cpu
    # "skylake" is a name too: the longer one wins
    assert target_cpu("PoCL HSTR: pthread-x86_64-unknown-linux-gnu-skylake-avx512", ("skylake", "avx512",
                                                                                      "skylake-avx512")) == "skylake-avx512"


def test_explain_refuses_what_it_cannot_explain(capsys):
    assert main(["bench", "--explain", "vlsi-texel", "--rgb", "--sizes", "64"]) == 1
    assert "vlsi-texel" in capsys.readouterr().err
    assert main(["bench", "--rgb", "--sizes", "8"]) == 1
    assert "--explain" in capsys.readouterr().err


def test_port_model_of_a_known_loop():
    """llvm-mca (installed by `make`) on two loops whose limit is known: eight independent
    512-bit shifts issue on port 0 alone, about 8 cycles per iteration; eight dependent adds
    form a chain of 8 one-cycle latencies whatever the ports."""
    from kernels._explain import port_model

    shifts = port_model([f"vpsraq zmm{i}, zmm{i + 8}, 3" for i in range(8)] + ["jne 0x10"], "icelake-server")
    assert 7.5 <= shifts["cycles_per_iteration"] <= 9, shifts
    assert max(shifts["ports"].values()) >= 7.9 and shifts["cpu"] == "icelake-server"
    chain = port_model(["vpaddq zmm0, zmm0, zmm1"] * 8, "icelake-server")
    assert 7.5 <= chain["cycles_per_iteration"] <= 9, chain
    parallel = port_model([f"vpaddq zmm{i}, zmm{i}, zmm9" for i in range(8)], "icelake-server")
    assert parallel["cycles_per_iteration"] <= 4.5, parallel  # two ports: half the chain's time


def test_the_text_says_why_there_is_no_port_model(monkeypatch, capsys):
    """Whatever stops the port model (here: llvm-mca cannot read the CPU name), the table says why."""
    import kernels._explain as ex

    monkeypatch.setattr(ex, "target_cpu", lambda device, known=None: "avx512")
    assert main(["bench", "--explain", "mmx16", "--sizes", "64", "--seconds", "0.05"]) == 0
    out = capsys.readouterr().out
    assert "  port model: none (llvm-mca could not model the loop: " in out and "'avx512'" in out


def test_port_model_says_why_it_is_missing(monkeypatch):
    from kernels._explain import port_model, target_cpu

    assert target_cpu("OpenCL 3.0 PoCL HSTR: pthread-x86_64-unknown-linux-gnu-rocketlake") == "rocketlake"
    assert target_cpu("OpenCL 1.2 (Oclgrind 21.10)") is None
    assert "no target CPU" in port_model(["vpaddq zmm0, zmm0, zmm1"], None)["missing"]
    assert "could not model" in port_model(["not an instruction"], "icelake-server")["missing"]
    monkeypatch.setenv("PATH", "")
    assert "not installed" in port_model(["vpaddq zmm0, zmm0, zmm1"], "icelake-server")["missing"]


@pytest.mark.parametrize("engine,kernel,texels", [("normals", "normals", 8), ("gain", "gain", 8),
                                                  ("specular", "specular", 4)])
def test_reflectance_engines_are_explained_by_their_own_kernel(engine, kernel, texels):
    """The session builds other kernels beside the engine's (the normals' quotients, the chain's
    evaluation): the one explained is the engine's own, its loop the vector path alone (8 texels
    per work-item in long8 for normals and gain, the loop PoCL vectorised for specular)."""
    e = kernels.explain(engine, 64, seconds=0.02)
    code = e.engine_code
    assert code.kernel == kernel
    sm = e.summary()
    assert sm["vectorised"] and sm["texels_per_iteration"] >= texels and code.work_item_loop.widest in ("ymm", "zmm")
    assert "vpinsrb" not in " ".join(code.listing)  # no partial-vector path compiled into the whole-vector build
    with pytest.raises(kernels.KernelError, match="RGB"):
        kernels.explain(engine, 64, rgb_ptm=True)
