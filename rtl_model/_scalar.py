"""The naive scalar oracle: one texel at a time, pure Python integers.

Written straight from docs/datapath.md and sharing no code with the numpy
model (`_datapath`), the formats module or the SIMD module: it is the
second, independent reading of the document. Slow on purpose; a testbench
scoreboard can call `texel_stages` directly.
"""

from __future__ import annotations

import math
from fractions import Fraction

__all__ = ["frame_stages", "texel_stages"]


def _floor_half(x: float) -> int:
    return math.floor(x + 0.5)


def _round_shift(x: int, s: int, mode: str) -> int:
    """x / 2^s rounded by ``mode`` (s may be <= 0: exact left shift)."""
    if s <= 0:
        return x << (-s)
    q = Fraction(x, 1 << s)
    return _round_fraction(q, mode)


def _round_fraction(q: Fraction, mode: str) -> int:
    fl = q.numerator // q.denominator
    rem = q - fl
    if mode == "TRN":
        return fl
    if mode == "TRN_ZERO":
        return fl + 1 if (q < 0 and rem != 0) else fl
    if mode == "RND":
        return fl + 1 if rem >= Fraction(1, 2) else fl
    if rem > Fraction(1, 2) or (rem == Fraction(1, 2) and fl % 2 == 1):  # RND_CONV
        return fl + 1
    return fl


def _fit(x: int, bits: int, signed: bool, ovf: str) -> int:
    lo, hi = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)
    if lo <= x <= hi:
        return x
    if ovf == "SAT":
        return lo if x < lo else hi
    x %= 1 << bits
    return x - (1 << bits) if signed and x > hi else x


def _requant(x: int, src_frac: int, dst_bits: int, dst_frac: int, dst_signed: bool, mode: str, ovf: str) -> int:
    return _fit(_round_shift(x, src_frac - dst_frac, mode), dst_bits, dst_signed, ovf)


def _name(v) -> str:
    return getattr(v, "name", v)


def frame_stages(cfg, scale, bias, lu: float, lv: float) -> dict:
    """The frame constants: ``shift``, ``weights``, ``bias_constant``."""
    m = [lu * lu, lv * lv, lu * lv, lu, lv, 1.0]
    w_real = [float(scale[i]) * m[i] for i in range(6)]
    bias = [int(b) for b in bias]
    wb = cfg.weight_bits
    wmax = (1 << (wb - 1)) - 1
    peak = max(abs(w) for w in w_real)
    arch = cfg.arch
    rnd = _name(cfg.lum_round) == "RND"
    f = cfg.weight_shift
    if f is None and arch in ("mmx", "vlsi"):
        top = 30 if arch == "mmx" else 40
        f = next((k for k in range(top, -1, -1) if peak * 2.0**k <= wmax + 0.5), None)
        assert f is not None, "weights too large"
    elif f is None:  # mmx16: weights fit s16 and the saturating sum cannot saturate
        span = [max(b, 255 - b) for b in bias]
        for k in range(24, 8, -1):
            w = [_floor_half(x * 2.0**k) for x in w_real]
            half = (1 << (k - 10)) if (rnd and k >= 10) else 0
            if all(abs(v) <= wmax for v in w) and sum(s * abs(v) for s, v in zip(span, w)) / 512 + half <= 32767:
                f = k
                break
        assert f is not None, "mmx16 cannot hold the weights"
    weights = [max(-wmax - 1, min(wmax, _floor_half(x * 2.0**f))) for x in w_real]
    k = sum(b * w for b, w in zip(bias, weights))
    if arch == "mmx" and rnd and f > 0:
        k -= 1 << (f - 1)
    if arch == "mmx16":
        k = 0
    if arch == "vlsi":  # in the units of the narrowed products
        k = _round_shift(k, wb + 8 - cfg.product_width, "RND")
    return {"shift": f, "weights": weights, "bias_constant": k}


def _lum_mmx(c, fr) -> dict:
    w, f = fr["weights"], fr["shift"]
    pairs = [_fit(c[0] * w[0] + c[1] * w[1], 32, True, "WRAP"), _fit(c[2] * w[2] + c[3] * w[3], 32, True, "WRAP"),
             _fit(c[4] * w[4] + c[5] * w[5], 32, True, "WRAP")]
    acc = _fit(pairs[0] + pairs[1] + pairs[2], 32, True, "WRAP")
    lum_acc = _fit(acc - fr["bias_constant"], 32, True, "WRAP")
    lum32 = lum_acc >> min(f, 31)
    lum16 = max(-32768, min(32767, lum32))
    lum8 = max(0, min(255, lum16))
    return {"coeff_words": list(c), "madd_pairs": pairs, "acc": acc, "lum_acc": lum_acc, "lum32": lum32,
            "lum16": lum16, "lum8": lum8}


def _sat16(x: int) -> int:
    return max(-32768, min(32767, x))


