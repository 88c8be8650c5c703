"""`vlsi-texel`: per-texel light, the seed's hardware slide (docs/datapath.md, "vlsi-texel").

lu and lv arrive per texel (scan-converted across a surface), so term
generation, coefficient decode and the products all sit in the datapath,
each wire with its own format.
"""

from __future__ import annotations

import numpy as np

from .._errors import ConfigError
from .._evaluation import TexelRegisters
from .._exact import dyadic, quantise_real, round_dyadic
from .._formats import Format, Overflow, Rounding, requantise
from .._wires import Wire, wire
from ._base import OVERFLOW_CODE, ROUND_CODE, Architecture, need, span, step
from .vlsi import output_defines, output_error, output_stage, output_thresholds, output_wires, validate_output

__all__ = ["VlsiTexel", "VLSI_TEXEL", "scale_register", "quantise_light"]

S10 = Format.s(10)


def acc_bits(cfg) -> int:
    """The adder tree's width (None: product bits + 3, enough for six products)."""
    return cfg.product_fmt.bits + 3 if cfg.acc_bits is None else cfg.acc_bits


def scale_register(cfg, scale) -> tuple[int, ...]:
    """The per-PTM scale register: RND(scale_i * 2^frac) exactly, refused if it does not fit ``scale_fmt``."""
    sf = cfg.scale_fmt
    raw = [round_dyadic(dyadic(float(s)), sf.frac_bits, Rounding.RND) for s in scale]
    for i, r in enumerate(raw):
        if not sf.min_raw <= r <= sf.max_raw:
            raise ConfigError(f"scale[{i}] = {float(scale[i]):g} does not fit scale_fmt {sf} "
                              f"({sf.real(sf.min_raw):g}..{sf.real(sf.max_raw):g})", field="scale")
    return tuple(raw)


def quantise_light(cfg, lu, lv, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, int]:
    """The light at the datapath's edge: (lu_q, lv_q) raw in ``light_fmt`` (RND exactly, SAT) over
    ``shape``, and how many values saturated."""
    lu_q, n1 = quantise_real(np.broadcast_to(np.asarray(lu, dtype=np.float64), shape), cfg.light_fmt)
    lv_q, n2 = quantise_real(np.broadcast_to(np.asarray(lv, dtype=np.float64), shape), cfg.light_fmt)
    return lu_q, lv_q, n1 + n2


def _fits_int32(fmt: Format) -> bool:
    """Every raw value of ``fmt`` is an int32."""
    return fmt.bits <= 32 if fmt.signed else fmt.bits <= 31


