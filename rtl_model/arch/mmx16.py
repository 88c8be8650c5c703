"""`mmx16`: the MMX datapath with no 32-bit lane (docs/datapath.md, "mmx16").

PSUBW the bias, PSLLW 7, PMULHW by the weight (floor(d W / 2^9)), PADDSW in
register order, PSRAW by F - 9; then mmx's clamp and colour stage. The bias is
subtracted per texel: a folded bias is inexact once PMULHW floors each product.
"""

from __future__ import annotations

import numpy as np

from .. import _simd as simd
from .._errors import ConfigError
from .._evaluation import FrameConstants
from .._exact import round_dyadic
from .._fast import clamp_counted, run_tables
from .._formats import Format, Rounding
from .._wires import Wire, wire
from ._base import FrameArchitecture, OutputError, need, span, step, weight_errors, weight_targets
from .mmx import colour, fast_colour

__all__ = ["Mmx16", "MMX16", "adder_ranges"]

S16, U8, U16 = Format.s(16), Format.u(8), Format.u(16)


def round_offset(cfg, f: int) -> int:
    """2^(F-10): half of PSRAW's F-9 dropped bits with lum_round=RND (none at F = 9, which drops none)."""
    return (1 << (f - 10)) if (cfg.lum_round is Rounding.RND and f >= 10) else 0


def _term(c: int, b: int, w: int) -> int:
    return ((c - b) * 128 * w) >> 16  # PSUBW, PSLLW 7 (exact for b in 0..255), PMULHW


def adder_ranges(weights, bias, half: int) -> list[tuple[int, int]]:
    """Exact (min, max) over every coefficient byte of each PADDSW result, in register order:
    t0+t4, t1+t5, then + t2, + t3, then the two lanes, then + the rounding constant.
    Each term is monotone in its byte, so its extremes are at c = 0 and c = 255."""
    t = []
    for w, b in zip(weights, bias):
        a, z = _term(0, b, w), _term(255, b, w)
        t.append((min(a, z), max(a, z)))

    def add(x, y):
        return x[0] + y[0], x[1] + y[1]

    a0, a1 = add(t[0], t[4]), add(t[1], t[5])
    b0, b1 = add(a0, t[2]), add(a1, t[3])
    s = add(b0, b1)
    return [a0, a1, b0, b1, s, add(s, (half, half))]


def _adds_fit(ranges) -> bool:
    return all(-32768 <= lo and hi <= 32767 for lo, hi in ranges)


