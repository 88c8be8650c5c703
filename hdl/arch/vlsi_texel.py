"""RTL for vlsi-texel (docs/datapath.md): term generation, coefficient decode, products, adder tree."""

from __future__ import annotations

from rtl_model import Format, Overflow, Rounding

from .._registry import builds
from .._emit import Pipeline, as_signed, requantise
from ._common import coefficient_inputs, doc_header, module_name, narrowed_stage, wires
from .vlsi import colour_stages

__all__ = ["build_vlsi_texel"]


def vlsi_texel_cuts(cfg) -> tuple[str, ...]:
    """vlsi-texel's cut points, deepest first (docs/hdl.md, "Pipeline cuts")."""
    return (("out",) if cfg.color_norm == "div255" else ()) + ("terms",) + (("out_2",) if cfg.color_norm == "div255"
                                                                          else ()) + ("products", "coeffs", "acc")


@builds("vlsi-texel", cuts=vlsi_texel_cuts)
def build_vlsi_texel(cfg, cuts: tuple[str, ...] = ()) -> Pipeline:
    w = wires(cfg)
    pipe = Pipeline(module_name(cfg), doc_header(cfg, "vlsi-texel: the light arrives per texel (quantised to "
                                                       "light_fmt); terms, decode, products and adder tree per texel."))
    coefficient_inputs(pipe)
    lf, tf, sf, cf, pf = cfg.light_fmt, cfg.term_fmt, cfg.scale_fmt, cfg.coef_fmt, cfg.product_fmt
    pipe.input("light", lf, 2, port="in_light")
    sc = w["scale"]
    pipe.frame("scale", sc.bits, sc.signed, 6, port="ptm_scale", text=sc.text, role="ptm")
    pipe.frame("bias", 8, False, 6, port="ptm_bias", text="u8.0", role="ptm")
    sq = Format(2 * lf.bits, 2 * lf.frac_bits, True)
    rq_sq = requantise(pipe, sq, tf, cfg.term_round, Overflow.SAT)
    rq_l = requantise(pipe, lf, tf, cfg.term_round, Overflow.SAT)
    one = 1 << tf.frac_bits

    def terms(r):
        u, v = r("light", 0), r("light", 1)
        m = lambda a, b: f"{rq_sq}({sq.bits}'({a}) * {sq.bits}'({b}))"  # noqa: E731
        return [m(u, u), m(v, v), m(u, v), f"{rq_l}({u})", f"{rq_l}({v})", f"{tf.bits}'sd{one}"]

    if "terms" in cuts:  # the three squares' products registered, then every term narrowed
        pipe.stage("terms_exact", sq, 3, lambda r: [f"{sq.bits}'({a}) * {sq.bits}'({b})" for a, b in (
            (r("light", 0), r("light", 0)), (r("light", 1), r("light", 1)), (r("light", 0), r("light", 1)))],
            observe=False)
        pipe.stage("terms", tf, 6, lambda r: [f"{rq_sq}({r('terms_exact', i)})" for i in range(3)]
                   + [f"{rq_l}({r('light', 0)})", f"{rq_l}({r('light', 1)})", f"{tf.bits}'sd{one}"])
    else:
        pipe.stage("terms", tf, 6, terms)
    cc = w["coeff_centred"].format()
    pipe.stage("coeff_centred", cc, 6,
               lambda r: [f"$signed({{2'b0, {r('coeff', i)}}}) - $signed({{2'b0, {r('bias', i)}}})" for i in range(6)])
    cprod = Format(10 + sf.bits, sf.frac_bits, True)
    rq_c = requantise(pipe, cprod, cf, cfg.coef_round, Overflow.SAT)
    narrowed_stage(pipe, "coeffs", cf, 6, cprod, lambda r: [
        f"{cprod.bits}'({r('coeff_centred', i)}) * {cprod.bits}'({as_signed(r('scale', i), sf.signed)})"
        for i in range(6)], rq_c, "coeffs" in cuts)
    tprod = Format(cf.bits + tf.bits, cf.frac_bits + tf.frac_bits, True)
    rq_p = requantise(pipe, tprod, pf, cfg.product_round, Overflow.SAT)
    narrowed_stage(pipe, "products", pf, 6, tprod, lambda r: [
        f"{tprod.bits}'({r('coeffs', i)}) * {tprod.bits}'({r('terms', i)})" for i in range(6)], rq_p,
        "products" in cuts)
    acc = w["acc"].format()
    sum_fmt = Format(pf.bits + 3, pf.frac_bits, True)
    rq_a = requantise(pipe, sum_fmt, acc, Rounding.TRN, cfg.acc_overflow)
    if "acc" in cuts:  # two sums of three a register stage ahead (each fits the six's width)
        pipe.stage("acc_halves", sum_fmt, 2, lambda r: [" + ".join(f"{sum_fmt.bits}'({r('products', i)})" for i in h)
                                                        for h in (range(3), range(3, 6))], observe=False)
        pipe.stage("acc", acc, 1, lambda r: f"{rq_a}({r('acc_halves', 0)} + {r('acc_halves', 1)})")
    else:
        pipe.stage("acc", acc, 1, lambda r: f"{rq_a}(" + " + ".join(f"{sum_fmt.bits}'({r('products', i)})"
                                                                    for i in range(6)) + ")")
    lum = w["lum"].format()
    rq_lum = requantise(pipe, acc, lum, cfg.lum_round, cfg.lum_overflow)
    pipe.stage("lum", lum, 1, lambda r: f"{rq_lum}({r('acc')})")
    colour_stages(pipe, cfg, w, cuts)
    return pipe
