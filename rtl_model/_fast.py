"""The table-driven fast path the frame-light architectures share (docs/datapath.md, "How the model runs").

With the light constant over the frame, each coefficient's contribution to
the accumulator is a function of its byte, so per frame an architecture
tabulates it (`per_byte`: six arrays of 256). Two coefficients at once are
indexed by the pair of bytes read as one little-endian uint16 (65536 entries,
in L2 cache): a texel's accumulator is three table reads and two adds. The
architecture's ``finish`` turns a chunk of accumulators into output bytes with
the same integer operations as its stage model, in cache-sized chunks on every
core (numpy releases the GIL). Architectures test their own fast path against
their stage model, bit for bit, events included.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from typing import Callable

import numpy as np

__all__ = ["accumulator_dtype", "run_tables", "map_chunks", "clamp_counted", "clamp_nested_counted", "index_counter"]

_CHUNK = 1 << 18  # texels per chunk: measured best on the 2-core dev machine (163 vs 125 Mpixel/s at 1 << 16)
_POOL: ThreadPoolExecutor | None = None
_PAIR_LO = np.arange(65536) & 0xFF
_PAIR_HI = np.arange(65536) >> 8


def _pool() -> ThreadPoolExecutor:
    global _POOL
    if _POOL is None:
        _POOL = ThreadPoolExecutor(max_workers=os.cpu_count() or 1, thread_name_prefix="rtl_model")
    return _POOL


def accumulator_dtype(per_byte: list[np.ndarray], offset: int):
    """int32 when every sum of one entry per table plus ``offset`` stays inside it, else int64."""
    lo = sum(int(t.min()) for t in per_byte) + offset
    hi = sum(int(t.max()) for t in per_byte) + offset
    return np.int32 if -(2**31) <= lo and hi < 2**31 else np.int64


def run_tables(coeffs: np.ndarray, rgb: np.ndarray | None, per_byte: list[np.ndarray], offset: int,
               finish: Callable, dtype=None):
    """``(image uint8 (H, W, 3), events)``: the accumulator ``sum_i per_byte[i][c_i] + offset``
    per texel and polynomial, then ``finish(acc, rgb_chunk, out_chunk)`` -> events, which writes
    the k texels' output bytes into ``out_chunk`` (k, 3) uint8 (in place: no copy per chunk).

    ``acc`` holds k texels' accumulators (k x 3 for RGB PTMs, channel-minor);
    ``rgb_chunk`` is their (k, 3) colour bytes, or None for RGB PTMs."""
    dtype = dtype or accumulator_dtype(per_byte, offset)
    tables = [(per_byte[2 * k][_PAIR_LO] + per_byte[2 * k + 1][_PAIR_HI]).astype(dtype) for k in range(3)]
    tables[0] += offset
    h, w = coeffs.shape[:2]
    pairs = np.ascontiguousarray(coeffs).reshape(-1, 6).view("<u2")  # (texels x polys, 3) byte pairs
    polys = 1 if rgb is not None else 3
    n = h * w
    out = np.empty((n, 3), dtype=np.uint8)
    rgb_flat = rgb.reshape(-1, 3) if rgb is not None else None

    def chunk(s: int, e: int) -> dict:
        idx = pairs[s * polys: e * polys]
        # np.take is several times faster than fancy indexing for a gather.
        acc = np.take(tables[0], idx[:, 0])
        acc += np.take(tables[1], idx[:, 1])
        acc += np.take(tables[2], idx[:, 2])
        return finish(acc, None if rgb_flat is None else rgb_flat[s:e], out[s:e])

    return out.reshape(h, w, 3), map_chunks(n, chunk, _CHUNK)


def map_chunks(n: int, chunk: Callable[[int, int], dict], size: int) -> dict[str, int]:
    """Run ``chunk(start, stop)`` over 0..n in pieces of ``size`` on every core; the events they
    return, summed."""
    events: dict[str, int] = {}
    for ev in _pool().map(lambda s: chunk(s, min(n, s + size)), range(0, n, size)):
        for k, v in ev.items():
            events[k] = events.get(k, 0) + int(v)
    return events


def clamp_counted(x: np.ndarray, lo: int, hi: int) -> tuple[np.ndarray, int]:
    """``clip(x, lo, hi)`` and how many values it changed (x unchanged when none)."""
    mn, mx = int(x.min()), int(x.max())
    if lo <= mn and mx <= hi:
        return x, 0
    return np.clip(x, lo, hi), int(np.count_nonzero((x < lo) | (x > hi)))


def clamp_nested_counted(x: np.ndarray, outer: tuple[int, int], inner: tuple[int, int]
                         ) -> tuple[np.ndarray, int, int]:
    """``clip(clip(x, *outer), *inner)`` (inner inside outer: the same as ``clip(x, *inner)``),
    clipped in place in ``x``, and how many values each clamp changed: the values outside outer,
    and outside inner (a value the outer clamp moves stays outside inner). One min and one max
    reduction; a count only for a side some value passes."""
    (lo_o, hi_o), (lo_i, hi_i) = outer, inner
    mn, mx = int(x.min()), int(x.max())
    n_outer = n_inner = 0
    if mn < lo_i:
        n_inner += int(np.count_nonzero(x < lo_i))
        n_outer += int(np.count_nonzero(x < lo_o)) if mn < lo_o else 0
    if mx > hi_i:
        n_inner += int(np.count_nonzero(x > hi_i))
        n_outer += int(np.count_nonzero(x > hi_o)) if mx > hi_o else 0
    if n_inner:
        np.clip(x, lo_i, hi_i, out=x)
    return x, n_outer, n_inner


def index_counter(flagged: np.ndarray) -> Callable[[np.ndarray], int]:
    """A function counting the indices (into a table) whose entry is ``flagged`` (bool per entry):
    nothing when no entry is, two comparisons when the flagged entries are the two ends
    (``j < a`` or ``j > b``: an overflow of a value that grows with j), else a lookup."""
    ok = np.flatnonzero(~flagged)
    if ok.size == 0:
        return lambda idx: int(idx.size)
    a, b = int(ok[0]), int(ok[-1])
    if not flagged.any():
        return lambda idx: 0
    if ok.size == b - a + 1:  # flagged exactly outside a..b
        def ends(idx):
            if idx.size == 0 or (a <= idx.min() and idx.max() <= b):  # two reductions, no temporaries
                return 0
            return int(np.count_nonzero(idx < a)) + int(np.count_nonzero(idx > b))
        return ends
    return lambda idx: int(np.count_nonzero(np.take(flagged, idx)))
