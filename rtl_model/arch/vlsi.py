"""`vlsi`: a frame-light hardware datapath with every wire a field (docs/datapath.md, "vlsi").

Also holds what `vlsi-texel` shares with it: the luminance and colour wires
(`output_wires`), the colour stage (`output_stage`, `fast_output`), their
bound (`output_error`) and their golden thresholds (`output_thresholds`).
"""

from __future__ import annotations

import functools

import numpy as np

from .._errors import ConfigError
from .._evaluation import Evaluation, FrameConstants
from .._exact import fits, round_dyadic
from .._fast import index_counter, run_tables
from .._formats import Format, Overflow, Rounding, requantise, requantise_mask, round_up
from .._wires import Wire, wire
from ._base import (OVERFLOW_CODE, ROUND_CODE, FrameArchitecture, OutputError, need, span, step, weight_errors,
                    weight_targets)

__all__ = ["Vlsi", "VLSI", "output_wires", "rgb_out_wire", "output_stage", "fast_output", "output_error", "output_thresholds",
           "output_defines", "validate_output", "divide_255"]

U8 = Format.u(8)
COLOR_NORMS = ("div255", "shift8")


# ---------------------------------------------------------------------------
# the luminance and colour wires vlsi and vlsi-texel share
# ---------------------------------------------------------------------------
def validate_output(cfg) -> None:
    need(isinstance(cfg.lum_int_bits, int) and 1 <= cfg.lum_int_bits <= 24,
         f"lum_int_bits {cfg.lum_int_bits} is outside 1..24")
    need(isinstance(cfg.lum_frac_bits, int) and 0 <= cfg.lum_frac_bits <= 24,
         f"lum_frac_bits {cfg.lum_frac_bits} is outside 0..24")
    need(cfg.color_norm in COLOR_NORMS, f"color_norm {cfg.color_norm!r} is not one of {', '.join(COLOR_NORMS)}")
    need(cfg.color_product_fmt.bits <= 52,
         f"colour product u{8 + cfg.lum_int_bits}.{cfg.lum_frac_bits} is wider than 52 bits")


def output_wires(cfg) -> list[Wire]:
    return [
        wire("lum", "texel", cfg.lum_fmt, rounding=cfg.lum_round.name, overflow=f"{cfg.lum_overflow.name} (counted)"),
        wire("color_product", "texel", cfg.color_product_fmt, rounding="exact", overflow="cannot", lanes=3,
             lrgb_only=True),
        wire("out", "texel", U8, rounding=f"{cfg.color_norm} {cfg.color_round.name}", overflow="SAT (counted)",
             lanes=3),
    ]


def rgb_out_wire(cfg) -> Wire:
    """An RGB PTM's out, per channel: its luminance requantised to a byte (`output_stage`)."""
    return wire("out", "texel", U8, rounding=f"requantise lum {cfg.color_round.name}", overflow="SAT (counted)")


def divide_255(p: np.ndarray, frac: int, rounding: Rounding) -> np.ndarray:
    """p / (255 * 2^frac) for p >= 0, rounded exactly with ``rounding``."""
    d = 255 << frac
    q, r = np.divmod(p, d)
    if not rounding.nearest:  # p >= 0: floor and toward zero agree
        return q
    # Ties (2r = d) compare as r = half of the divisor; p >= 0, so never "negative".
    return q + round_up(rounding, np.zeros_like(q, dtype=bool), q, 2 * r, d)


def _quotient(cfg, prod: np.ndarray) -> np.ndarray:
    """The colour product normalised (/255 exactly, or >> 8) and rounded, before the byte saturates."""
    if cfg.color_norm == "shift8":
        pf = cfg.color_product_fmt
        return requantise(prod, Format(pf.bits, pf.frac_bits + 8, False), Format(pf.bits, 0, False),
                          cfg.color_round, Overflow.SAT)[0]
    return divide_255(prod, cfg.lum_frac_bits, cfg.color_round)


def _colour(cfg, prod: np.ndarray) -> tuple[np.ndarray, int]:
    """Output bytes of colour products (the quotient saturated to a byte) and the saturations."""
    q = _quotient(cfg, prod)
    return np.minimum(q, 255), int(np.count_nonzero(q > 255))


