"""`mmx-wide`: the MMX datapath with L kept above 255 (docs/datapath.md, "mmx-wide").

`mmx` clamps L to a byte before PMULLW, because PMULLW keeps only the low 16
bits of RGB x L. Nothing in a Pentium III forces that: SSE's integer
additions to MMX (PMULHUW, PAVGW, PMAXSW) let the colour stage take L as a
full 16-bit lane. PUNPCKLBW of the colour bytes with themselves makes words
R x 257; PMULHUW with 2L (L clamped at 0 by PMAXSW, doubled by PSLLW 1)
gives floor(R x 257 x 2L / 2^16) = floor(2 R L (1 - 2^-16) / 255); PAVGW
with zero halves it rounding up, so the output is RND(R L / 255) up to a
relative 2^-16, then PACKUSWB saturates it. The same instruction count as
mmx's colour stage; L up to 32767 survives, and the /255 rounds.
"""

from __future__ import annotations

import numpy as np

from .. import _simd as simd
from .._fast import clamp_counted, run_tables
from .._formats import Format, Rounding
from .._wires import Wire, wire
from ._base import OutputError
from .mmx import Mmx, front_wires, luminance16, lum_acc_range

__all__ = ["MmxWide", "MMX_WIDE"]

S16, U8, U16 = Format.s(16), Format.u(8), Format.u(16)
_LUM_MAX = 32767


