"""`mmx`: the seed's MMX datapath (docs/datapath.md, "mmx").

Built only from the instructions of docs/simd-semantics.md, four 16-bit lanes
to a 64-bit register: PMADDWD into s32 with the bias folded into one frame
constant, PSRAD to an integer L, PACKSSDW and PACKUSWB (L clamped to 0..255),
then PMULLW and PSRLW 8 per colour channel. The luminance half
(`luminance16`) is shared with `mmx-wide`; the colour half (`colour`) with
`mmx16`.
"""

from __future__ import annotations

import numpy as np

from .. import _simd as simd
from .._errors import ConfigError
from .._evaluation import Evaluation, FrameConstants
from .._exact import fits, round_dyadic
from .._fast import clamp_nested_counted, run_tables
from .._formats import Format, Rounding
from .._wires import Wire, wire
from ._base import FrameArchitecture, OutputError, need, span, step, weight_errors, weight_targets

__all__ = ["Mmx", "MMX", "luminance16", "colour", "fast_colour", "lum_acc_range"]

S16, S32, U8, U16 = Format.s(16), Format.s(32), Format.u(8), Format.u(16)


def lum_acc_range(weights, k: int) -> tuple[int, int]:
    """The exact extremes of ``acc - K`` over every coefficient byte (each c_i in 0..255 alone)."""
    lo = sum(min(0, 255 * w) for w in weights) - k
    hi = sum(max(0, 255 * w) for w in weights) - k
    return lo, hi


def front_wires(cfg) -> list[Wire]:
    """Frame registers and the luminance wires up to lum16, shared by mmx and mmx-wide."""
    rnd = cfg.lum_round is Rounding.RND
    return [
        wire("weight_shift", "frame", Format.u(5), rounding="per frame (rule) or weight_shift",
             note="(0..30)"),
        wire("weights", "frame", bits=16, signed=True, frac_from_shift=0, rounding="RND (exact)",
             overflow="SAT (counted); never under the per-frame F", lanes=6),
        wire("bias_constant", "frame", bits=32, signed=True, frac_from_shift=0,
             rounding="exact" + (", minus 2^(F-1) (folds RND)" if rnd else ""), overflow="refused if it does not fit"),
        wire("coeff_words", "texel", U16, rounding="PUNPCKLBW/PUNPCKHBW with zero", note="(0..255)", lanes=6),
        wire("madd_pairs", "texel", bits=32, signed=True, frac_from_shift=0, rounding="exact (PMADDWD)",
             overflow="cannot: |pair| < 2^24", lanes=3),
        wire("acc", "texel", bits=32, signed=True, frac_from_shift=0, rounding="exact (PADDD)",
             overflow="cannot: |acc| < 2^25.6"),
        wire("lum_acc", "texel", bits=32, signed=True, frac_from_shift=0, rounding="exact (PSUBD K)",
             overflow="WRAP (counted); never under the per-frame F"),
        wire("lum32", "texel", S32, rounding="PSRAD F: " + ("RND (folded into K)" if rnd else "TRN")),
        wire("lum16", "texel", S16, rounding="PACKSSDW", overflow="SAT (counted)"),
    ]


def luminance16(c: np.ndarray, fc: FrameConstants, ev: Evaluation, keep: bool) -> np.ndarray:
    """coeff_words .. lum16 for coefficient bytes c (..., 6): the s16 luminance."""
    # MOVQ loads the texel's 8 bytes: c0..c5 and two bytes beyond it, which meet zero weights in W_hi.
    reg = np.concatenate([c, np.zeros(c.shape[:-1] + (2,), dtype=np.int64)], axis=-1)
    zero = np.zeros_like(reg)
    lo = simd.words_from_bytes(simd.punpcklbw(reg, zero))  # c0..c3
    hi = simd.words_from_bytes(simd.punpckhbw(reg, zero))  # c4, c5, (2 don't-care words)
    ev.record("coeff_words", np.concatenate([lo, hi[..., :2]], axis=-1), keep=keep)
    w = fc.weights
    pairs_lo = simd.pmaddwd(lo, np.array(w[0:4]))  # [c0W0 + c1W1, c2W2 + c3W3]
    pairs_hi = simd.pmaddwd(hi, np.array([w[4], w[5], 0, 0]))  # [c4W4 + c5W5, 0]
    ev.record("madd_pairs", np.concatenate([pairs_lo, pairs_hi[..., :1]], axis=-1), keep=keep)
    s = simd.paddd(pairs_lo, pairs_hi)  # PADDD: [p01 + p45, p23]
    acc = simd.paddd(s[..., 0], s[..., 1])  # PSRLQ 32, PADDD: lane 0 holds the sum
    ev.record("acc", acc, keep=keep)
    lum_acc = simd.psubd(acc, fc.bias_constant)
    ev.record("lum_acc", lum_acc, int(np.count_nonzero(lum_acc != acc - fc.bias_constant)), keep=keep)
    lum32 = simd.psrad(lum_acc, fc.shift)
    ev.record("lum32", lum32, keep=keep)
    lum16 = simd.sat_s16(lum32)  # PACKSSDW
    ev.record("lum16", lum16, int(np.count_nonzero(lum16 != lum32)), keep=keep)
    return lum16


