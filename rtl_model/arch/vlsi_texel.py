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
from .._fast import index_counter, map_chunks
from .._formats import Format, Overflow, Rounding, requantise, requantise_mask
from .._wires import Wire, wire
from ._base import OVERFLOW_CODE, ROUND_CODE, Architecture, need, span, step
from .vlsi import (fast_output, output_defines, output_error, output_stage, output_thresholds, output_wires,
                   rgb_out_wire, validate_output)

__all__ = ["VlsiTexel", "VLSI_TEXEL", "scale_register", "quantise_light"]

S10 = Format.s(10)
_CHUNK = 1 << 16  # texels per chunk: measured best of 2^14..2^17 (the chunk's int64 arrays near L2's size)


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
    ``shape``, and how many values saturated. A frame light is quantised once and broadcast (a
    read-only view: every texel holds the same raw value); light maps in chunks on every core."""
    lu, lv = np.asarray(lu, dtype=np.float64), np.asarray(lv, dtype=np.float64)
    if lu.ndim == 0 and lv.ndim == 0:
        (u,), n1 = quantise_real(lu.reshape(1), cfg.light_fmt)
        (v,), n2 = quantise_real(lv.reshape(1), cfg.light_fmt)
        texels = shape[0] * shape[1]
        return (np.broadcast_to(np.int64(u), shape), np.broadcast_to(np.int64(v), shape), (n1 + n2) * texels)
    lu, lv = np.broadcast_to(lu, shape).reshape(-1), np.broadcast_to(lv, shape).reshape(-1)
    lu_q, lv_q = np.empty(lu.shape, np.int64), np.empty(lv.shape, np.int64)

    def chunk(s, e):
        lu_q[s:e], n1 = quantise_real(lu[s:e], cfg.light_fmt)
        lv_q[s:e], n2 = quantise_real(lv[s:e], cfg.light_fmt)
        return {"saturated": n1 + n2}

    n = map_chunks(lu.size, chunk, _CHUNK).get("saturated", 0)
    return lu_q.reshape(shape), lv_q.reshape(shape), n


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
        need(tf.frac_bits >= 0, f"term_fmt {tf} needs 0 or more fraction bits: its constant term 1.0 is 2^frac")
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

    def rgb_out_wire(self, cfg) -> Wire:
        return rgb_out_wire(cfg)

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

    def fast(self, cfg, coeffs, rgb, regs: TexelRegisters):
        """The stage model's integer operations in cache-sized chunks on every core, with the stages
        that are functions of one small value read from tables built by the same `requantise`:
        the light's square and its term (t0, t1 and t3, t4: one table each, indexed by the light's
        raw value, where the light wire has at most 18 bits), each coefficient's decode and its
        product with the constant term t5 (indexed by the byte). Events counted by index
        (`index_counter`). Tested against the stage model, image and events."""
        lf, tf, sf, cf, pf = cfg.light_fmt, cfg.term_fmt, cfg.scale_fmt, cfg.coef_fmt, cfg.product_fmt
        sq_fmt = Format(2 * lf.bits, 2 * lf.frac_bits, True)
        prod_src = Format(cf.bits + tf.bits, cf.frac_bits + tf.frac_bits, True)
        acc_fmt = self.formats(cfg, None)["acc"]
        sum_fmt = Format(pf.bits + 3, pf.frac_bits, True)
        # the adder tree's wire holds every sum of six products without an event (SAT_SYM's least value
        # excluded): its requantise would be a copy
        acc_holds_sums = (acc_fmt.frac_bits == pf.frac_bits and acc_fmt.min_raw < 6 * pf.min_raw
                          and 6 * pf.max_raw <= acc_fmt.max_raw)
        byte = np.arange(256, dtype=np.int64)
        decode, decode_count = [], []
        for b, sc in zip(regs.bias, regs.scale):
            d, over = requantise_mask((byte - b) * sc, Format(10 + sf.bits, sf.frac_bits, True), cf, cfg.coef_round,
                                      Overflow.SAT)
            decode.append(d)
            decode_count.append(index_counter(over))
        d5, over5 = requantise_mask(decode[5] << tf.frac_bits, prod_src, pf, cfg.product_round, Overflow.SAT)
        const_product, const_count = d5, index_counter(over5)  # a5 x t5, t5 = 1.0
        light_tables = lf.bits <= 18
        if light_tables:
            dom = np.arange(lf.min_raw, lf.max_raw + 1, dtype=np.int64)
            sq, sq_over = requantise_mask(dom * dom, sq_fmt, tf, cfg.term_round, Overflow.SAT)
            lin, lin_over = requantise_mask(dom, lf, tf, cfg.term_round, Overflow.SAT)
            sq_count, lin_count = index_counter(sq_over), index_counter(lin_over)
        h, w = coeffs.shape[:2]
        n = h * w
        lrgb = rgb is not None
        c_flat = coeffs.reshape(n, 6) if lrgb else coeffs.reshape(n, 3, 6)
        rgb_flat = rgb.reshape(n, 3) if lrgb else None
        lu_flat, lv_flat = regs.lu.reshape(n), regs.lv.reshape(n)
        out = np.empty((n, 3), dtype=np.uint8)

        def chunk(s, e):
            lu, lv = lu_flat[s:e], lv_flat[s:e]
            t2, n_terms = requantise(lu * lv, sq_fmt, tf, cfg.term_round, Overflow.SAT, check=False)
            if light_tables:
                u, v = lu - lf.min_raw, lv - lf.min_raw
                terms = [np.take(sq, u), np.take(sq, v), t2, np.take(lin, u), np.take(lin, v)]
                n_terms += sq_count(u) + sq_count(v) + lin_count(u) + lin_count(v)
            else:
                terms = []
                for x, src in [(lu * lu, sq_fmt), (lv * lv, sq_fmt), (lu, lf), (lv, lf)]:
                    t, k = requantise(x, src, tf, cfg.term_round, Overflow.SAT, check=False)
                    terms.append(t)
                    n_terms += k
                terms.insert(2, t2)
            c = c_flat[s:e]
            c5 = c[..., 5]
            acc = np.take(const_product, c5)
            n_coef, n_prod = decode_count[5](c5), const_count(c5)
            for i in range(5):
                ci = c[..., i]
                n_coef += decode_count[i](ci)
                t = terms[i] if lrgb else terms[i][:, None]  # RGB PTMs: one term for three channels
                p, k = requantise(np.take(decode[i], ci) * t, prod_src, pf, cfg.product_round, Overflow.SAT,
                                  check=False)
                n_prod += k
                acc += p
            a, n_acc = (acc, 0) if acc_holds_sums else requantise(acc, sum_fmt, acc_fmt, Rounding.TRN,
                                                                   cfg.acc_overflow, check=False)
            lum, n_lum = requantise(a, acc_fmt, cfg.lum_fmt, cfg.lum_round, cfg.lum_overflow, check=False)
            n_out = fast_output(cfg, lum.reshape(-1), None if rgb_flat is None else rgb_flat[s:e], out[s:e])
            return {"terms": n_terms, "coeffs": n_coef, "products": n_prod, "acc": n_acc, "lum": n_lum,
                    "out": n_out}

        events = map_chunks(n, chunk, _CHUNK)
        return out.reshape(h, w, 3), events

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