class Mmx16(FrameArchitecture):
    name = "mmx16"
    description = "16-bit-only MMX variant: PMULHW products, PADDSW accumulation"
    fixed = dict(weight_bits=16, lum_int_bits=8, lum_frac_bits=0, color_norm="shift8", color_round=Rounding.TRN)
    free = frozenset({"weight_shift", "lum_round"})
    shift_range = (9, 24)
    kernel_header = "arch_mmx16.h"
    event_stages = ("acc", "lum8")
    lum_stage = "lum8"
    pre_luminance = ("weights", "acc")

    def validate(self, cfg) -> None:
        self.validate_shift(cfg)
        need(cfg.lum_round in (Rounding.TRN, Rounding.RND),
             f"lum_round {cfg.lum_round.name}: {self.name} floors (TRN) or adds a rounding constant (RND), "
             "nothing else")

    def wires(self, cfg) -> list[Wire]:
        rnd = cfg.lum_round is Rounding.RND
        return [
            wire("weight_shift", "frame", Format.u(5), rounding="per frame (rule) or weight_shift", note="(9..24)"),
            wire("weights", "frame", bits=16, signed=True, frac_from_shift=0, rounding="RND (exact)",
                 overflow="SAT (counted); never under the per-frame F", lanes=6),
            wire("bias", "frame", S16, rounding="the PTM's biases (B_lo, B_hi)", note="(0..255)", lanes=6),
            wire("round_offset", "frame", S16, rounding="2^(F-10) with RND (0 at F = 9)" if rnd else "0 (TRN)"),
            wire("coeff_words", "texel", U16, rounding="PUNPCKLBW/PUNPCKHBW with zero", note="(0..255)", lanes=6),
            wire("coeff_centred", "texel", S16, rounding="exact (PSUBW bias)", note="(-255..255)", lanes=6),
            wire("coeff_shifted", "texel", S16, rounding="exact (PSLLW 7)", note="(x128)", lanes=6),
            wire("terms", "texel", bits=16, signed=True, frac_from_shift=-9, rounding="TRN (PMULHW)",
                 overflow="cannot", lanes=6),
            wire("acc", "texel", bits=16, signed=True, frac_from_shift=-9, rounding="exact (PADDSW)",
                 overflow="SAT (counted per add); never under the per-frame F"),
            wire("lum16", "texel", S16, rounding="PSRAW F-9: " + ("RND (+2^(F-10) before)" if rnd else "TRN")),
            wire("lum8", "texel", U8, rounding="PACKUSWB", overflow="SAT (counted): L > 255 lost"),
            wire("color_product", "texel", U16, rounding="exact (PMULLW)", overflow="cannot: 255 x 255 < 2^16",
                 lanes=3, lrgb_only=True),
            wire("color_shifted", "texel", U16, rounding="TRN (PSRLW 8: /256)", note="(0..254)", lanes=3,
                 lrgb_only=True),
            wire("out", "texel", U8, rounding="PACKUSWB", overflow="cannot", lanes=3),
        ]

    def frame_constants(self, cfg, scale, bias, lu, lv):
        bias = [int(b) for b in bias]
        bad = [i for i, b in enumerate(bias) if not 0 <= b <= 255]
        if bad:
            raise ConfigError(f"{cfg.name} subtracts the bias in 16-bit lanes (PSUBW, then PSLLW 7) and needs every "
                              f"bias in 0..255; bias[{bad[0]}] = {bias[bad[0]]}", field="bias")
        targets = weight_targets(scale, lu, lv)

        def registers(f):
            raw = [round_dyadic(x, f, Rounding.RND) for x in targets]
            return raw, [min(max(v, -32768), 32767) for v in raw]

        def qualifies(f: int) -> bool:
            raw, w = registers(f)
            return raw == w and _adds_fit(adder_ranges(w, bias, round_offset(cfg, f)))

        f, ok = self.choose_shift(cfg, qualifies, targets)
        raw, w = registers(f)
        return FrameConstants(f, tuple(w), 0, sum(a != b for a, b in zip(raw, w)), Format(16, f, True),
                              round_offset(cfg, f), weight_errors(targets, w, f), ok, tuple(bias))

    def rgb_out_wire(self, cfg) -> Wire:
        return wire("out", "texel", U8, rounding="= lum8", overflow="cannot (lum8 counts the clamp)")

    def stages(self, cfg, c, rgb, fc, ev, keep):
        ev.record("coeff_words", c, keep=keep)  # PUNPCKLBW / PUNPCKHBW with zero: the bytes as words
        centred = simd.psubw(c, np.array(fc.bias, dtype=np.int64))
        ev.record("coeff_centred", centred, keep=keep)
        shifted = simd.psllw(centred, 7)
        ev.record("coeff_shifted", shifted, keep=keep)
        terms = simd.pmulhw(shifted, np.array(fc.weights))
        ev.record("terms", terms, keep=keep)
        # Register order of the horizontal sum: [t0+t4, t1+t5, t2, t3], then pairs, then lanes.
        a = simd.paddsw(terms[..., 0:2], terms[..., 4:6])
        sat = int(np.count_nonzero(terms[..., 0:2] + terms[..., 4:6] != a))
        a = np.concatenate([a, terms[..., 2:4]], axis=-1)
        b = simd.paddsw(a[..., 0:2], a[..., 2:4])
        sat += int(np.count_nonzero(a[..., 0:2] + a[..., 2:4] != b))
        s = simd.paddsw(b[..., 0], b[..., 1])
        sat += int(np.count_nonzero(b[..., 0] + b[..., 1] != s))
        acc = simd.paddsw(s, fc.round_offset)
        sat += int(np.count_nonzero(s + fc.round_offset != acc))
        ev.record("acc", acc, sat, keep=keep)
        lum16 = simd.psraw(acc, fc.shift - 9)
        ev.record("lum16", lum16, keep=keep)
        lum8 = simd.sat_u8(lum16)  # PACKUSWB
        ev.record("lum8", lum8, int(np.count_nonzero(lum8 != lum16)), keep=keep)
        if rgb is None:
            ev.record("out", lum8, keep=keep)
            return lum8
        return colour(rgb, lum8, ev, keep)

    def colour_stages(self, cfg, lum, rgb, fc, ev, keep):
        return colour(rgb, lum, ev, keep)

    def fast_colour_stages(self, cfg, lum, rgb_chunk, out):
        fast_colour(lum, rgb_chunk, out)
        return {"out": 0}  # PMULLW and PSRLW 8 of bytes stay below 255

    def fast(self, cfg, coeffs, rgb, fc):
        bias = fc.bias
        if not _adds_fit(adder_ranges(fc.weights, bias, fc.round_offset)):
            return None  # a PADDSW can saturate: only the lane-by-lane order is exact
        byte = np.arange(256, dtype=np.int64)
        per_byte = [((byte - b) * 128 * w) >> 16 for w, b in zip(fc.weights, bias)]
        s = fc.shift - 9

        def finish(acc, rgb_chunk, out):
            acc >>= s  # PSRAW
            lum8, n8 = clamp_counted(acc, 0, 255)
            if rgb_chunk is None:
                out[:] = lum8.reshape(-1, 3)
            else:
                fast_colour(lum8, rgb_chunk, out)
            return {"lum8": n8}

        return run_tables(coeffs, rgb, per_byte, fc.round_offset, finish)

    def lum_error(self, cfg, p, fc, lu, lv):
        return {"weights": sum(span(int(b)) * abs(e) for b, e in zip(p.bias, fc.weight_errors)),
                "pmulhw_floor": 6 * 2.0 ** -(fc.shift - 9),
                "lum_round": 0.0 if fc.shift == 9 else step(cfg.lum_round)}

    def output_error(self, cfg, lrgb: bool, r_max: int) -> OutputError:
        if not lrgb:
            return OutputError(255.0, 0.0, 0.0)
        return OutputError(255.0, r_max * 255 / (255 * 256), 1.0)

    def thresholds(self, cfg, ev):
        st, out = ev.stages, {}
        s = ev.frame.shift - 9
        if s > 0:
            out["lum16 rounding step (PSRAW), LSBs from it"] = (((st["acc"] + 1) & ((1 << s) - 1)) - 1, [-1, 0, 1])
        out["acc saturation (PADDSW)"] = (st["acc"], [32767, -32768])
        out["lum8 clamp at 0 (PACKUSWB)"] = (st["lum16"], [-1, 0, 1])
        out["lum8 clamp at 255, L > 255 (PACKUSWB)"] = (st["lum16"], [254, 255, 256])
        cp = st["color_product"]
        out["colour >> 8 step (PSRLW), LSBs from it"] = (((cp + 1) & 255) - 1, [-1, 0, 1])
        out["colour full scale (255 x 255)"] = (cp, [255 * 254, 255 * 255])
        return out


MMX16 = Mmx16()
