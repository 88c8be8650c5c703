"""The wire table of a config: docs/datapath.md's tables, derived from the fields."""

from __future__ import annotations

import dataclasses

from ._config import DatapathConfig
from ._formats import Format

__all__ = ["Wire", "wire_table", "datapath_bits"]


@dataclasses.dataclass(frozen=True)
class Wire:
    """One stage's wire. ``fmt`` is None where the fraction depends on the frame's shift F
    (then ``text`` gives it symbolically); ``lanes`` is how many values per texel."""

    stage: str
    when: str  # "frame", "ptm" or "texel"
    bits: int
    signed: bool
    text: str
    rounding: str
    overflow: str
    lanes: int = 1
    fmt: Format | None = None


def _w(stage, when, fmt_or_bits, signed=None, text=None, rounding="-", overflow="-", lanes=1):
    if isinstance(fmt_or_bits, Format):
        f = fmt_or_bits
        return Wire(stage, when, f.bits, f.signed, text or str(f), rounding, overflow, lanes, f)
    return Wire(stage, when, fmt_or_bits, signed, text, rounding, overflow, lanes, None)


def wire_table(cfg: DatapathConfig) -> list[Wire]:
    """Every wire of ``cfg`` in datapath order."""
    a = cfg.arch
    if a == "mmx":
        rnd = "RND (folded into K)" if cfg.lum_round.name == "RND" else "TRN"
        return [
            _w("weights", "frame", 16, True, "s(16-F).F", "RND", "SAT", 6),
            _w("bias_constant", "frame", 32, True, "s32, frac F", "exact", "refused if it does not fit"),
            _w("coeff_words", "texel", Format.u(16), text="u16 (0..255)", rounding="PUNPCKLBW", lanes=6),
            _w("madd_pairs", "texel", 32, True, "s32, frac F", "exact (PMADDWD)", "cannot", 3),
            _w("acc", "texel", 32, True, "s32, frac F", "exact (PADDD)", "cannot"),
            _w("lum_acc", "texel", 32, True, "s32, frac F", "exact (PSUBD)", "cannot"),
            _w("lum32", "texel", Format.s(32), text="s32.0", rounding=f"PSRAD F: {rnd}"),
            _w("lum16", "texel", Format.s(16), rounding="PACKSSDW", overflow="SAT"),
            _w("lum8", "texel", Format.u(8), rounding="PACKUSWB", overflow="SAT (L > 255 lost)"),
            _w("color_product", "texel", Format.u(16), rounding="exact (PMULLW)", overflow="cannot", lanes=3),
            _w("color_shifted", "texel", Format.u(16), rounding="TRN (PSRLW 8: /256)", lanes=3),
            _w("out", "texel", Format.u(8), rounding="PACKUSWB", overflow="cannot", lanes=3),
        ]
    if a == "mmx16":
        rnd = "RND (+2^(F-10) before the shift)" if cfg.lum_round.name == "RND" else "TRN"
        return [
            _w("weights", "frame", 16, True, "s(16-F).F", "RND", "SAT", 6),
            _w("coeff_words", "texel", Format.u(16), text="u16 (0..255)", rounding="PUNPCKLBW", lanes=6),
            _w("coeff_centred", "texel", Format.s(16), text="s16 (-255..255)", rounding="exact (PSUBW bias)", lanes=6),
            _w("coeff_shifted", "texel", Format.s(16), text="s16 (x128)", rounding="exact (PSLLW 7)", lanes=6),
            _w("terms", "texel", 16, True, "s16, frac F-9", "TRN (PMULHW)", "cannot", 6),
            _w("acc", "texel", 16, True, "s16, frac F-9", "exact (PADDSW)", "SAT"),
            _w("lum16", "texel", Format.s(16), text="s16.0", rounding=f"PSRAW F-9: {rnd}"),
            _w("lum8", "texel", Format.u(8), rounding="PACKUSWB", overflow="SAT (L > 255 lost)"),
            _w("color_product", "texel", Format.u(16), rounding="exact (PMULLW)", overflow="cannot", lanes=3),
            _w("color_shifted", "texel", Format.u(16), rounding="TRN (PSRLW 8: /256)", lanes=3),
            _w("out", "texel", Format.u(8), rounding="PACKUSWB", overflow="cannot", lanes=3),
        ]
    out_stage = [
        _w("lum", "texel", cfg.lum_fmt, rounding=cfg.lum_round.name, overflow=cfg.lum_overflow.name),
        _w("color_product", "texel", cfg.color_product_fmt, rounding="exact", overflow="cannot", lanes=3),
        _w("out", "texel", Format.u(8), rounding=f"{cfg.color_norm} {cfg.color_round.name}", overflow="SAT", lanes=3),
    ]
    if a == "vlsi":
        wb, pw = cfg.weight_bits, cfg.product_width
        drop = wb + 8 - pw
        frac = "F" if drop == 0 else f"F-{drop}"
        return [
            _w("weights", "frame", wb, True, f"s({wb}-F).F", cfg.weight_round.name, "SAT", 6),
            _w("bias_constant", "frame", wb + 11 - drop, True, f"s{wb + 11 - drop}, frac {frac}",
               "exact" if drop == 0 else "RND", "cannot"),
            _w("products", "texel", pw, True, f"s{pw}, frac {frac}",
               "exact" if drop == 0 else cfg.product_round.name, "cannot", 6),
            _w("acc", "texel", cfg.acc_width, True, f"s{cfg.acc_width}, frac {frac}", "exact", cfg.acc_overflow.name),
        ] + out_stage
    return [
        _w("light", "texel", cfg.light_fmt, rounding="RND", overflow="SAT", lanes=2),
        _w("scale", "ptm", cfg.scale_fmt, rounding="RND", overflow="refused if it does not fit", lanes=6),
        _w("terms", "texel", cfg.term_fmt, rounding=cfg.term_round.name, overflow="SAT", lanes=6),
        _w("coeff_centred", "texel", Format.s(10), text="s10.0 (-255..255)", rounding="exact", lanes=6),
        _w("coeffs", "texel", cfg.coef_fmt, rounding=cfg.coef_round.name, overflow="SAT", lanes=6),
        _w("products", "texel", cfg.product_fmt, rounding=cfg.product_round.name, overflow="SAT", lanes=6),
        _w("acc", "texel", Format(cfg.acc_width, cfg.product_fmt.frac_bits, True), rounding="exact",
           overflow=cfg.acc_overflow.name),
    ] + out_stage


def datapath_bits(cfg: DatapathConfig) -> int:
    """Total width of the per-texel wires (bits x lanes): the hardware cost a sweep trades against error."""
    return sum(w.bits * w.lanes for w in wire_table(cfg) if w.when == "texel")
