"""The naive scalar oracle: one texel at a time, pure Python integers and fractions.

Written straight from docs/datapath.md and sharing no code with the model (the
architecture modules, `_exact`, `_formats`, `_simd`): it is the second,
independent reading of the document. Its own choices where the model takes
shortcuts: every real value is a `fractions.Fraction` (exact for float64
inputs); widths come from the doc's rules on the config's fields, not from
the model's wire tables; the per-frame shift rules check the 64 corner texels
(each c_i 0 or 255) instead of summing per-term extremes. It raises the
model's `ConfigError` (only the exception class is shared) where the doc says
a frame is refused. Slow on purpose; a testbench scoreboard can call
`texel_stages` directly.
"""

from __future__ import annotations

import itertools
from fractions import Fraction

from ._errors import ConfigError

__all__ = ["frame_stages", "texel_stages"]

_CORNERS = list(itertools.product((0, 255), repeat=6))


def _name(v) -> str:
    return getattr(v, "name", v)


def _round(q: Fraction, mode: str) -> int:
    """The exact rational q rounded to an integer by ``mode``."""
    fl = q.numerator // q.denominator
    rem = q - fl
    if mode == "TRN":
        return fl
    if mode == "TRN_ZERO":
        return fl + 1 if (q < 0 and rem != 0) else fl
    if mode == "RND":
        return fl + 1 if rem >= Fraction(1, 2) else fl
    if rem != Fraction(1, 2):  # every other mode rounds to the nearest; they differ on ties only
        return fl + 1 if rem > Fraction(1, 2) else fl
    tie_up = {"RND_ZERO": q < 0,        # toward zero: up only from below zero
              "RND_INF": q > 0,         # away from zero
              "RND_MIN_INF": False,     # toward minus infinity
              "RND_CONV": fl % 2 == 1,  # to even
              }[mode]
    return fl + 1 if tie_up else fl


def _round_shift(x: int, s: int, mode: str) -> int:
    """x / 2^s rounded by ``mode`` (s <= 0: exact left shift)."""
    if s <= 0:
        return x << (-s)
    return _round(Fraction(x, 1 << s), mode)


def _range(bits: int, signed: bool) -> tuple[int, int]:
    return (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)


def _in(x: int, bits: int, signed: bool = True) -> bool:
    lo, hi = _range(bits, signed)
    return lo <= x <= hi


def _fit(x: int, bits: int, signed: bool, ovf: str) -> int:
    lo, hi = _range(bits, signed)
    if ovf == "SAT_SYM" and signed:  # -max..max: the most negative value saturates too
        lo += 1
    if lo <= x <= hi:
        return x
    if ovf in ("SAT", "SAT_SYM"):
        return lo if x < lo else hi
    x %= 1 << bits
    return x - (1 << bits) if signed and x > hi else x


def _requant(x: int, src_frac: int, dst_bits: int, dst_frac: int, dst_signed: bool, mode: str, ovf: str) -> int:
    """Round first (moving the binary point), then wrap or saturate: the doc's requantise."""
    return _fit(_round_shift(x, src_frac - dst_frac, mode), dst_bits, dst_signed, ovf)


def _sat16(x: int) -> int:
    return max(-32768, min(32767, x))


# ---------------------------------------------------------------------------
# frame constants, from the doc's rules
# ---------------------------------------------------------------------------
_SHIFTS = {"mmx": (0, 30), "mmx-wide": (0, 30), "mmx16": (9, 24), "vlsi": (0, 40)}


def _product_bits(cfg) -> int:
    return cfg.product_bits if cfg.product_bits is not None else cfg.weight_bits + 8


def _mmx16_sums(c, bias, w, half) -> list[int]:
    """The exact (unsaturated) value of every PADDSW result of one texel, in register order."""
    t = [((c[i] - bias[i]) * 128 * w[i]) >> 16 for i in range(6)]
    a0, a1 = t[0] + t[4], t[1] + t[5]
    b0, b1 = a0 + t[2], a1 + t[3]
    s = b0 + b1
    return [a0, a1, b0, b1, s, s + half]