def output_stage(cfg, lum: np.ndarray, rgb: np.ndarray | None, ev: Evaluation, keep: bool) -> np.ndarray:
    """lum (raw, lum_fmt) to output bytes: RGB x L normalised, or for RGB PTMs L itself as a byte."""
    if rgb is None:  # RGB PTM: each channel's luminance is its output
        out, n = requantise(lum, cfg.lum_fmt, U8, cfg.color_round, Overflow.SAT)
        ev.record("out", out, n, keep=keep)
        return out
    prod = rgb * lum[..., None]
    ev.record("color_product", prod, keep=keep)
    out, n = _colour(cfg, prod)
    ev.record("out", out, n, keep=keep)
    return out


#: The largest luminance wire whose colour stage is tabulated (2^14 x 256 bytes = 4 MB).
_TABLE_LUM_BITS = 14


@functools.lru_cache(maxsize=8)
def colour_table(cfg) -> tuple[np.ndarray, np.ndarray] | None:
    """The colour stage as a table, for a luminance wire of at most 2^14 values: ``out[l * 256 + r]``
    (uint8) is the stage's output for the product r x l, from the stage's own `_quotient` over
    every pair, and ``sat_from[l]`` the least r whose quotient saturated (256: none; the quotient
    grows with r). None for wider wires."""
    if cfg.lum_fmt.bits > _TABLE_LUM_BITS:
        return None
    lum = np.arange(cfg.lum_fmt.max_raw + 1, dtype=np.int64)[:, None]
    q = _quotient(cfg, lum * np.arange(256, dtype=np.int64)[None, :])
    saturated = q > 255
    sat_from = np.where(saturated.any(axis=1), saturated.argmax(axis=1), 256).astype(np.int16)
    return np.ascontiguousarray(np.minimum(q, 255).astype(np.uint8).reshape(-1)), sat_from


@functools.lru_cache(maxsize=8)
def colour_float(cfg) -> tuple[np.ndarray, np.float32] | None:
    """The colour stage as float32 arithmetic, for the configs where it is exact, else None:
    ``x = R * scale[L] + half`` (``scale[L] = float32(L) * float32(1 / d)``, d = 255 * 2^lum_frac
    or 2^(lum_frac + 8); half 0.5 for RND, 0 for TRN), saturated where ``x >= 256``, else the
    byte ``trunc(x)``. Exact is not argued but checked: every (L, R) pair is run through these
    float32 operations, as numpy runs them in `fast_output` (each correctly rounded, no fused
    multiply-add), and compared with `colour_table`, the stage's own integer arithmetic, bytes
    and saturations; one difference and the table is used instead. 2-3x faster than the
    table's 2 MB gather."""
    table = colour_table(cfg)
    if table is None or cfg.color_round not in (Rounding.TRN, Rounding.RND):
        return None
    flat, sat_from = table
    lf = cfg.lum_frac_bits
    d = (255 << lf) if cfg.color_norm == "div255" else (1 << (lf + 8))
    n_lum = cfg.lum_fmt.max_raw + 1
    scale = np.arange(n_lum).astype(np.float32) * np.float32(1.0 / d)
    half = np.float32(0.5 if cfg.color_round is Rounding.RND else 0.0)
    return (scale, half) if float_colour_is_exact(scale, half, flat, sat_from) else None


def float_colour_is_exact(scale: np.ndarray, half: np.float32, flat: np.ndarray, sat_from: np.ndarray) -> bool:
    """Every (L, R) pair through `float_colour`'s operations (the same ufuncs on the same dtypes,
    each correctly rounded) gives `colour_table`'s byte and saturation."""
    r = np.arange(256, dtype=np.uint8)
    x = np.empty((scale.size, 256), np.float32)
    np.multiply(r[None, :], scale[:, None], out=x)
    x += half
    saturated = x >= 256
    np.minimum(x, 255, out=x)
    got = np.empty(x.shape, np.uint8)
    got[...] = x  # numpy's float-to-integer conversion truncates, as `float_colour`'s store does
    return bool(np.array_equal(got.reshape(-1), flat) and np.array_equal(saturated, r[None, :] >= sat_from[:, None]))


