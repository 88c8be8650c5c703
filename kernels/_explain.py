"""What PoCL made of a kernel: its work-item loop disassembled, counted, and set against its speed.

`explain` builds and times one engine in a child process whose PoCL keeps its
compiled kernels (``POCL_CACHE_DIR`` in a fresh temporary folder,
``POCL_LEAVE_KERNEL_COMPILER_TEMP_FILES=1``) and prints its vectoriser's
remarks (``POCL_VECTORIZER_REMARKS=1``); a child, because PoCL reads those
variables once per process. Then it disassembles each compiled work-group
function (``_pocl_kernel_<name>`` in the kernel's ``.so``, with pyelftools and
capstone, so no binutils are needed), finds its loops (backward branches),
takes the one holding the most vector instructions as the work-item loop, and
counts its instructions by register width. Texels per iteration come from the
loop's induction step. With the engine's measured rate (timed in the child,
interleaved with its roofline probe) that gives vector instructions per cycle
per core at the nominal clock, to compare with what the core can issue, and,
where LLVM's ``llvm-mca`` is installed (Debian's ``llvm``; ``make`` installs it),
the loop's cycles per iteration in LLVM's port model of PoCL's target CPU: issue
ports, latencies and dependency chains, which the issue bounds leave out.
"""

from __future__ import annotations

import collections
import dataclasses
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import rtl_model

from ._session import KernelError, cl, is_pocl
from ._stages import STAGE_KERNELS

__all__ = ["ENGINES", "LoopCount", "KernelCode", "Explanation", "compiled_loop", "explain", "issue_bounds", "loop_width",
           "nominal_ghz", "pocl_cache_dir", "port_model", "target_cpu"]

#: Engines `explain` knows: every preset, the float32 kernel, the roofline probe and the reflectance
#: kernels (the normals datapath, the diffuse-gain stage, the specular unit: the unit alone, against its
#: own bytes' probe, where `ptmsim bench` times the chain vlsi + unit).
_STAGE_ENGINES = tuple(name for name, k in STAGE_KERNELS.items() if k.bench is not None)
ENGINES = tuple(rtl_model.ARCHITECTURES) + ("float32", "probe") + _STAGE_ENGINES
#: The kernel that is each engine's own, where it is not eval_ptm (the session builds others beside it:
#: the specular chain's evaluation, the normals kernel whose quotients the gain and specular stages read).
_ENGINE_KERNEL = {"float32": "eval_float", **{name: STAGE_KERNELS[name].function for name in _STAGE_ENGINES}}
#: Engines with no RGB-PTM kernel.
_LRGB_ONLY = tuple(n for n, a in rtl_model.ARCHITECTURES.items() if a.texel_light) + _STAGE_ENGINES
#: Texels one work-item evaluates where the kernel is written as vectors (8 lanes): PoCL's work-item
#: loop runs one work-item per iteration there, so an iteration is that many texels.
_WORK_ITEM_TEXELS = {"vlsi-texel": 8, "normals": 8, "gain": 8}


@dataclasses.dataclass(frozen=True)
class LoopCount:
    """One loop of a compiled work-group function."""

    start: int  # address of the first instruction
    instructions: int
    by_width: dict  # "zmm", "ymm", "xmm" (packed or scalar SIMD), "gpr": instructions per iteration
    memory: int  # instructions with a memory operand
    texels_per_iteration: int | None  # the induction step, if found
    calls: int = 0  # calls to functions PoCL did not inline (their instructions are not counted here)
    shuffles: int = 0  # vector shuffles, widenings and narrowings: on Intel cores they issue on port 5 only

    @property
    def vector(self) -> int:
        return sum(v for k, v in self.by_width.items() if k != "gpr")

    @property
    def widest(self) -> str:
        for w in ("zmm", "ymm", "xmm"):
            if self.by_width.get(w):
                return w
        return "gpr"


@dataclasses.dataclass(frozen=True)
class KernelCode:
    kernel: str
    specialisation: str  # PoCL's folder name: local size, offset and grid variant
    loops: tuple[LoopCount, ...]
    listing: tuple[str, ...]  # the work-item loop, one instruction per line

    @property
    def work_item_loop(self) -> LoopCount | None:
        return max(self.loops, key=lambda l: (l.vector, l.instructions)) if self.loops else None


