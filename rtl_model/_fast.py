"""The untraced fast path of the frame-light datapaths (mmx, mmx16, vlsi).

Same arithmetic as `_datapath`, reorganised for speed, and checked against it
bit for bit (tests/test_rtl_model_fast.py). With the light constant over the
frame, each coefficient's contribution is a function of its byte, so per
frame the model tabulates it: two coefficients at once, indexed by the pair
of bytes read as one little-endian uint16 (65536 entries, in L2 cache). A
texel's accumulator is then three table reads and two adds; the stages after
it run on int32 in cache-sized chunks, on every core (numpy releases the GIL).

Where a stage could saturate in a way whose order matters (mmx16's PADDSW
with a fixed shift) or an accumulator could leave int32, `fast_run` returns
None and the caller uses the lane-by-lane model.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ._config import DatapathConfig
from ._datapath import FrameConstants, _divide_255
from ._formats import Format, Overflow, Rounding, requantise

__all__ = ["fast_run"]

_CHUNK = 1 << 18  # texels per chunk: measured best on the 2-core dev machine (163 vs 125 Mpixel/s at 1 << 16)
_POOL: ThreadPoolExecutor | None = None
_PAIR_LO = np.arange(65536) & 0xFF
_PAIR_HI = np.arange(65536) >> 8


def _pool() -> ThreadPoolExecutor:
    global _POOL
    if _POOL is None:
        _POOL = ThreadPoolExecutor(max_workers=os.cpu_count() or 1, thread_name_prefix="rtl_model")
    return _POOL


def _per_byte(cfg: DatapathConfig, fc: FrameConstants, bias) -> list[np.ndarray] | None:
    """Each coefficient's contribution to the accumulator, for c = 0..255 (int64)."""
    c = np.arange(256, dtype=np.int64)
    w = fc.weights
    if cfg.arch == "mmx":
        return [c * w[i] for i in range(6)]
    if cfg.arch == "mmx16":
        # PSUBW bias, PSLLW 7, PMULHW: floor((c - b) * 128 * W / 2^16), all exact in 16 bits for b in 0..255.
        return [((c - int(bias[i])) * 128 * w[i]) >> 16 for i in range(6)]
    drop = cfg.weight_bits + 8 - cfg.product_width
    full = Format(cfg.weight_bits + 8, fc.shift, True)
    prod = Format(cfg.product_width, fc.shift - drop, True)
    return [requantise(c * w[i], full, prod, cfg.product_round, Overflow.SAT)[0] for i in range(6)]


