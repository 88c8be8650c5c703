"""Build and run the C oracles (the real x86 instructions) for the tests."""

from __future__ import annotations

import platform
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
FLAGS = ["-O1", "-mmmx", "-msse", "-msse2", "-mssse3"]


def require_x86_compiler(out_dir: Path, source: str) -> Path:
    """Compile ``source`` (in tests/oracle) into ``out_dir``.

    Off x86-64 the oracle cannot run: the test skips and says why. On x86-64
    a missing C compiler is a failure, not a skip.
    """
    if platform.machine().lower() not in ("x86_64", "amd64"):
        pytest.skip(f"the MMX/SSE oracle needs x86-64; this machine is {platform.machine()}")
    cc = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if cc is None:
        pytest.fail("no C compiler (cc, gcc or clang) on this x86-64 machine: the SIMD oracle cannot be built")
    exe = out_dir / Path(source).stem
    r = subprocess.run([cc, *FLAGS, "-o", str(exe), str(HERE / source)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.fail(f"building {source} failed:\n{r.stderr}")
    return exe


def run_pairs(exe: Path, op: str, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Feed (a, b) uint64 register pairs to the oracle; return its uint64 results."""
    data = np.stack([np.asarray(a, np.uint64), np.asarray(b, np.uint64)], axis=-1).astype("<u8").tobytes()
    r = subprocess.run([str(exe), op], input=data, capture_output=True)
    if r.returncode != 0:
        raise RuntimeError(f"oracle {op} failed: {r.stderr.decode()}")
    return np.frombuffer(r.stdout, dtype="<u8").astype(np.uint64)