@dataclasses.dataclass(frozen=True)
class Explanation:
    engine: str
    rgb_ptm: bool
    size: int
    code: tuple[KernelCode, ...]
    remarks: dict  # remark text -> count (the vectoriser's "loop not vectorized: ..." and "vectorized loop ...")
    mpixels_per_s: float
    probe_mpixels_per_s: float
    roofline_fraction: float  # per round probe time / engine time, median over the rounds
    cores: int
    ghz: float | None  # the nominal clock /proc/cpuinfo reports
    measured_ghz: float | None = None  # the clock probe's: a chain of one-cycle operations, timed
    device: str = ""  # PoCL's device version string (its target CPU last: "...-rocketlake")
    one_core_mpixels_per_s: float | None = None  # the engine again with PoCL on one thread
    port_model: dict | None = None  # `port_model` of the engine's work-item loop, or why there is none

    @property
    def engine_code(self) -> KernelCode:
        """The engine's kernel (the child also builds the probe's), at the benchmark's specialisation."""
        if self.engine == "probe":
            cands = [c for c in self.code if c.kernel.startswith("copy_frame")]
        elif self.engine in _ENGINE_KERNEL:
            cands = [c for c in self.code if c.kernel == _ENGINE_KERNEL[self.engine]]
        else:  # not the probe's kernels, not the clock probe's
            cands = [c for c in self.code if not c.kernel.startswith("copy") and c.kernel != "clock_chain"]
        return max(cands, key=lambda c: c.work_item_loop.instructions if c.work_item_loop else 0)

    def as_dict(self) -> dict:
        d = dataclasses.asdict(self)
        loop = self.engine_code.work_item_loop
        d["summary"] = self.summary(loop)
        return d

    def summary(self, loop: LoopCount | None = None) -> dict:
        loop = loop or self.engine_code.work_item_loop
        if loop is None:
            return {}
        step = _WORK_ITEM_TEXELS.get(self.engine) or loop.texels_per_iteration or 1
        out = {"vectorised": loop.widest != "gpr" and step > 1, "width": loop.widest, "texels_per_iteration": step,
               "instructions_per_texel": loop.instructions / step, "vector_per_texel": loop.vector / step,
               "roofline_fraction": self.roofline_fraction}
        ghz = self.measured_ghz or self.ghz
        if ghz:
            iterations_per_s = self.mpixels_per_s * 1e6 / step
            cycles = self.cores * ghz * 1e9 / iterations_per_s  # per iteration, on one core
            out["ghz"] = ghz
            out["cycles_per_iteration"] = cycles
            out["vector_per_cycle"] = loop.vector / cycles
            out["shuffles_per_cycle"] = loop.shuffles / cycles
            out["instructions_per_cycle"] = loop.instructions / cycles
        out["bound_cycles"] = issue_bounds(loop)
        if ghz and self.one_core_mpixels_per_s:
            # One thread on one core: no second core's share of memory or of a busy host to divide out.
            out["one_core_cycles_per_iteration"] = ghz * 1e9 / (self.one_core_mpixels_per_s * 1e6 / step)
        if self.port_model and "cycles_per_iteration" in self.port_model:
            out["port_model_cycles"] = self.port_model["cycles_per_iteration"]
        return out


def issue_bounds(loop: LoopCount) -> dict:
    """Lower bounds on cycles per iteration from issue width alone, for an Ice Lake / Rocket Lake
    core: 512-bit vector instructions issue on ports 0 and 5 (two per cycle), narrower ones on
    0, 1 and 5 (three, when no 512-bit instruction shares the loop); shuffles on port 5 only
    (one); five instructions per cycle in all. Memory
    and dependency chains are not modelled: a loop far above every bound waits on them."""
    zmm = loop.by_width.get("zmm", 0)
    narrow = loop.by_width.get("ymm", 0) + loop.by_width.get("xmm", 0)
    # While 512-bit instructions are in flight, port 1's vector unit is off: two ports for all.
    vector = (zmm + narrow) / 2 if zmm else narrow / 3
    b = {"vector": vector, "shuffle": float(loop.shuffles), "front end": loop.instructions / 5}
    b["max"] = max(b.values())
    return b