def _lum_mmx16(c, bias, fr, cfg) -> dict:
    w, f = fr["weights"], fr["shift"]
    centred = [_fit(c[i] - int(bias[i]), 16, True, "WRAP") for i in range(6)]
    shifted = [_fit((d & 0xFFFF) << 7, 16, True, "WRAP") for d in centred]
    terms = [(shifted[i] * w[i]) >> 16 for i in range(6)]
    a = [_sat16(terms[0] + terms[4]), _sat16(terms[1] + terms[5]), terms[2], terms[3]]
    b = [_sat16(a[0] + a[2]), _sat16(a[1] + a[3])]
    s = _sat16(b[0] + b[1])
    half = (1 << (f - 10)) if (_name(cfg.lum_round) == "RND" and f >= 10) else 0
    acc = _sat16(s + half)
    lum16 = acc >> (f - 9)
    return {"coeff_words": list(c), "coeff_centred": centred, "coeff_shifted": shifted, "terms": terms, "acc": acc,
            "lum16": lum16, "lum8": max(0, min(255, lum16))}


def _lum_vlsi(c, fr, cfg) -> dict:
    w, f, wb = fr["weights"], fr["shift"], cfg.weight_bits
    pw = cfg.product_width
    drop = wb + 8 - pw
    products = [_round_shift(c[i] * w[i], drop, _name(cfg.product_round)) for i in range(6)]
    acc = _fit(sum(products) - fr["bias_constant"], cfg.acc_width, True, _name(cfg.acc_overflow))
    lum = _requant(acc, f - drop, cfg.lum_int_bits + cfg.lum_frac_bits, cfg.lum_frac_bits, False,
                   _name(cfg.lum_round), _name(cfg.lum_overflow))
    return {"products": products, "acc": acc, "lum": lum}


def _quantise_real(x: float, fmt) -> int:
    raw = _floor_half(x * 2.0**fmt.frac_bits)
    lo, hi = (-(1 << (fmt.bits - 1)), (1 << (fmt.bits - 1)) - 1) if fmt.signed else (0, (1 << fmt.bits) - 1)
    return max(lo, min(hi, raw))


def _texel_terms(lu: float, lv: float, cfg) -> tuple[list[int], list[int]]:
    lf, tf = cfg.light_fmt, cfg.term_fmt
    lq, vq = _quantise_real(lu, lf), _quantise_real(lv, lf)
    mode = _name(cfg.term_round)

    def term(x, frac):
        return _requant(x, frac, tf.bits, tf.frac_bits, True, mode, "SAT")

    terms = [term(lq * lq, 2 * lf.frac_bits), term(vq * vq, 2 * lf.frac_bits), term(lq * vq, 2 * lf.frac_bits),
             term(lq, lf.frac_bits), term(vq, lf.frac_bits), 1 << tf.frac_bits]
    return [lq, vq], terms


def _lum_texel(c, bias, scale_q, terms, cfg) -> dict:
    sf, cf, pf = cfg.scale_fmt, cfg.coef_fmt, cfg.product_fmt
    centred = [c[i] - int(bias[i]) for i in range(6)]
    coeffs = [_requant(centred[i] * scale_q[i], sf.frac_bits, cf.bits, cf.frac_bits, True, _name(cfg.coef_round), "SAT")
              for i in range(6)]
    products = [_requant(coeffs[i] * terms[i], cf.frac_bits + cfg.term_fmt.frac_bits, pf.bits, pf.frac_bits, True,
                         _name(cfg.product_round), "SAT") for i in range(6)]
    acc = _fit(sum(products), cfg.acc_width, True, _name(cfg.acc_overflow))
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
        out = min(255, _round_fraction(Fraction(p, 255 << lf), mode))
    return {"color_product": p, "out": out}


def texel_stages(cfg, coeffs, rgb, scale, bias, light) -> dict:
    """Every stage of one texel: ``coeffs`` six ints (LRGB) or three lists of six (RGB),
    ``rgb`` three ints or None, ``light`` (lu, lv) floats. Returns
    ``{"frame": ..., "channels": [stages per polynomial], "out": [r, g, b], ...}``."""
    lu, lv = float(light[0]), float(light[1])
    lrgb = rgb is not None
    polys = [list(map(int, coeffs))] if lrgb else [list(map(int, ch)) for ch in coeffs]
    result: dict = {}
    if cfg.arch == "vlsi-texel":
        sf = cfg.scale_fmt
        scale_q = [_floor_half(float(s) * 2.0**sf.frac_bits) for s in scale]
        result["light"], terms = _texel_terms(lu, lv, cfg)
        result["terms"], result["scale"] = terms, scale_q
        chans = [_lum_texel(c, bias, scale_q, terms, cfg) for c in polys]
    else:
        fr = frame_stages(cfg, scale, bias, lu, lv)
        result["frame"] = fr
        if cfg.arch == "mmx":
            chans = [_lum_mmx(c, fr) for c in polys]
        elif cfg.arch == "mmx16":
            chans = [_lum_mmx16(c, bias, fr, cfg) for c in polys]
        else:
            chans = [_lum_vlsi(c, fr, cfg) for c in polys]
    result["channels"] = chans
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