def colour(rgb: np.ndarray, lum8: np.ndarray, ev: Evaluation, keep: bool) -> np.ndarray:
    """PUNPCKLBW both to words, PMULLW, PSRLW 8, PACKUSWB: mmx's and mmx16's colour stage."""
    prod = simd.u16(simd.pmullw(rgb, lum8[..., None]))
    ev.record("color_product", prod, keep=keep)
    shifted = simd.psrlw(prod, 8)
    ev.record("color_shifted", shifted, keep=keep)
    out = simd.sat_u8(shifted)
    ev.record("out", out, int(np.count_nonzero(out != shifted)), keep=keep)
    return out


def fast_colour(lum8: np.ndarray, rgb: np.ndarray, out: np.ndarray) -> None:
    """The same colour stage on a chunk: lum8 (k,) in 0..255, rgb (k, 3) uint8, into out (k, 3) uint8."""
    lum16 = lum8.astype(np.uint16)
    prod = np.empty(lum8.shape[0], dtype=np.uint16)
    for ch in range(3):  # channel by channel: numpy is slow on a length-3 inner axis
        np.multiply(rgb[:, ch], lum16, out=prod)  # PMULLW: exact, below 2^16
        np.right_shift(prod, 8, out=prod)  # PSRLW 8
        out[:, ch] = prod


