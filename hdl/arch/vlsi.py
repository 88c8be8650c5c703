"""RTL for vlsi (docs/datapath.md), and the luminance-to-colour stages vlsi-texel shares."""

from __future__ import annotations

from rtl_model import Format, Overflow, Rounding

from .._registry import builds
from .._emit import Pipeline, requantise, requantise_dynamic
from ._common import coefficient_inputs, doc_header, frame_registers, module_name, wires

__all__ = ["build_vlsi", "colour_stages", "reciprocal_255"]


def reciprocal_255(bits: int) -> tuple[int, int]:
    """(M, k) with floor(p / 255) = (p M) >> k for every p below 2^bits: M = ceil(2^k / 255), k = bits + 8.

    With M 255 = 2^k + e (0 <= e < 255), p M / 2^k = p / 255 + p e / (255 2^k), and p e < 2^k, so the
    excess stays below 1/255, the smallest distance from p / 255 up to the next integer."""
    k = bits + 8
    return -(-(1 << k) // 255), k


def _norm255(pipe: Pipeline, cp: Format, frac: int, rounding: Rounding) -> str:
    """p / (255 x 2^frac), rounded exactly by ``rounding``, saturated to a byte. floor(p / (255 x 2^frac))
    = floor(floor(p / 2^frac) / 255), and the division by 255 is a multiply by its reciprocal (no divider)."""
    hb = cp.bits - frac  # p >> frac
    m, k = reciprocal_255(hb)
    mb = m.bit_length()
    b = cp.bits + 2
    name = f"div255_u{cp.bits}f{frac}_{rounding.name.lower()}"
    high = f"{hb}'(p >> {frac})" if frac > 0 else "p"  # the shift reads all of p (no unused bits to lint)
    # p >= 0: a tie (2r = d) goes up for RND and RND_INF (away from zero is up), stays for RND_ZERO and
    # RND_MIN_INF, goes to even for RND_CONV; the truncations floor.
    up = {Rounding.RND: "(2 * r >= d)", Rounding.RND_INF: "(2 * r >= d)", Rounding.RND_ZERO: "(2 * r > d)",
          Rounding.RND_MIN_INF: "(2 * r > d)", Rounding.RND_CONV: "(2 * r > d) || (2 * r == d && q[0])"}.get(rounding)
    rounds = rounding.nearest  # only these need the remainder
    pipe.function(name, "\n".join([
        f"    function automatic logic [7:0] {name}(input logic [{cp.bits - 1}:0] p);",
        f"        logic [{hb + mb - 1}:0] prod;",
        f"        logic [{b - 1}:0] q" + (", r, d;" if rounds else ";"),
        f"        prod = {hb + mb}'({high}) * {hb + mb}'d{m};  // floor(p / 2^{frac}) x ceil(2^{k} / 255)",
        f"        q = {b}'(prod >> {k});",
        *([f"        d = {b}'(255) << {frac};",
           f"        r = {b}'(p) - q * d;",
           f"        q = q + {b}'({up});"] if rounds else []),
        f"        if (q > {b}'d255) q = {b}'d255;",
        f"        {name} = q[7:0];",
        "    endfunction"]))
    return name


def colour_stages(pipe: Pipeline, cfg, w: dict) -> None:
    """color_product = R x lum (exact), then out: /255 exactly or >> 8, rounded, saturated."""
    cp = w["color_product"].format()
    lum = w["lum"].format()
    pipe.stage("color_product", cp, 3, lambda r: [f"{cp.bits}'({r('rgb', i)}) * {cp.bits}'({r('lum')})"
                                                  for i in range(3)])
    out = w["out"].format()
    if cfg.color_norm == "div255":
        fn = _norm255(pipe, cp, lum.frac_bits, cfg.color_round)
    else:
        fn = requantise(pipe, Format(cp.bits, cp.frac_bits + 8, False), out, cfg.color_round, Overflow.SAT)
    pipe.stage("out", out, 3, lambda r: [f"{fn}({r('color_product', i)})" for i in range(3)])


@builds("vlsi")
def build_vlsi(cfg) -> Pipeline:
    w = wires(cfg)
    pipe = Pipeline(module_name(cfg), doc_header(cfg, "vlsi: six u8 x weight products, the bias constant folded per "
                                                       "frame, the accumulator, the luminance shifter, the colour stage."))
    coefficient_inputs(pipe)
    frame_registers(pipe, cfg)
    wb, pr = w["weights"].bits, w["products"]
    drop = wb + 8 - pr.bits
    full = Format(wb + 8, drop, True)  # the exact product, with the binary point set so drop bits fall off
    rq_p = requantise(pipe, full, Format(pr.bits, 0, True), cfg.product_round, Overflow.SAT)
    pipe.stage("products", (pr.bits, True), 6,
               lambda r: [f"{rq_p}({wb + 8}'($signed({{1'b0, {r('coeff', i)}}})) * {wb + 8}'({r('weights', i)}))"
                          for i in range(6)], text=pr.text)
    acc = w["acc"]
    exact = max(pr.bits + 4, acc.bits)  # docs/datapath.md: the exact sum fits s(max(pb + 4, acc_bits))
    rq_a = requantise(pipe, Format(exact, 0, True), Format(acc.bits, 0, True), Rounding.TRN, cfg.acc_overflow)
    pipe.stage("acc", (acc.bits, True), 1,
               lambda r: f"{rq_a}(" + " + ".join(f"{exact}'({r('products', i)})" for i in range(6))
                         + f" - {exact}'({r('bias_constant')}))", text=acc.text)
    lum = w["lum"].format()
    fw = w["weight_shift"].bits
    left = drop + lum.frac_bits  # the largest left shift, at F = 0
    sb = max(fw, (left + 1).bit_length()) + 2
    rq_l = requantise_dynamic(pipe, Format(acc.bits, 0, True), lum.bits, False, sb, cfg.lum_round,
                              cfg.lum_overflow, left, f"shift_lum_{cfg.lum_round.name.lower()}_"
                                                      f"{cfg.lum_overflow.name.lower()}")
    pipe.stage("lum", lum, 1, lambda r: f"{rq_l}({r('acc')}, $signed({{{sb - fw}'b0, {r('weight_shift')}}}) - "
                                        f"{sb}'sd{left})")
    colour_stages(pipe, cfg, w)
    return pipe