def frame_stages(cfg, scale, bias, lu: float, lv: float) -> dict:
    """The frame constants: ``shift``, ``weights``, ``bias_constant``, ``round_offset``, ``qualified``."""
    arch = cfg.arch
    u, v = Fraction(lu), Fraction(lv)
    m = [u * u, v * v, u * v, u, v, Fraction(1)]
    x = [Fraction(float(scale[i])) * m[i] for i in range(6)]
    bias = [int(b) for b in bias]
    rnd = _name(cfg.lum_round) == "RND"
    if arch == "mmx16" and any(not 0 <= b <= 255 for b in bias):
        raise ConfigError(f"mmx16 needs every bias in 0..255, got {bias}", field="bias")
    wb = 16 if arch.startswith("mmx") else cfg.weight_bits
    mode = _name(cfg.weight_round) if arch == "vlsi" else "RND"
    drop = wb + 8 - _product_bits(cfg) if arch == "vlsi" else 0

    def regs(f):
        raw = [_round(xi * 2**f, mode) for xi in x]
        w = [_fit(r, wb, True, "SAT") for r in raw]
        k = sum(b * wi for b, wi in zip(bias, w))
        if arch in ("mmx", "mmx-wide") and rnd and f > 0:
            k -= 1 << (f - 1)
        if arch == "mmx16":
            k = 0
        if arch == "vlsi":
            k = _round_shift(k, drop, "RND")
        half = (1 << (f - 10)) if (arch == "mmx16" and rnd and f >= 10) else 0
        return raw, w, k, half

    def k_fits(k):
        if arch in ("mmx", "mmx-wide"):
            return _in(k, 32)  # PSUBD's operand
        if arch == "vlsi":  # one bit narrower than the accumulator, at least product bits + 3
            pb = _product_bits(cfg)
            acc = cfg.acc_bits if cfg.acc_bits is not None else pb + 4
            return _in(k, max(pb + 3, acc - 1))
        return True

    def qualifies(f):
        raw, w, k, half = regs(f)
        if raw != w or not k_fits(k):
            return False
        if arch in ("mmx", "mmx-wide"):  # PSUBD must not wrap for any texel: check the cube's corners
            return all(_in(sum(c[i] * w[i] for i in range(6)) - k, 32) for c in _CORNERS)
        if arch == "mmx16":  # no PADDSW may saturate for any texel
            return all(_in(s, 16) for c in _CORNERS for s in _mmx16_sums(c, bias, w, half))
        return True

    lo, hi = _SHIFTS[arch]
    f = cfg.weight_shift
    if f is not None:
        qualified = qualifies(f)
    else:
        f = next((k for k in range(hi, lo - 1, -1) if qualifies(k)), None)
        qualified = f is not None
        if f is None:
            f = lo
    raw, w, k, half = regs(f)
    if not k_fits(k):
        raise ConfigError(f"{arch}: the bias constant {k} does not fit its register", field="bias")
    return {"shift": f, "weights": w, "bias_constant": k, "round_offset": half, "qualified": qualified,
            "weight_saturations": sum(a != b for a, b in zip(raw, w))}


# ---------------------------------------------------------------------------
# per texel
# ---------------------------------------------------------------------------
def _lum_mmx(c, fr) -> dict:
    """mmx and mmx-wide up to lum16: PMADDWD pairs, PADDD, PSUBD (wraps), PSRAD, PACKSSDW."""
    w, f = fr["weights"], fr["shift"]
    pairs = [_fit(c[0] * w[0] + c[1] * w[1], 32, True, "WRAP"), _fit(c[2] * w[2] + c[3] * w[3], 32, True, "WRAP"),
             _fit(c[4] * w[4] + c[5] * w[5], 32, True, "WRAP")]
    acc = _fit(pairs[0] + pairs[1] + pairs[2], 32, True, "WRAP")
    lum_acc = _fit(acc - fr["bias_constant"], 32, True, "WRAP")
    lum32 = lum_acc >> f
    return {"coeff_words": list(c), "madd_pairs": pairs, "acc": acc, "lum_acc": lum_acc, "lum32": lum32,
            "lum16": _sat16(lum32)}