def fast_run(coeffs: np.ndarray, rgb: np.ndarray | None, bias, fc: FrameConstants, cfg: DatapathConfig):
    """``(image uint8 (H, W, 3), overflow events)``, or None where only the lane model is exact."""
    t = _per_byte(cfg, fc, bias)
    offset = 0
    if cfg.arch == "mmx":
        offset = -fc.bias_constant  # PSUBD K, folded into the first table
    elif cfg.arch == "mmx16":
        offset = fc.round_offset
        # Exact only if no partial sum of PADDSW can saturate, in any order.
        if sum(int(np.abs(x).max()) for x in t) + offset > 32767:
            return None
    peak = sum(int(np.abs(x).max()) for x in t) + abs(offset)
    acc_dtype = np.int32 if peak < 2**31 else np.int64
    if cfg.arch == "mmx" and acc_dtype is np.int64:
        return None  # PSUBD would wrap; leave that to the lane model
    tables = [(t[2 * k][_PAIR_LO] + t[2 * k + 1][_PAIR_HI]).astype(acc_dtype) for k in range(3)]
    tables[0] += offset

    lrgb = rgb is not None
    h, w = coeffs.shape[:2]
    pairs = np.ascontiguousarray(coeffs).reshape(-1, 6).view("<u2")  # (texels x polys, 3) byte pairs
    polys = 1 if lrgb else 3
    n = h * w
    out = np.empty((n, 3), dtype=np.uint8)
    rgb_flat = rgb.reshape(-1, 3) if lrgb else None

    def chunk(s: int) -> dict:
        e = min(n, s + _CHUNK)
        idx = pairs[s * polys: e * polys]
        # np.take is several times faster than fancy indexing for a gather.
        acc = np.take(tables[0], idx[:, 0])
        acc += np.take(tables[1], idx[:, 1])
        acc += np.take(tables[2], idx[:, 2])
        lum8, ev = _luminance(acc, fc, cfg)
        if polys == 3 and cfg.arch in ("mmx", "mmx16"):
            out[s:e] = lum8.reshape(-1, 3)  # RGB PTM: each channel's L is its output
        elif polys == 3:
            o, n_out = requantise(lum8, cfg.lum_fmt, Format.u(8), cfg.color_round, Overflow.SAT)
            out[s:e] = o.reshape(-1, 3)
            ev["out"] = n_out
        elif cfg.arch in ("mmx", "mmx16"):
            lum16 = lum8.astype(np.uint16)
            prod = np.empty(e - s, dtype=np.uint16)
            for ch in range(3):  # channel by channel: numpy is slow on a length-3 inner axis
                np.multiply(rgb_flat[s:e, ch], lum16, out=prod)  # PMULLW: exact, below 2^16
                np.right_shift(prod, 8, out=prod)  # PSRLW 8
                out[s:e, ch] = prod
        else:
            o, n_out = _vlsi_colour(rgb_flat[s:e], lum8, cfg)
            out[s:e] = o
            ev["out"] = ev.get("out", 0) + n_out
        return ev

    events: dict[str, int] = {"weights": fc.weight_saturations}
    for ev in _pool().map(chunk, range(0, n, _CHUNK)):
        for k, v in ev.items():
            events[k] = events.get(k, 0) + v
    return out.reshape(h, w, 3), events


def _clamp_counted(x: np.ndarray, lo: int, hi: int) -> tuple[np.ndarray, int]:
    mn, mx = int(x.min()), int(x.max())
    if lo <= mn and mx <= hi:
        return x, 0
    return np.clip(x, lo, hi), int(np.count_nonzero((x < lo) | (x > hi)))


def _luminance(acc: np.ndarray, fc: FrameConstants, cfg: DatapathConfig):
    """acc (chunk) to the luminance wire; for mmx/mmx16 the u8 L, for vlsi the lum raw value."""
    if cfg.arch == "mmx":
        acc >>= fc.shift  # PSRAD (RND folded into K)
        lum16, n16 = _clamp_counted(acc, -32768, 32767)  # PACKSSDW
        lum8, n8 = _clamp_counted(lum16, 0, 255)  # PACKUSWB
        return lum8.astype(np.uint8), {"lum16": n16, "lum8": n8}
    if cfg.arch == "mmx16":
        acc >>= fc.shift - 9  # PSRAW
        lum8, n8 = _clamp_counted(acc, 0, 255)
        return lum8.astype(np.uint8), {"lum8": n8}
    drop = cfg.weight_bits + 8 - cfg.product_width
    acc_full = acc.astype(np.int64) - fc.bias_constant
    acc_fmt = Format(cfg.acc_width, fc.shift - drop, True)
    acc_v, n_acc = requantise(acc_full, Format(cfg.product_width + 4, fc.shift - drop, True), acc_fmt, Rounding.TRN,
                              cfg.acc_overflow)
    lum, n_lum = requantise(acc_v, acc_fmt, cfg.lum_fmt, cfg.lum_round, cfg.lum_overflow)
    return lum, {"acc": n_acc, "lum": n_lum}


def _vlsi_colour(rgb: np.ndarray, lum: np.ndarray, cfg: DatapathConfig):
    prod = rgb.astype(np.int64) * lum[:, None]
    lf = cfg.lum_fmt
    if cfg.color_norm == "shift8":
        pf = cfg.color_product_fmt
        return requantise(prod, Format(pf.bits, pf.frac_bits + 8, False), Format.u(8), cfg.color_round, Overflow.SAT)
    q = _divide_255(prod, lf.frac_bits, cfg.color_round)
    o = np.minimum(q, 255)
    return o, int(np.count_nonzero(q > 255))