def float_colour(scale_per_texel: np.ndarray, half: np.float32, rgb_chunk: np.ndarray, out: np.ndarray) -> int:
    """`colour_float`'s arithmetic on a chunk: scale (k,) float32 per texel, rgb (k, 3) uint8, into
    out (k, 3); returns the saturations."""
    x = np.empty(scale_per_texel.shape, np.float32)
    n = 0
    for ch in range(3):
        np.multiply(rgb_chunk[:, ch], scale_per_texel, out=x)
        x += half
        n += int(np.count_nonzero(x >= 256))
        np.minimum(x, 255, out=x)
        out[:, ch] = x
    return n


def fast_output(cfg, lum: np.ndarray, rgb_chunk: np.ndarray | None, out: np.ndarray) -> int:
    """The same on a chunk: lum (k,) or (3k,) for RGB PTMs, into out (k, 3) uint8; returns the saturations.

    For LRGB the colour stage is a table lookup where the luminance wire is narrow (`colour_table`:
    the stage's own arithmetic over every (L, R) pair, so the same bytes and counts; vlsi's whole
    fast path measured 18 -> 42 Mpixel/s at 2048^2 with it)."""
    if rgb_chunk is None:
        o, n = requantise(lum, cfg.lum_fmt, U8, cfg.color_round, Overflow.SAT)
        out[:] = o.reshape(-1, 3)
        return n
    fl = colour_float(cfg)
    if fl is not None:
        return float_colour(np.take(fl[0], lum), fl[1], rgb_chunk, out)
    table = colour_table(cfg)
    if table is None:
        o, n = _colour(cfg, rgb_chunk.astype(np.int64) * lum[:, None])
        out[:] = o
        return n
    flat, sat_from = table
    li = lum.astype(np.int32)
    row = li * 256
    thr = np.take(sat_from, li)
    n = 0
    for ch in range(3):
        r = rgb_chunk[:, ch]
        out[:, ch] = np.take(flat, row + r)
        n += int(np.count_nonzero(r >= thr))
    return n


def output_error(cfg, lrgb: bool, r_max: int) -> OutputError:
    lum_max = float(cfg.lum_fmt.real(cfg.lum_fmt.max_raw))
    wraps = cfg.lum_overflow is Overflow.WRAP
    if not lrgb:
        return OutputError(lum_max, 0.0, step(cfg.color_round) if cfg.lum_frac_bits > 0 else 0.0, wraps)
    norm = 0.0 if cfg.color_norm == "div255" else r_max * lum_max / (255 * 256)
    return OutputError(lum_max, norm, step(cfg.color_round), wraps)


def output_defines(cfg) -> dict[str, int]:
    lum = cfg.lum_fmt
    return dict(LUM_FRAC=lum.frac_bits, LUM_BITS=lum.bits, LUM_ROUND=ROUND_CODE[cfg.lum_round.name],
                LUM_OVF=OVERFLOW_CODE[cfg.lum_overflow.name], COLOR_DIV255=int(cfg.color_norm == "div255"),
                COLOR_ROUND=ROUND_CODE[cfg.color_round.name],
                # 32-bit colour arithmetic when it fits (+ 1: twice the remainder in the /255 rounding)
                COLOR_INT=int(cfg.color_product_fmt.bits + 1 <= 31))