def _lum_mmx16(c, bias, fr) -> dict:
    w, f = fr["weights"], fr["shift"]
    centred = [_fit(c[i] - int(bias[i]), 16, True, "WRAP") for i in range(6)]
    shifted = [_fit((d & 0xFFFF) << 7, 16, True, "WRAP") for d in centred]
    terms = [(shifted[i] * w[i]) >> 16 for i in range(6)]
    a = [_sat16(terms[0] + terms[4]), _sat16(terms[1] + terms[5]), terms[2], terms[3]]
    b = [_sat16(a[0] + a[2]), _sat16(a[1] + a[3])]
    acc = _sat16(_sat16(b[0] + b[1]) + fr["round_offset"])
    lum16 = acc >> (f - 9)
    return {"coeff_words": list(c), "coeff_centred": centred, "coeff_shifted": shifted, "terms": terms, "acc": acc,
            "lum16": lum16, "lum8": max(0, min(255, lum16))}


def _lum_vlsi(c, fr, cfg) -> dict:
    w, f = fr["weights"], fr["shift"]
    pb = _product_bits(cfg)
    drop = cfg.weight_bits + 8 - pb
    ab = cfg.acc_bits if cfg.acc_bits is not None else pb + 4
    products = [_round_shift(c[i] * w[i], drop, _name(cfg.product_round)) for i in range(6)]
    acc = _fit(sum(products) - fr["bias_constant"], ab, True, _name(cfg.acc_overflow))
    lum = _requant(acc, f - drop, cfg.lum_int_bits + cfg.lum_frac_bits, cfg.lum_frac_bits, False,
                   _name(cfg.lum_round), _name(cfg.lum_overflow))
    return {"products": products, "acc": acc, "lum": lum}


def _edge(x: float, fmt) -> int:
    """A real value at the datapath's edge: RND exactly, SAT."""
    lo, hi = _range(fmt.bits, fmt.signed)
    return max(lo, min(hi, _round(Fraction(x) * Fraction(2) ** fmt.frac_bits, "RND")))


def _texel_terms(lu: float, lv: float, cfg) -> tuple[list[int], list[int]]:
    lf, tf = cfg.light_fmt, cfg.term_fmt
    lq, vq = _edge(lu, lf), _edge(lv, lf)
    mode = _name(cfg.term_round)

    def term(x, frac):
        return _requant(x, frac, tf.bits, tf.frac_bits, True, mode, "SAT")

    terms = [term(lq * lq, 2 * lf.frac_bits), term(vq * vq, 2 * lf.frac_bits), term(lq * vq, 2 * lf.frac_bits),
             term(lq, lf.frac_bits), term(vq, lf.frac_bits), 1 << tf.frac_bits]
    return [lq, vq], terms


def _lum_texel(c, bias, scale_q, terms, cfg) -> dict:
    sf, cf, pf = cfg.scale_fmt, cfg.coef_fmt, cfg.product_fmt
    ab = cfg.acc_bits if cfg.acc_bits is not None else pf.bits + 3
    centred = [c[i] - int(bias[i]) for i in range(6)]
    coeffs = [_requant(centred[i] * scale_q[i], sf.frac_bits, cf.bits, cf.frac_bits, True, _name(cfg.coef_round),
                       "SAT") for i in range(6)]
    products = [_requant(coeffs[i] * terms[i], cf.frac_bits + cfg.term_fmt.frac_bits, pf.bits, pf.frac_bits, True,
                         _name(cfg.product_round), "SAT") for i in range(6)]
    acc = _fit(sum(products), ab, True, _name(cfg.acc_overflow))
    lum = _requant(acc, pf.frac_bits, cfg.lum_int_bits + cfg.lum_frac_bits, cfg.lum_frac_bits, False,
                   _name(cfg.lum_round), _name(cfg.lum_overflow))
    return {"coeff_centred": centred, "coeffs": coeffs, "products": products, "acc": acc, "lum": lum}