def nominal_ghz() -> float | None:
    """The clock /proc/cpuinfo reports (nominal under a hypervisor; turbo is not visible)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("cpu MHz"):
                return float(line.split(":", 1)[1]) / 1e3
    except (OSError, ValueError):
        pass
    return None


def _llvm_mca() -> str | None:
    """llvm-mca on PATH, unversioned or the newest versioned one."""
    if shutil.which("llvm-mca"):
        return shutil.which("llvm-mca")
    found = sorted((int(m.group(1)), str(f)) for d in os.environ.get("PATH", "").split(os.pathsep) if d
                   for f in Path(d).glob("llvm-mca-*") if (m := re.fullmatch(r"llvm-mca-(\d+)", f.name)))
    return found[-1][1] if found else None


def llvm_cpus() -> tuple[str, ...]:
    """The CPU names llvm-mca knows for its default target (``llvm-mca -mcpu=help``), or () without it."""
    mca = _llvm_mca()
    if mca is None:
        return ()
    try:
        r = subprocess.run([mca, "-mcpu=help"], stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return ()
    return tuple(m.group(1) for m in re.finditer(r"^\s+(\S+)\s+- Select the ", r.stdout + r.stderr, re.M))


def target_cpu(device: str, known: tuple[str, ...] | None = None) -> str | None:
    """The LLVM CPU PoCL compiles for, from its device version string ("... HSTR:
    pthread-x86_64-unknown-linux-gnu-skylake-avx512"): the longest CPU name LLVM knows (``known``, by
    default llvm-mca's list) that ends the string after a hyphen, since LLVM's names hold hyphens
    themselves (skylake-avx512, icelake-server, x86-64-v4); without such a list, what follows the
    four-part target triple."""
    m = re.search(r"HSTR:\s*(\S+)\s*$", device.strip())
    if m is None:
        return None
    hstr = m.group(1)
    for name in sorted(llvm_cpus() if known is None else known, key=len, reverse=True):
        if hstr.endswith("-" + name):
            return name
    parts = hstr.split("-", 5)  # pthread, arch, vendor, os, environment, cpu
    return parts[5] if len(parts) == 6 and parts[5] else None


_MCA_ITERATIONS = 200


def port_model(listing: tuple[str, ...] | list[str], cpu: str | None) -> dict:
    """The loop ``listing`` (Intel syntax, one instruction per line, as `analyse_cache` keeps it)
    through llvm-mca for ``cpu``: {"cycles_per_iteration", "block_rthroughput" (its throughput
    bound alone), "ports": {resource: cycles of pressure per iteration}, "cpu", "tool"}; or
    {"missing": why} when llvm-mca is not installed or cannot read the loop. Branches are left
    out (llvm-mca models a straight block repeated); the loop's own counter instructions stay."""
    exe = _llvm_mca()
    if exe is None:
        return {"missing": "llvm-mca is not installed (Debian: apt-get install llvm; `make tools` installs it with root)"}
    if not cpu:
        return {"missing": "PoCL's device string names no target CPU"}
    body = [line for line in listing if line and not line.startswith("j")]
    if not body:
        return {"missing": "no loop to model"}
    text = ".intel_syntax noprefix\n" + "\n".join(body) + "\n"
    try:
        proc = subprocess.run([exe, f"-mcpu={cpu}", f"-iterations={_MCA_ITERATIONS}", "-instruction-info=false"],
                              input=text, capture_output=True, text=True, errors="replace", timeout=120)
    except (OSError, subprocess.TimeoutExpired) as e:
        return {"missing": f"llvm-mca did not run: {e}"}
    out = proc.stdout
    total = re.search(r"^Total Cycles:\s+(\d+)", out, re.M)
    iters = re.search(r"^Iterations:\s+(\d+)", out, re.M)
    if proc.returncode != 0 or not (total and iters):
        err = (proc.stderr.strip().splitlines() or ["no output"])[0][:200]
        return {"missing": f"llvm-mca could not model the loop: {err}"}
    block = re.search(r"^Block RThroughput:\s+([\d.]+)", out, re.M)
    names = dict(re.findall(r"^\[(\d+)\]\s+-\s+(\S+)\s*$", out, re.M))
    ports = {}
    table = re.search(r"Resource pressure per iteration:\n(.*)\n(.*)\n", out)
    if table:
        for col, val in zip(re.findall(r"\[(\d+)\]", table.group(1)), table.group(2).split()):
            if val != "-" and col in names:
                ports[names[col]] = float(val)
    return {"cycles_per_iteration": int(total.group(1)) / int(iters.group(1)),
            "block_rthroughput": float(block.group(1)) if block else None,
            "ports": dict(sorted(ports.items(), key=lambda kv: -kv[1])), "cpu": cpu,
            "tool": Path(exe).name}


_JUMP_TARGET = re.compile(r"0x[0-9a-f]+")
#: Instructions that issue on port 5 alone on Ice Lake / Rocket Lake cores (shuffles, lane moves,
#: widening and narrowing moves between registers; a widening move from memory is a load and a
#: port-5 shuffle too), from Intel's optimisation manual and uops.info; broadcasts from memory are
#: loads and are not counted.
_SHUFFLE = re.compile(r"v(pmov[sz]x\w+|pmov(us|s)?[qdw][dwb]|inserti\w+|extracti\w+|insertf\w+|extractf\w+|perm\w+"
                      r"|pshuf\w+|punpck\w+|pack\w+|palignr|shuf\w+|pbroadcast\w|broadcast\w+)$")
_STEP = re.compile(r"(r\w+), (-?0x[0-9a-f]+|-?\d+)")


def _disassemble(so: Path, symbol: str) -> list[tuple[int, str, str]]:
    import capstone
    from elftools.elf.elffile import ELFFile

    with open(so, "rb") as f:
        elf = ELFFile(f)
        text = elf.get_section_by_name(".text")
        syms = [s for s in elf.get_section_by_name(".symtab").iter_symbols() if s.name == symbol]
        if not syms:
            return []
        sym = syms[0]
        start = sym["st_value"] - text["sh_addr"]
        code = text.data()[start:start + sym["st_size"]]
    md = capstone.Cs(capstone.CS_ARCH_X86, capstone.CS_MODE_64)
    return [(i.address, i.mnemonic, i.op_str) for i in md.disasm(code, sym["st_value"])]


def _width(op: str) -> str:
    for w in ("zmm", "ymm", "xmm"):
        if w in op:
            return w
    return "gpr"


def _loops(ins: list[tuple[int, str, str]]) -> list[LoopCount]:
    index = {a: k for k, (a, _, _) in enumerate(ins)}
    out = []
    for k, (addr, mnem, op) in enumerate(ins):
        if not (mnem.startswith("j") and _JUMP_TARGET.fullmatch(op)):
            continue
        target = int(op, 16)
        if target > addr or target not in index:
            continue
        body = ins[index[target]:k + 1]
        widths = collections.Counter(_width(o) for _, _, o in body)
        step = None
        for _, m, o in reversed(body):  # the induction variable's increment, nearest the branch
            s = _STEP.fullmatch(o)
            if m in ("add", "sub") and s:
                step = abs(int(s.group(2), 0))
                break
            if m in ("inc", "dec") and _width(o) == "gpr":
                step = 1
                break
        shuffles = sum(1 for _, m, o in body if _SHUFFLE.match(m) and _width(o) != "gpr"
                       and not ("broadcast" in m and "ptr" in o))
        out.append(LoopCount(target, len(body), dict(widths), sum("ptr" in o for _, _, o in body), step,
                             sum(m == "call" for _, m, _ in body), shuffles))
    return out


def analyse_cache(cache: Path) -> list[KernelCode]:
    """Every compiled work-group function in a PoCL cache folder."""
    found = []
    for so in sorted(cache.glob("**/*.so")):
        kernel = so.stem
        ins = _disassemble(so, f"_pocl_kernel_{kernel}")
        loops = _loops(ins)
        listing = ()
        if loops:
            hot = max(loops, key=lambda l: (l.vector, l.instructions))
            first = next(k for k, (a, _, _) in enumerate(ins) if a == hot.start)
            listing = tuple(f"{m} {o}" for _, m, o in ins[first:first + hot.instructions])
        found.append(KernelCode(kernel, so.parent.name, tuple(loops), listing))
    return found


def pocl_cache_dir() -> Path:
    """Where PoCL keeps its compiled kernels: ``POCL_CACHE_DIR``, else its default under the XDG cache."""
    if os.environ.get("POCL_CACHE_DIR"):
        return Path(os.environ["POCL_CACHE_DIR"])
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "pocl" / "kcache"


_POCL_BUILD_HASH = re.compile(rb"([A-Z]{2}/[A-Z]{20,})\0")


def _specialisation(folder: Path, name: str, global_size: int | None) -> Path | None:
    """The ``<name>.so`` of a launch over ``global_size`` work-items: PoCL names a specialisation by its
    work-group size ("4096-1-1-goffs0", "-smallgrid" for small grids) and takes the work-group size as a
    divisor of the global size, so the largest such divisor made is the one; else the generic 0-0-0."""
    made = {}
    for so in folder.glob(f"*/{name}.so"):
        head = so.parent.name.split("-", 1)[0]
        if head.isdigit():
            made.setdefault(int(head), []).append(so)
    fits = [size for size in made if size and (global_size is None or global_size % size == 0)]
    if fits:
        return sorted(made[max(fits)], key=lambda so: "smallgrid" in so.parent.name)[0]
    return made.get(0, [None])[0]


def compiled_loop(program, name: str, global_size: int | None = None) -> LoopCount | None:
    """The work-item loop PoCL compiled for kernel ``name`` of a built ``program`` launched over
    ``global_size`` work-items, or None (not PoCL, not launched yet, or no loop): PoCL's program binary
    names its cache folder (its build hash, "XX/YYYY..."), which holds one ``<name>.so`` per
    specialisation (`_specialisation`); that one is read as `explain` reads its own."""
    if not is_pocl(program.context.devices[0]):
        return None
    try:
        binary = program.get_info(cl().program_info.BINARIES)[0]
    except cl().Error:  # a program that gives no binary: nothing to read
        return None
    m = _POCL_BUILD_HASH.search(bytes(binary[:4096]))
    if m is None:
        return None
    so = _specialisation(pocl_cache_dir() / m.group(1).decode() / name, name, global_size)
    if so is None:
        return None
    loops = _loops(_disassemble(so, f"_pocl_kernel_{name}"))
    return max(loops, key=lambda l: (l.vector, l.instructions)) if loops else None


def loop_width(program, name: str, global_size: int | None = None) -> str | None:
    """The widest registers `compiled_loop` uses: "zmm" (512-bit), "ymm", "xmm" (which scalar floating
    point uses too) or "gpr" (not vectorised), or None where it cannot be read."""
    loop = compiled_loop(program, name, global_size)
    return None if loop is None else loop.widest


_REMARK = re.compile(r"(loop not vectorized[^<\n]*|vectorized loop \([^)]*\)|'\w+' not inlined into '\w+' because [^<\n(]*)")


def explain(engine: str, size: int = 4096, rgb_ptm: bool = False, seconds: float = 3.0) -> Explanation:
    """Build, time and disassemble ``engine`` at ``size``^2 texels (see the module docstring)."""
    if engine not in ENGINES:
        raise KernelError(f"--explain takes one of {', '.join(ENGINES)}, got {engine!r}")
    if engine in _LRGB_ONLY and rgb_ptm:
        raise KernelError(f"the RGB-PTM benchmark has no {engine} engine: explain {engine} without --rgb")
    with tempfile.TemporaryDirectory(prefix="ptmsim-pocl-") as cache:
        env = dict(os.environ, POCL_CACHE_DIR=cache, POCL_LEAVE_KERNEL_COMPILER_TEMP_FILES="1",
                   POCL_VECTORIZER_REMARKS="1", PYTHONWARNINGS="ignore")
        root = str(Path(__file__).resolve().parent.parent)
        env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")

        def child(name: str, extra: dict) -> tuple[dict, subprocess.CompletedProcess]:
            result = Path(cache) / name
            cmd = [sys.executable, "-m", "kernels._explain_child", engine, str(size), str(int(rgb_ptm)),
                   str(seconds), str(result)]
            proc = subprocess.run(cmd, env=dict(env, **extra), capture_output=True, text=True, errors="replace")
            if proc.returncode != 0 or not result.exists():
                errors = [line for line in proc.stderr.splitlines() if "error" in line.lower()]
                tail = (errors or proc.stderr.strip().splitlines() or ["no output"])[0][-300:]
                raise KernelError(f"timing {engine} in a child process failed: {tail}")
            return json.loads(result.read_text()), proc

        timing, proc = child("timing.json", {})
        # Again on one PoCL thread (the same compiled kernel, from the cache): one core's rate.
        one_core, _ = child("timing-one-core.json", {"POCL_MAX_PTHREAD_COUNT": "1"})
        # The engine's own remarks: between the child's markers (the probe is built after it).
        text = proc.stdout + proc.stderr
        own = "".join(part.split("@@probe", 1)[0] for part in text.split("@@engine")[1:])
        remarks = collections.Counter(m.group(1).strip() for m in _REMARK.finditer(own))
        code = tuple(analyse_cache(Path(cache)))
    if not code:
        raise KernelError("PoCL left no compiled kernel in its cache folder: is the device PoCL's CPU driver?")
    e = Explanation(engine, rgb_ptm, size, code, dict(remarks), timing["engine"], timing["probe"],
                    timing["fraction"], os.cpu_count() or 1, nominal_ghz(), timing["ghz"], timing.get("device", ""),
                    one_core["engine"])
    return dataclasses.replace(e, port_model=port_model(e.engine_code.listing, target_cpu(e.device)))