class VlsiTexel(Architecture):
    name = "vlsi-texel"
    description = "per-texel light hardware datapath: term generation, coefficient decode, adder tree"
    texel_light = True
    fixed: dict = {}
    free = frozenset({"light_fmt", "term_fmt", "term_round", "scale_fmt", "coef_fmt", "coef_round", "product_fmt",
                      "product_round", "acc_bits", "acc_overflow", "lum_int_bits", "lum_frac_bits", "lum_round",
                      "lum_overflow", "color_norm", "color_round"})
    kernel_header = "arch_vlsi_texel.h"
    image_vector_texels = 8  # long8 lanes written in the header: PoCL left the per-texel loop scalar
    event_stages = ("terms", "coeffs", "products", "acc", "lum", "out")
    lum_stage = "lum"
    pre_luminance = ("light", "terms", "coeffs", "products", "acc")

    def validate(self, cfg) -> None:
        validate_output(cfg)
        lf, tf, sf, cf, pf = cfg.light_fmt, cfg.term_fmt, cfg.scale_fmt, cfg.coef_fmt, cfg.product_fmt
        need(lf.signed and lf.int_bits >= 2, f"light_fmt {lf} must be signed and cover +-1 (int bits >= 2)")
        need(lf.bits <= 30, f"light_fmt {lf} is wider than 30 bits (its square must fit the host)")
        need(tf.signed and tf.int_bits >= 2, f"term_fmt {tf} must be signed and hold 1.0")
        need(cf.signed, f"coef_fmt {cf} must be signed: (c - bias) * scale can be negative")
        need(pf.signed, f"product_fmt {pf} must be signed")
        need(cf.bits + tf.bits <= 60, f"coef_fmt {cf} x term_fmt {tf} exceeds 60 bits")
        need(10 + sf.bits <= 60, f"scale_fmt {sf} is too wide")
        aw = acc_bits(cfg)
        need(isinstance(aw, int) and pf.bits <= aw <= 60,
             f"acc_bits {aw} must be at least the product width ({pf.bits}) and at most 60")
        shift = pf.frac_bits - cfg.lum_frac_bits
        need(-40 <= shift <= 62, f"moving the accumulator (frac {pf.frac_bits}) to the luminance "
                                 f"(frac {cfg.lum_frac_bits}) shifts {shift} bits")

    def wires(self, cfg) -> list[Wire]:
        return [
            wire("light", "texel", cfg.light_fmt, rounding="RND (exact)", overflow="SAT (counted)", lanes=2),
            wire("scale", "ptm", cfg.scale_fmt, rounding="RND (exact)", overflow="refused if it does not fit", lanes=6),
            wire("terms", "texel", cfg.term_fmt, rounding=cfg.term_round.name, overflow="SAT (counted)", lanes=6),
            wire("coeff_centred", "texel", S10, rounding="exact", note="(-255..255)", lanes=6),
            wire("coeffs", "texel", cfg.coef_fmt, rounding=cfg.coef_round.name, overflow="SAT (counted)", lanes=6),
            wire("products", "texel", cfg.product_fmt, rounding=cfg.product_round.name, overflow="SAT (counted)",
                 lanes=6),
            wire("acc", "texel", Format(acc_bits(cfg), cfg.product_fmt.frac_bits, True), rounding="exact",
                 overflow=f"{cfg.acc_overflow.name} (counted)"),
        ] + output_wires(cfg)

    def prepare(self, cfg, scale, bias, lu, lv, per_texel, shape) -> TexelRegisters:
        bias = tuple(int(b) for b in bias)
        bad = [i for i, b in enumerate(bias) if not 0 <= b <= 255]
        if bad:
            raise ConfigError(f"{cfg.name} decodes c - bias in s10 and needs every bias in 0..255; "
                              f"bias[{bad[0]}] = {bias[bad[0]]}", field="bias")
        scale_q = scale_register(cfg, scale)
        lu_q, lv_q, n = quantise_light(cfg, lu, lv, shape)
        return TexelRegisters(scale_q, bias, lu_q, lv_q, n)

    def stages(self, cfg, c, rgb, regs: TexelRegisters, ev, keep):
        lf, tf = cfg.light_fmt, cfg.term_fmt
        lu_q, lv_q = regs.lu, regs.lv
        ev.record("light", np.stack([lu_q, lv_q], axis=-1), regs.light_saturations, keep=keep)
        ev.record("scale", np.array(regs.scale, dtype=np.int64))  # a per-PTM register
        sq_fmt = Format(2 * lf.bits, 2 * lf.frac_bits, True)  # exact squares and product of the light
        t0, n0 = requantise(lu_q * lu_q, sq_fmt, tf, cfg.term_round, Overflow.SAT)
        t1, n1 = requantise(lv_q * lv_q, sq_fmt, tf, cfg.term_round, Overflow.SAT)
        t2, n2 = requantise(lu_q * lv_q, sq_fmt, tf, cfg.term_round, Overflow.SAT)
        t3, n3 = requantise(lu_q, lf, tf, cfg.term_round, Overflow.SAT)
        t4, n4 = requantise(lv_q, lf, tf, cfg.term_round, Overflow.SAT)
        one = np.full_like(t0, 1 << tf.frac_bits)
        terms = np.stack([t0, t1, t2, t3, t4, one], axis=-1)
        ev.record("terms", terms, n0 + n1 + n2 + n3 + n4, keep=keep)
        centred = c - np.array(regs.bias, dtype=np.int64)
        ev.record("coeff_centred", centred, keep=keep)
        sf, cf = cfg.scale_fmt, cfg.coef_fmt
        coeffs, n = requantise(centred * np.array(regs.scale, dtype=np.int64), Format(10 + sf.bits, sf.frac_bits, True),
                               cf, cfg.coef_round, Overflow.SAT)
        ev.record("coeffs", coeffs, n, keep=keep)
        if terms.ndim < coeffs.ndim:  # RGB PTMs: the same terms for all three channels
            terms = terms[..., None, :]
        pf = cfg.product_fmt
        products, n = requantise(coeffs * terms, Format(cf.bits + tf.bits, cf.frac_bits + tf.frac_bits, True), pf,
                                 cfg.product_round, Overflow.SAT)
        ev.record("products", products, n, keep=keep)
        acc_fmt = ev.formats["acc"]
        acc, n = requantise(products.sum(axis=-1), Format(pf.bits + 3, pf.frac_bits, True), acc_fmt, Rounding.TRN,
                            cfg.acc_overflow)
        ev.record("acc", acc, n, keep=keep)
        lum, n = requantise(acc, acc_fmt, cfg.lum_fmt, cfg.lum_round, cfg.lum_overflow)
        ev.record("lum", lum, n, keep=keep)
        return output_stage(cfg, lum, rgb, ev, keep)

    def lum_error(self, cfg, p, regs: TexelRegisters, lu, lv):
        lf, tf, sf, cf, pf = cfg.light_fmt, cfg.term_fmt, cfg.scale_fmt, cfg.coef_fmt, cfg.product_fmt
        lu_max = float(np.max(np.abs(lu)))
        lv_max = float(np.max(np.abs(lv)))
        dl = 0.5 * 2.0 ** -lf.frac_bits  # RND at the edge
        et1 = step(cfg.term_round) * 2.0 ** -tf.frac_bits if tf.frac_bits < lf.frac_bits else 0.0
        et2 = step(cfg.term_round) * 2.0 ** -tf.frac_bits if tf.frac_bits < 2 * lf.frac_bits else 0.0
        dm = [dl * (2 * lu_max + dl) + et2, dl * (2 * lv_max + dl) + et2, dl * (lu_max + lv_max + dl) + et2,
              dl + et1, dl + et1, 0.0]
        m_max = [lu_max ** 2, lv_max ** 2, lu_max * lv_max, lu_max, lv_max, 1.0]
        ec = step(cfg.coef_round) * 2.0 ** -cf.frac_bits if cf.frac_bits < sf.frac_bits else 0.0
        ep = step(cfg.product_round) * 2.0 ** -pf.frac_bits if pf.frac_bits < cf.frac_bits + tf.frac_bits else 0.0
        coef_part = term_part = 0.0
        for i in range(6):
            s = span(int(p.bias[i]))
            scale_err = abs(regs.scale[i] * 2.0 ** -sf.frac_bits - float(p.scale[i]))
            da = s * scale_err + ec
            a_max = s * abs(float(p.scale[i]))
            coef_part += m_max[i] * da
            term_part += (a_max + da) * dm[i]
        shift = pf.frac_bits - cfg.lum_frac_bits
        return {"coefficients": coef_part, "terms": term_part, "products": 6 * ep,
                "lum_round": step(cfg.lum_round) * 2.0 ** -cfg.lum_frac_bits if shift > 0 else 0.0}

    def output_error(self, cfg, lrgb, r_max):
        return output_error(cfg, lrgb, r_max)

    def kernel_defines(self, cfg) -> dict[str, int]:
        w = {x.stage: x for x in self.wires(cfg)}
        lf, tf, sf, cf, pf = (w[s].format() for s in ("light", "terms", "scale", "coeffs", "products"))
        return dict(output_defines(cfg), ACC_BITS=w["acc"].bits, ACC_OVF=OVERFLOW_CODE[cfg.acc_overflow.name],
                    PRODUCT_ROUND=ROUND_CODE[cfg.product_round.name], LIGHT_FRAC=lf.frac_bits,
                    TERM_FRAC=tf.frac_bits, TERM_BITS=tf.bits, TERM_ROUND=ROUND_CODE[cfg.term_round.name],
                    SCALE_FRAC=sf.frac_bits, COEF_FRAC=cf.frac_bits, COEF_BITS=cf.bits,
                    COEF_ROUND=ROUND_CODE[cfg.coef_round.name], PROD_FRAC=pf.frac_bits, PROD_BITS=pf.bits,
                    # each wire whose values fit an int32 (the vector path multiplies those 32 x 32 bits)
                    LIGHT32=int(_fits_int32(lf)), SCALE32=int(_fits_int32(sf)), COEF32=int(_fits_int32(cf)),
                    TERM32=int(_fits_int32(tf)))

    def kernel_frame_defines(self, cfg, consts) -> dict[str, int]:
        """BIAS32 = 1 when every c - bias fits 32 bits, so that the kernel's vector path can form
        (c - bias) x scale as a 32 x 32-bit product (vpmuldq, one uop, instead of vpmullq's three)."""
        bias = [int(b) for b in consts.bias]
        return {"BIAS32": int(all(-(1 << 30) < b < (1 << 30) for b in bias))}

    def thresholds(self, cfg, ev):
        return output_thresholds(cfg, ev)


VLSI_TEXEL = VlsiTexel()