def _output(cfg, lum: int, r: int | None) -> dict:
    lf = cfg.lum_frac_bits
    mode = _name(cfg.color_round)
    if r is None:
        return {"out": _requant(lum, lf, 8, 0, False, mode, "SAT")}
    p = r * lum
    if cfg.color_norm == "shift8":
        out = _requant(p, lf + 8, 8, 0, False, mode, "SAT")
    else:
        out = min(255, _round(Fraction(p, 255 << lf), mode))
    return {"color_product": p, "out": out}


def _mmx_wide_colour(lum16: int, rgb) -> dict:
    """PMAXSW 0, PSLLW 1, PUNPCKLBW rgb with itself (R x 257), PMULHUW, PAVGW 0, PACKUSWB."""
    pos = max(lum16, 0)
    x2 = pos << 1
    words = [int(r) * 257 for r in rgb]
    prods = [(wd * x2) >> 16 for wd in words]
    rounded = [(p + 1) >> 1 for p in prods]
    return {"lum_pos": pos, "lum_x2": x2, "rgb_words": words, "color_product": prods, "color_rounded": rounded,
            "out": [min(255, r) for r in rounded]}


def texel_stages(cfg, coeffs, rgb, scale, bias, light) -> dict:
    """Every stage of one texel: ``coeffs`` six ints (LRGB) or three lists of six (RGB),
    ``rgb`` three ints or None, ``light`` (lu, lv) floats. Returns
    ``{"frame": ..., "channels": [stages per polynomial], "out": [r, g, b], ...}``."""
    lu, lv = float(light[0]), float(light[1])
    lrgb = rgb is not None
    polys = [list(map(int, coeffs))] if lrgb else [list(map(int, ch)) for ch in coeffs]
    result: dict = {}
    if cfg.arch == "vlsi-texel":
        if any(not 0 <= int(b) <= 255 for b in bias):
            raise ConfigError(f"vlsi-texel needs every bias in 0..255, got {list(bias)}", field="bias")
        sf = cfg.scale_fmt
        scale_q = [_round(Fraction(float(s)) * Fraction(2) ** sf.frac_bits, "RND") for s in scale]
        if not all(_in(q, sf.bits, sf.signed) for q in scale_q):
            raise ConfigError(f"a scale does not fit scale_fmt {sf}", field="scale")
        result["light"], terms = _texel_terms(lu, lv, cfg)
        result["terms"], result["scale"] = terms, scale_q
        chans = [_lum_texel(c, bias, scale_q, terms, cfg) for c in polys]
    else:
        fr = frame_stages(cfg, scale, bias, lu, lv)
        result["frame"] = fr
        if cfg.arch in ("mmx", "mmx-wide"):
            chans = [_lum_mmx(c, fr) for c in polys]
            if cfg.arch == "mmx":
                for ch in chans:
                    ch["lum8"] = max(0, min(255, ch["lum16"]))  # PACKUSWB
        elif cfg.arch == "mmx16":
            chans = [_lum_mmx16(c, bias, fr) for c in polys]
        else:
            chans = [_lum_vlsi(c, fr, cfg) for c in polys]
    result["channels"] = chans
    if cfg.arch == "mmx-wide":
        if lrgb:
            result.update(_mmx_wide_colour(chans[0]["lum16"], rgb))
            for name in ("lum_pos", "lum_x2"):  # single-lane colour-stage wires sit with the luminance
                chans[0][name] = result.pop(name)
        else:
            result["out"] = [max(0, min(255, ch["lum16"])) for ch in chans]
        return result
    if cfg.arch in ("mmx", "mmx16"):
        if lrgb:
            l8 = chans[0]["lum8"]
            prods = [(int(x) * l8) & 0xFFFF for x in rgb]
            result["color_product"] = prods
            result["color_shifted"] = [p >> 8 for p in prods]
            result["out"] = [min(255, p >> 8) for p in prods]
        else:
            result["out"] = [ch["lum8"] for ch in chans]
        return result
    if lrgb:
        outs = [_output(cfg, chans[0]["lum"], int(x)) for x in rgb]
        result["color_product"] = [o["color_product"] for o in outs]
        result["out"] = [o["out"] for o in outs]
    else:
        result["out"] = [_output(cfg, ch["lum"], None)["out"] for ch in chans]
    return result