def output_thresholds(cfg, ev: Evaluation) -> dict:
    st, out = ev.stages, {}
    acc, fmt = st["acc"], ev.formats["acc"]
    s = fmt.frac_bits - cfg.lum_frac_bits
    lum_max = cfg.lum_fmt.max_raw
    if s > 0:
        r = acc & ((1 << s) - 1)
        out["lum rounding tie, LSBs from it"] = (r - (1 << (s - 1)), [-1, 0, 1])
        pre = acc >> s
    else:
        pre = acc << (-s)
    out["lum saturation at 0"] = (pre, [-1, 0, 1])
    out["lum saturation at max (L above the wire)"] = (pre, [lum_max - 1, lum_max, lum_max + 1])
    sym = [fmt.min_raw + 1] if cfg.acc_overflow is Overflow.SAT_SYM else []  # where SAT_SYM starts
    out["acc saturation"] = (acc, [fmt.max_raw, fmt.min_raw, *sym])
    cp = st["color_product"]
    lf = cfg.lum_frac_bits
    if cfg.color_norm == "div255":
        d = 255 << lf
        out["colour /255 rounding tie, half-LSBs from it"] = (2 * (cp % d) - d, [-2, -1, 0, 1, 2])
        out["colour saturation at 255"] = (cp // d, [254, 255, 256])
    else:
        sh = lf + 8
        out["colour >> 8 rounding tie, LSBs from it"] = ((cp & ((1 << sh) - 1)) - (1 << (sh - 1)), [-1, 0, 1])
        out["colour saturation at 255"] = (cp >> sh, [254, 255, 256])
    return out


# ---------------------------------------------------------------------------
# vlsi
# ---------------------------------------------------------------------------
#: Most luminance classes `lum_classes` tabulates per frame (2^17 entries: a few ms to build).
_MAX_LUM_CLASSES = 1 << 17


class LumClasses:
    """vlsi's fast path from the accumulator on, as tables over the luminance's rounding classes.

    Where the accumulator cannot overflow (the sum's range, from the product tables, lies inside
    its wire) and lum_round floors after adding a constant (TRN: 0, RND: half an LSB), the
    luminance of an accumulator x depends only on its class (x + r) >> s (s: the LSBs the
    luminance drops). The table path adds ``r - m 2^s`` to the bias constant's offset (m: the
    frame's lowest class), so the accumulator it sums, shifted right by s, is the class minus m:
    an index from 0 into tables built from one accumulator per class by the stage's own
    `requantise`. Events are counted by index (`index_counter`); the acc stage counts none
    because no sum of this frame can overflow it. Measured 55 -> 70-82 Mpixel/s at 2048^2."""

    def __init__(self, cfg, s: int, offset: int, lum: np.ndarray, lum_over: np.ndarray):
        self.cfg, self.s, self.offset, self.lum = cfg, s, offset, lum
        self.count_lum = index_counter(lum_over)
        out, over = requantise_mask(lum, cfg.lum_fmt, U8, cfg.color_round, Overflow.SAT)
        self.out8, self.count_out8 = out.astype(np.uint8), index_counter(over)  # RGB PTMs: L is the output
        fl, table = colour_float(cfg), colour_table(cfg)
        self.row = self.scale = None
        if fl is not None:
            self.scale, self.half = np.take(fl[0], lum), fl[1]  # each class's float32 colour scale
        elif table is not None:
            self.flat, sat_from = table
            self.row = (lum * 256).astype(np.int32)  # each class's row of the colour table
            self.sat_from = np.take(sat_from, lum)  # each class's least R whose colour saturates

    def finish(self, acc, rgb_chunk, out):
        acc >>= self.s
        idx = acc  # the class index, j - m
        ev = {"acc": 0, "lum": self.count_lum(idx)}
        if rgb_chunk is None:
            out[:] = np.take(self.out8, idx).reshape(-1, 3)
            ev["out"] = self.count_out8(idx)
        elif self.scale is not None:
            ev["out"] = float_colour(np.take(self.scale, idx), self.half, rgb_chunk, out)
        elif self.row is None:
            ev["out"] = fast_output(self.cfg, np.take(self.lum, idx), rgb_chunk, out)
        else:
            row, thr, n = np.take(self.row, idx), np.take(self.sat_from, idx), 0
            for ch in range(3):
                r = rgb_chunk[:, ch]
                out[:, ch] = np.take(self.flat, row + r)
                n += int(np.count_nonzero(r >= thr))
            ev["out"] = n
        return ev


def lum_classes(cfg, per_byte: list[np.ndarray], k: int, acc_fmt: Format, exact_fmt: Format) -> LumClasses | None:
    """The class tables for one frame (see `LumClasses`), or None where they do not apply."""
    lo = sum(int(t.min()) for t in per_byte) - k
    hi = sum(int(t.max()) for t in per_byte) - k
    s = acc_fmt.frac_bits - cfg.lum_frac_bits
    if (exact_fmt.frac_bits != acc_fmt.frac_bits or not (acc_fmt.min_raw <= lo and hi <= acc_fmt.max_raw)
            or cfg.acc_overflow is Overflow.SAT_SYM and lo == acc_fmt.min_raw  # SAT_SYM's own event
            or cfg.lum_round not in (Rounding.TRN, Rounding.RND) or s <= 0):
        return None
    r = (1 << (s - 1)) if cfg.lum_round is Rounding.RND else 0
    m = (lo + r) >> s
    n = ((hi + r) >> s) - m + 1
    if n > _MAX_LUM_CLASSES:
        return None
    j = np.arange(n, dtype=np.int64)
    rep = np.clip(((j + m) << s) - r, lo, hi)  # a sum in class j (the first class starts at lo)
    assert np.array_equal(((rep + r) >> s) - m, j)
    lum, over = requantise_mask(rep, acc_fmt, cfg.lum_fmt, cfg.lum_round, cfg.lum_overflow)
    return LumClasses(cfg, s, -k + r - (m << s), lum, over)


def product_bits(cfg) -> int:
    """Bits kept of each u8 x weight product (None: all weight_bits + 8, exact)."""
    return cfg.weight_bits + 8 if cfg.product_bits is None else cfg.product_bits


def acc_bits(cfg) -> int:
    """The accumulator's width (None: product bits + 4, enough for six products and K)."""
    return product_bits(cfg) + 4 if cfg.acc_bits is None else cfg.acc_bits


def k_bits(cfg) -> int:
    """The bias constant register: one bit narrower than the accumulator, and at least product bits + 3
    (which holds K for every bias in 0..255)."""
    return max(product_bits(cfg) + 3, acc_bits(cfg) - 1)


def exact_sum_bits(cfg) -> int:
    """Holds sum(products) - K exactly for any K that fits its register: six products are below
    3 x 2^pb in magnitude and |K| <= 2^(kb-1), so one bit above the wider of pb + 3 and kb."""
    return max(product_bits(cfg) + 4, k_bits(cfg) + 1)


class Vlsi(FrameArchitecture):
    name = "vlsi"
    description = "frame-light hardware datapath, every wire a field (default L up to 511, exact /255)"
    fixed: dict = {}
    free = frozenset({"weight_bits", "weight_shift", "weight_round", "product_bits", "product_round", "acc_bits",
                      "acc_overflow", "lum_int_bits", "lum_frac_bits", "lum_round", "lum_overflow", "color_norm",
                      "color_round"})
    shift_range = (0, 40)
    kernel_header = "arch_vlsi.h"
    event_stages = ("acc", "lum", "out")
    lum_stage = "lum"
    pre_luminance = ("weights", "acc")

    def validate(self, cfg) -> None:
        validate_output(cfg)
        wb = cfg.weight_bits
        need(isinstance(wb, int) and 2 <= wb <= 32, f"weight_bits {wb!r} is outside 2..32")
        self.validate_shift(cfg)
        full = wb + 8
        # At 9 bits or more the largest product, 255 x 2^(product_bits - 9), is an integer
        # below 2^(product_bits - 1), so dropping LSBs cannot round it out of range.
        pb = cfg.product_bits
        need(pb is None or (isinstance(pb, int) and 9 <= pb <= full),
             f"product_bits {pb} is outside 9..{full} (weight_bits + 8 is the exact u8 x weight product; below 9 "
             "bits rounding could overflow it)")
        pw, aw = product_bits(cfg), acc_bits(cfg)
        need(pw <= aw <= 60, f"acc_bits {aw} must be at least the product width ({pw}) and at most 60")
        drop = full - pw
        # With F = 0 the accumulator's LSB weighs 2^drop; moving it to the luminance
        # wire then shifts left by drop + lum_frac_bits, which the host must hold.
        need(aw + drop + cfg.lum_frac_bits <= 62,
             f"acc_bits {aw} + dropped product bits {drop} + lum_frac_bits {cfg.lum_frac_bits} exceed the host's 62 "
             "bits at weight shift 0")

    def wires(self, cfg) -> list[Wire]:
        wb, pw, aw = cfg.weight_bits, product_bits(cfg), acc_bits(cfg)
        drop = wb + 8 - pw
        return [
            wire("weight_shift", "frame", Format.u(6), rounding="per frame (rule) or weight_shift", note="(0..40)"),
            wire("weights", "frame", bits=wb, signed=True, frac_from_shift=0,
                 rounding=f"{cfg.weight_round.name} (exact)", overflow="SAT (counted); never under the per-frame F",
                 lanes=6),
            wire("bias_constant", "frame", bits=k_bits(cfg), signed=True, frac_from_shift=-drop,
                 rounding="exact" if drop == 0 else "RND (exact, to product units)", overflow="refused if it does not fit"),
            wire("products", "texel", bits=pw, signed=True, frac_from_shift=-drop,
                 rounding="exact" if drop == 0 else f"{cfg.product_round.name} (drop {drop})", overflow="cannot",
                 lanes=6),
            wire("acc", "texel", bits=aw, signed=True, frac_from_shift=-drop, rounding="exact (sum - K)",
                 overflow=f"{cfg.acc_overflow.name} (counted)"),
        ] + output_wires(cfg)

    def rgb_out_wire(self, cfg) -> Wire:
        return rgb_out_wire(cfg)

    def _registers(self, cfg, targets, bias, f: int):
        wb = cfg.weight_bits
        lo, hi = -(1 << (wb - 1)), (1 << (wb - 1)) - 1
        raw = [round_dyadic(x, f, cfg.weight_round) for x in targets]
        w = [min(max(v, lo), hi) for v in raw]
        k = sum(b * wi for b, wi in zip(bias, w))  # exact, fraction F
        drop = wb + 8 - product_bits(cfg)
        k = round_dyadic((k, 0), -drop, Rounding.RND)  # in the units of the narrowed products
        return raw, w, k

    def frame_constants(self, cfg, scale, bias, lu, lv) -> FrameConstants:
        targets = weight_targets(scale, lu, lv)
        bias = [int(b) for b in bias]
        kb = k_bits(cfg)

        def qualifies(f: int) -> bool:
            raw, w, k = self._registers(cfg, targets, bias, f)
            return raw == w and fits(k, kb)

        f, ok = self.choose_shift(cfg, qualifies, targets, cfg.weight_bits, cfg.weight_round)
        raw, w, k = self._registers(cfg, targets, bias, f)
        if not fits(k, kb):
            raise ConfigError(f"{cfg.name}: the bias constant K = {k} at weight shift {f} does not fit its s{kb} "
                              f"register (-2^{kb - 1}..2^{kb - 1}-1); K = sum(bias_i W_i) for biases {bias} "
                              "(biases in 0..255 always fit; a wider acc_bits widens the register)", field="bias")
        return FrameConstants(f, tuple(w), k, sum(a != b for a, b in zip(raw, w)), Format(cfg.weight_bits, f, True),
                              0, weight_errors(targets, w, f), ok, tuple(bias))

    def _products(self, cfg, fc: FrameConstants, c, formats):
        full = Format(cfg.weight_bits + 8, fc.shift, True)
        return requantise(c * np.array(fc.weights), full, formats["products"], cfg.product_round, Overflow.SAT)[0]

    def stages(self, cfg, c, rgb, fc, ev, keep):
        products = self._products(cfg, fc, c, ev.formats)
        ev.record("products", products, keep=keep)
        acc_fmt = ev.formats["acc"]
        exact_fmt = Format(exact_sum_bits(cfg), acc_fmt.frac_bits, True)
        acc, n = requantise(products.sum(axis=-1) - fc.bias_constant, exact_fmt, acc_fmt, Rounding.TRN,
                            cfg.acc_overflow)
        ev.record("acc", acc, n, keep=keep)
        lum, n = requantise(acc, acc_fmt, cfg.lum_fmt, cfg.lum_round, cfg.lum_overflow)
        ev.record("lum", lum, n, keep=keep)
        return output_stage(cfg, lum, rgb, ev, keep)

    def colour_stages(self, cfg, lum, rgb, fc, ev, keep):
        return output_stage(cfg, lum, rgb, ev, keep)

    def fast_colour_stages(self, cfg, lum, rgb_chunk, out):
        return {"out": fast_output(cfg, lum, rgb_chunk, out)}

    def fast(self, cfg, coeffs, rgb, fc):
        formats = self.formats(cfg, fc.shift)
        byte = np.arange(256, dtype=np.int64)
        full = Format(cfg.weight_bits + 8, fc.shift, True)
        per_byte = [requantise(byte * w, full, formats["products"], cfg.product_round, Overflow.SAT)[0]
                    for w in fc.weights]
        acc_fmt = formats["acc"]
        exact_fmt = Format(exact_sum_bits(cfg), acc_fmt.frac_bits, True)
        classes = lum_classes(cfg, per_byte, fc.bias_constant, acc_fmt, exact_fmt)
        if classes is not None:
            return run_tables(coeffs, rgb, per_byte, classes.offset, classes.finish)

        def finish(acc, rgb_chunk, out):
            a, n_acc = requantise(acc.astype(np.int64), exact_fmt, acc_fmt, Rounding.TRN, cfg.acc_overflow)
            lum, n_lum = requantise(a, acc_fmt, cfg.lum_fmt, cfg.lum_round, cfg.lum_overflow)
            return {"acc": n_acc, "lum": n_lum, "out": fast_output(cfg, lum, rgb_chunk, out)}

        return run_tables(coeffs, rgb, per_byte, -fc.bias_constant, finish)

    def lum_error(self, cfg, p, fc, lu, lv):
        f = fc.shift
        drop = cfg.weight_bits + 8 - product_bits(cfg)
        unit = 2.0 ** (drop - f)
        shift = f - drop - cfg.lum_frac_bits
        return {"weights": sum(span(int(b)) * abs(e) for b, e in zip(p.bias, fc.weight_errors)),
                "products": 6 * step(cfg.product_round) * unit if drop else 0.0,
                "bias_constant": 0.5 * unit if drop else 0.0,
                "lum_round": step(cfg.lum_round) * 2.0 ** -cfg.lum_frac_bits if shift > 0 else 0.0}

    def output_error(self, cfg, lrgb, r_max):
        return output_error(cfg, lrgb, r_max)

    def kernel_defines(self, cfg) -> dict[str, int]:
        w = {x.stage: x for x in self.wires(cfg)}
        return dict(output_defines(cfg), ACC_BITS=w["acc"].bits, ACC_OVF=OVERFLOW_CODE[cfg.acc_overflow.name],
                    PRODUCT_ROUND=ROUND_CODE[cfg.product_round.name],
                    PRODUCT_DROP=cfg.weight_bits + 8 - w["products"].bits,
                    # weights that fit s16: the kernel says so, and LLVM multiplies with vpmaddwd
                    WEIGHT16=int(cfg.weight_bits <= 16))

    def kernel_frame_defines(self, cfg, consts) -> dict[str, int]:
        """LUM_INT = 1 when every value of the luminance path of this frame fits a 32-bit lane
        with a bit to spare (<= 30 bits: the wire operations form 1 << bits): the raw products,
        the exact sum minus K, the accumulator, the shifter's output (a left shift adds its count)
        and the luminance wire; and the shifter's right shift stays below 31 (OpenCL takes shift
        counts modulo the lane width). 16 lanes to a vector instead of 8, and vpmulld instead of
        vpmullq: measured 1.6x faster (docs/kernels.md)."""
        s = consts.shift - (cfg.weight_bits + 8 - product_bits(cfg)) - cfg.lum_frac_bits
        fits = (cfg.weight_bits + 8 <= 30 and exact_sum_bits(cfg) <= 30 and acc_bits(cfg) - min(s, 0) <= 30
                and cfg.lum_fmt.bits <= 30 and s <= 30)
        return {"LUM_INT": int(fits)}

    def thresholds(self, cfg, ev):
        return output_thresholds(cfg, ev)


VLSI = Vlsi()