class Mmx(FrameArchitecture):
    name = "mmx"
    description = "the seed's MMX datapath: PMADDWD into s32, bias folded per frame, L clamped to u8, PMULLW + PSRLW 8"
    fixed = dict(weight_bits=16, lum_int_bits=8, lum_frac_bits=0, color_norm="shift8", color_round=Rounding.TRN)
    free = frozenset({"weight_shift", "lum_round"})
    shift_range = (0, 30)
    kernel_header = "arch_mmx.h"
    event_stages = ("lum_acc", "lum16", "lum8")
    lum_stage = "lum8"
    pre_luminance = ("weights", "lum_acc")

    def validate(self, cfg) -> None:
        self.validate_shift(cfg)
        need(cfg.lum_round in (Rounding.TRN, Rounding.RND),
             f"lum_round {cfg.lum_round.name}: {self.name} floors (TRN) or folds a rounding offset (RND), "
             "nothing else")

    def wires(self, cfg) -> list[Wire]:
        return front_wires(cfg) + [
            wire("lum8", "texel", U8, rounding="PACKUSWB", overflow="SAT (counted): L > 255 lost"),
            wire("color_product", "texel", U16, rounding="exact (PMULLW)", overflow="cannot: 255 x 255 < 2^16",
                 lanes=3, lrgb_only=True),
            wire("color_shifted", "texel", U16, rounding="TRN (PSRLW 8: /256)", note="(0..254)", lanes=3,
                 lrgb_only=True),
            wire("out", "texel", U8, rounding="PACKUSWB", overflow="cannot", lanes=3),
        ]

    def rgb_out_wire(self, cfg) -> Wire:
        return wire("out", "texel", U8, rounding="= lum8", overflow="cannot (lum8 counts the clamp)")

    # -- frame constants -----------------------------------------------------------
    def _registers(self, cfg, targets, bias, f: int):
        raw = [round_dyadic(x, f, Rounding.RND) for x in targets]
        w = [min(max(v, -32768), 32767) for v in raw]
        k = sum(b * wi for b, wi in zip(bias, w))
        if cfg.lum_round is Rounding.RND and f > 0:
            k -= 1 << (f - 1)  # folds RND into PSUBD: (acc - K + 2^(F-1)) >> F; at F = 0 nothing is dropped
        return raw, w, k

    def frame_constants(self, cfg, scale, bias, lu, lv) -> FrameConstants:
        targets = weight_targets(scale, lu, lv)
        bias = [int(b) for b in bias]

        def qualifies(f: int) -> bool:
            raw, w, k = self._registers(cfg, targets, bias, f)
            lo, hi = lum_acc_range(w, k)
            return raw == w and fits(k, 32) and fits(lo, 32) and fits(hi, 32)

        f, ok = self.choose_shift(cfg, qualifies, targets)
        raw, w, k = self._registers(cfg, targets, bias, f)
        if not fits(k, 32):
            raise ConfigError(f"{cfg.name}: the bias constant K = {k} at weight shift {f} does not fit PSUBD's s32 "
                              f"register (-2^31..2^31-1); K = sum(bias_i W_i) for biases {bias}, weights {w} "
                              "(biases in 0..255 always fit)", field="bias")
        return FrameConstants(f, tuple(w), k, sum(a != b for a, b in zip(raw, w)), Format(16, f, True), 0,
                              weight_errors(targets, w, f), ok, tuple(bias))

    # -- stages ----------------------------------------------------------------------
    def stages(self, cfg, c, rgb, fc, ev, keep):
        lum16 = luminance16(c, fc, ev, keep)
        lum8 = simd.sat_u8(lum16)  # PACKUSWB
        ev.record("lum8", lum8, int(np.count_nonzero(lum8 != lum16)), keep=keep)
        if rgb is None:  # RGB PTM: each channel's L is its output
            ev.record("out", lum8, keep=keep)
            return lum8
        return colour(rgb, lum8, ev, keep)

    def colour_stages(self, cfg, lum, rgb, fc, ev, keep):
        return colour(rgb, lum, ev, keep)

    def fast_colour_stages(self, cfg, lum, rgb_chunk, out):
        fast_colour(lum, rgb_chunk, out)
        return {"out": 0}  # PMULLW and PSRLW 8 of bytes stay below 255

    def fast(self, cfg, coeffs, rgb, fc):
        lo, hi = lum_acc_range(fc.weights, fc.bias_constant)
        if not (fits(lo, 32) and fits(hi, 32)):
            return None  # PSUBD can wrap for this frame: the lane model counts it
        byte = np.arange(256, dtype=np.int64)
        per_byte = [byte * w for w in fc.weights]
        f = fc.shift

        def finish(acc, rgb_chunk, out):
            acc >>= f  # PSRAD (RND folded into K)
            lum8, n16, n8 = clamp_nested_counted(acc, (-32768, 32767), (0, 255))  # PACKSSDW, PACKUSWB
            if rgb_chunk is None:
                out[:] = lum8.reshape(-1, 3)
            else:
                fast_colour(lum8, rgb_chunk, out)
            return {"lum16": n16, "lum8": n8}

        return run_tables(coeffs, rgb, per_byte, -fc.bias_constant, finish)

    # -- bound -----------------------------------------------------------------------
    def lum_error(self, cfg, p, fc, lu, lv) -> dict[str, float]:
        return {"weights": sum(span(int(b)) * abs(e) for b, e in zip(p.bias, fc.weight_errors)),
                "lum_round": 0.0 if fc.shift == 0 else step(cfg.lum_round)}

    def output_error(self, cfg, lrgb: bool, r_max: int) -> OutputError:
        if not lrgb:
            return OutputError(255.0, 0.0, 0.0)
        return OutputError(255.0, r_max * 255 / (255 * 256), 1.0)  # PSRLW 8 floors and divides by 256

    # -- golden ----------------------------------------------------------------------
    def front_thresholds(self, ev: Evaluation) -> dict:
        st, out = ev.stages, {}
        f = ev.frame.shift
        if f > 0:
            # Distance of lum_acc from a multiple of 2^F (where PSRAD's floor steps): -1, 0, +1.
            out["lum32 rounding step (PSRAD), LSBs from it"] = (((st["lum_acc"] + 1) & ((1 << f) - 1)) - 1, [-1, 0, 1])
        out["lum16 saturation (PACKSSDW)"] = (st["lum32"], [32766, 32767, 32768, -32768, -32769])
        return out

    def thresholds(self, cfg, ev):
        st = ev.stages
        out = self.front_thresholds(ev)
        out["lum8 clamp at 0 (PACKUSWB)"] = (st["lum16"], [-1, 0, 1])
        out["lum8 clamp at 255, L > 255 (PACKUSWB)"] = (st["lum16"], [254, 255, 256])
        cp = st["color_product"]
        out["colour >> 8 step (PSRLW), LSBs from it"] = (((cp + 1) & 255) - 1, [-1, 0, 1])
        out["colour full scale (255 x 255)"] = (cp, [255 * 254, 255 * 255])
        return out


MMX = Mmx()