class MmxWide(Mmx):
    name = "mmx-wide"
    description = ("MMX + SSE integer (Pentium III) datapath keeping L up to 32767: PMAXSW, PMULHUW by R x 257, "
                   "PAVGW, a rounded /255")
    # color_norm names what the colour stage does (R x 257 x 2L >> 16, PAVGW): not div255, which is exact.
    fixed = dict(weight_bits=16, lum_int_bits=15, lum_frac_bits=0, color_norm="mulhi257", color_round=Rounding.RND)
    kernel_header = "arch_mmx_wide.h"
    event_stages = ("lum_acc", "lum16", "lum_pos", "out")
    lum_stage = "lum16"
    pre_luminance = ("weights", "lum_acc")

    def wires(self, cfg) -> list[Wire]:
        return front_wires(cfg) + [
            wire("lum_pos", "texel", S16, rounding="PMAXSW with 0", overflow="L < 0 clamped to 0 (counted)",
                 note="(0..32767)", lrgb_only=True),
            wire("lum_x2", "texel", U16, rounding="exact (PSLLW 1)", overflow="cannot", note="(0..65534)",
                 lrgb_only=True),
            wire("rgb_words", "texel", U16, rounding="exact (PUNPCKLBW rgb, rgb: R x 257)", overflow="cannot",
                 lanes=3, lrgb_only=True),
            wire("color_product", "texel", U16, rounding="TRN (PMULHUW: high 16 bits of R x 257 x 2L)",
                 overflow="cannot", note="(0..65533)", lanes=3, lrgb_only=True),
            wire("color_rounded", "texel", U16, rounding="PAVGW with 0: (x + 1) >> 1", overflow="cannot",
                 note="(0..32767)", lanes=3, lrgb_only=True),
            wire("out", "texel", U8, rounding="PACKUSWB", overflow="SAT (counted)", lanes=3),
        ]

    def rgb_out_wire(self, cfg) -> Wire:
        return wire("out", "texel", U8, rounding="PACKUSWB(lum16)", overflow="SAT (counted)")

    def stages(self, cfg, c, rgb, fc, ev, keep):
        lum16 = luminance16(c, fc, ev, keep)
        if rgb is None:  # RGB PTM: PACKUSWB of each channel's L is its output
            out = simd.sat_u8(lum16)
            ev.record("out", out, int(np.count_nonzero(out != lum16)), keep=keep)
            return out
        return self.colour_stages(cfg, lum16, rgb, fc, ev, keep)

    def colour_stages(self, cfg, lum16, rgb, fc, ev, keep):
        lum_pos = simd.pmaxsw(lum16, 0)
        ev.record("lum_pos", lum_pos, int(np.count_nonzero(lum_pos != lum16)), keep=keep)
        lum_x2 = simd.u16(simd.psllw(lum_pos, 1))
        ev.record("lum_x2", lum_x2, keep=keep)
        # The colour bytes in a register [R G B 0 ...], unpacked with themselves: words R x 257.
        reg = np.concatenate([rgb, np.zeros(rgb.shape[:-1] + (5,), dtype=np.int64)], axis=-1)
        rgb_words = simd.u16(simd.words_from_bytes(simd.punpcklbw(reg, reg)))[..., :3]
        ev.record("rgb_words", rgb_words, keep=keep)
        # L broadcast to the lanes (PUNPCKLWD, PUNPCKLDQ), then PMULHUW.
        prod = simd.u16(simd.pmulhuw(rgb_words, lum_x2[..., None]))
        ev.record("color_product", prod, keep=keep)
        rounded = simd.u16(simd.pavgw(prod, 0))
        ev.record("color_rounded", rounded, keep=keep)
        out = simd.sat_u8(simd.s16(rounded))  # PACKUSWB reads signed words; rounded <= 32767
        ev.record("out", out, int(np.count_nonzero(out != rounded)), keep=keep)
        return out

    def fast(self, cfg, coeffs, rgb, fc):
        lo, hi = lum_acc_range(fc.weights, fc.bias_constant)
        if not (-(2**31) <= lo and hi < 2**31):
            return None  # PSUBD can wrap for this frame: the lane model counts it
        byte = np.arange(256, dtype=np.int64)
        per_byte = [byte * w for w in fc.weights]
        f = fc.shift

        def finish(acc, rgb_chunk, out):
            acc >>= f  # PSRAD (RND folded into K)
            lum16, n16 = clamp_counted(acc, -32768, 32767)  # PACKSSDW
            if rgb_chunk is None:
                o, n_out = clamp_counted(lum16, 0, 255)  # PACKUSWB
                out[:] = o.reshape(-1, 3)
                return {"lum16": n16, "out": n_out}
            return dict(self.fast_colour_stages(cfg, lum16, rgb_chunk, out), lum16=n16)

        return run_tables(coeffs, rgb, per_byte, -fc.bias_constant, finish)

    def fast_colour_stages(self, cfg, lum16, rgb_chunk, out):
        """The colour stage of `fast` on a chunk (also the palette lookup's)."""
        lum_pos, n_pos = clamp_counted(lum16, 0, 32767)  # PMAXSW with 0 (lum16 <= 32767 already)
        x2 = lum_pos.astype(np.uint32)
        x2 *= np.uint32(514)  # PSLLW 1 and R's 257, once per texel: (R x 257) x 2L = R x 514 L, exact in uint32
        prod = np.empty(x2.shape, dtype=np.uint32)
        n_out = 0
        for ch in range(3):
            np.multiply(rgb_chunk[:, ch], x2, out=prod)  # P = R x 257 x 2L <= 255 x 257 x 65534 < 2^32 - 2^16
            # PMULHUW then PAVGW with 0: (floor(P / 2^16) + 1) >> 1, which is (P + 2^16) >> 17
            # (the half the first floor drops cannot carry into the second), in two passes
            prod += np.uint32(1 << 16)
            prod >>= 17
            n_out += int(np.count_nonzero(prod > 255))
            np.minimum(prod, 255, out=prod)  # PACKUSWB
            out[:, ch] = prod
        return {"lum_pos": n_pos, "out": n_out}

    def output_error(self, cfg, lrgb: bool, r_max: int) -> OutputError:
        if not lrgb:
            return OutputError(float(_LUM_MAX), 0.0, 0.0)
        # out = RND(t (1 - 2^-16)) with t = R L / 255: the factor costs t 2^-16, and t matters only below
        # the saturation at 255, where it is at most 256 / (1 - 2^-16).
        t_max = min(r_max * _LUM_MAX / 255, 256 * 65536 / 65535)
        return OutputError(float(_LUM_MAX), t_max / 65536, 0.5)

    def thresholds(self, cfg, ev):
        st = ev.stages
        out = self.front_thresholds(ev)
        out["lum_pos clamp at 0 (PMAXSW)"] = (st["lum16"], [-1, 0, 1])
        out["L above 255 (kept, unlike mmx)"] = (st["lum16"], [255, 256, 511])
        cp = st["color_product"]
        out["PAVGW rounding (product parity)"] = (cp & 1, [0, 1])
        out["out saturation at 255 (PACKUSWB)"] = (st["color_rounded"], [254, 255, 256])
        return out


MMX_WIDE = MmxWide()
