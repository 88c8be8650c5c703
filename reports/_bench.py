"""Throughput benchmarks: every figure measured in the same run, on the machine named.

Each engine is warmed up, then repeated until at least ``min_seconds`` have
passed; the figure is the mean time per frame over those repeats.
"""

from __future__ import annotations

import dataclasses
import os
import platform
import time
from typing import Callable

import numpy as np

import ptm
import rtl_model

__all__ = ["SEED_MPIXELS", "Figure", "bench_ptm", "time_engine", "numpy_engines", "run_bench", "machine_name"]

#: The seed's MMX figure: 6.5 Mpixel/s on a 1 GHz CPU (software only).
SEED_MPIXELS = 6.5


@dataclasses.dataclass(frozen=True)
class Figure:
    engine: str
    size: int  # texels per side
    seconds_per_frame: float
    repeats: int

    @property
    def mpixels_per_s(self) -> float:
        return self.size * self.size / self.seconds_per_frame / 1e6

    def as_dict(self) -> dict:
        return {"engine": self.engine, "size": self.size, "texels": self.size * self.size,
                "seconds_per_frame": self.seconds_per_frame, "repeats": self.repeats,
                "mpixels_per_s": self.mpixels_per_s}


def machine_name() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.machine()}"


def bench_ptm(size: int, seed: int = 0) -> ptm.Ptm:
    """A random LRGB PTM with HP's tablet scale and bias (every texel different, no cache luck)."""
    rng = np.random.default_rng(seed)
    return ptm.Ptm(rng.integers(0, 256, (size, size, 6), dtype=np.uint8),
                   rng.integers(0, 256, (size, size, 3), dtype=np.uint8),
                   np.full(6, 2.0), np.array([160, 160, 160, 127, 127, 0]))


def time_engine(name: str, size: int, frame: Callable[[int], object], min_seconds: float = 0.3) -> Figure:
    """Warm up ``frame`` once, then repeat it (with a frame index) until ``min_seconds`` have passed."""
    frame(0)
    repeats, start = 0, time.perf_counter()
    while True:
        frame(repeats + 1)
        repeats += 1
        elapsed = time.perf_counter() - start
        if elapsed >= min_seconds:
            return Figure(name, size, elapsed / repeats, repeats)


def _light(i: int) -> tuple[float, float]:
    """A different light each frame, so nothing can be reused between frames."""
    t = 0.7 * i
    return (0.6 * float(np.cos(t)), 0.6 * float(np.sin(t)))


def numpy_engines(p: ptm.Ptm) -> dict[str, Callable[[int], object]]:
    engines = {"numpy float64 reference": lambda i: ptm.relight(p, _light(i))}
    for name in rtl_model.PRESETS:
        cfg = rtl_model.preset(name)
        engines[f"numpy model {name}"] = (lambda c: lambda i: rtl_model.evaluate(p, _light(i), c))(cfg)
    return engines


def run_bench(sizes: list[int], min_seconds: float = 0.3, engines=numpy_engines, progress=None) -> list[Figure]:
    figures = []
    for size in sizes:
        p = bench_ptm(size)
        for name, frame in engines(p).items():
            figures.append(time_engine(name, size, frame, min_seconds))
            if progress:
                progress(figures[-1])
    return figures
