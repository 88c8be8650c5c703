"""RTL for vlsi (docs/datapath.md), and the luminance-to-colour stages vlsi-texel shares."""

from __future__ import annotations

from rtl_model import Format, Overflow, Rounding

from .._registry import builds
from .._emit import Pipeline, below_mask, requantise, requantise_dynamic, requantise_dynamic_split, shift_amount
from ._common import coefficient_inputs, doc_header, frame_registers, module_name, wires

__all__ = ["build_vlsi", "colour_stages", "reciprocal_255"]


def reciprocal_255(bits: int) -> tuple[int, int]:
    """(M, k) with floor(p / 255) = (p M) >> k for every p below 2^bits: M = ceil(2^k / 255), k = bits + 8.

    With M 255 = 2^k + e (0 <= e < 255), p M / 2^k = p / 255 + p e / (255 2^k), and p e < 2^k, so the
    excess stays below 1/255, the smallest distance from p / 255 up to the next integer."""
    k = bits + 8
    return -(-(1 << k) // 255), k


def _reciprocal_product(cp: Format, frac: int) -> tuple[int, int, str]:
    """floor(p / 2^frac) x M, M = ceil(2^k / 255), as both /255 forms compute it: (k, the product's bits,
    the statement assigning it to ``prod``); floor(p / (255 x 2^frac)) is then prod >> k."""
    hb = cp.bits - frac  # p >> frac
    m, k = reciprocal_255(hb)
    pb = hb + m.bit_length()
    high = f"{hb}'(p >> {frac})" if frac > 0 else "p"  # the shift reads all of p (no unused bits to lint)
    return k, pb, f"        prod = {pb}'({high}) * {pb}'d{m};  // floor(p / 2^{frac}) x ceil(2^{k} / 255)"


def _norm255(pipe: Pipeline, cp: Format, frac: int, rounding: Rounding) -> str:
    """p / (255 x 2^frac), rounded exactly by ``rounding``, saturated to a byte. floor(p / (255 x 2^frac))
    = floor(floor(p / 2^frac) / 255), and the division by 255 is a multiply by its reciprocal (no divider)."""
    k, pb, product = _reciprocal_product(cp, frac)
    b = cp.bits + 2
    name = f"div255_u{cp.bits}f{frac}_{rounding.name.lower()}"
    # p >= 0: a tie (2r = d) goes up for RND and RND_INF (away from zero is up), stays for RND_ZERO and
    # RND_MIN_INF, goes to even for RND_CONV; the truncations floor.
    up = {Rounding.RND: "(2 * r >= d)", Rounding.RND_INF: "(2 * r >= d)", Rounding.RND_ZERO: "(2 * r > d)",
          Rounding.RND_MIN_INF: "(2 * r > d)", Rounding.RND_CONV: "(2 * r > d) || (2 * r == d && q[0])"}.get(rounding)
    rounds = rounding.nearest  # only these need the remainder
    pipe.function(name, "\n".join([
        f"    function automatic logic [7:0] {name}(input logic [{cp.bits - 1}:0] p);",
        f"        logic [{pb - 1}:0] prod;",
        f"        logic [{b - 1}:0] q" + (", r, d;" if rounds else ";"),
        product,
        f"        q = {b}'(prod >> {k});",
        *([f"        d = {b}'(255) << {frac};",
           f"        r = {b}'(p) - q * d;",
           f"        q = q + {b}'({up});"] if rounds else []),
        f"        if (q > {b}'d255) q = {b}'d255;",
        f"        {name} = q[7:0];",
        "    endfunction"]))
    return name


def _norm255_split(pipe: Pipeline, cp: Format, frac: int, rounding: Rounding) -> tuple[str, str, str, int, bool]:
    """`_norm255` in steps for register stages of their own (the ``out`` and ``out_2`` cuts):
    ``div255q_*(p)``, the quotient q = floor(p / d), d = 255 x 2^frac, by the reciprocal's multiply;
    ``div255u_*(p, q)``, {q, up}: whether q rounds up, from the sign (and zero) of 2 (p - q d) - d =
    2p + (2q + 1) 2^frac - (2q + 1) 2^(frac + 8), adders and no multiplier; ``div255s_*({q, up})``, q + up
    saturated to a byte, the saturation decided beside the increment (q > 255, or q = 255 and up).
    Returns the three names, the quotient's bits and whether a step after the first reads p (only
    the nearest modes do; the truncations' up is 0)."""
    k, pb, product = _reciprocal_product(cp, frac)
    qb = pb - k  # prod < 2^pb: the quotient's bits
    tag = f"u{cp.bits}f{frac}_{rounding.name.lower()}"
    quot, up_fn, sat = f"div255q_{tag}", f"div255u_{tag}", f"div255s_{tag}"
    pipe.function(quot, "\n".join([
        "    /* verilator lint_off UNUSEDSIGNAL */  // the product's low k bits are the fraction dropped",
        f"    function automatic logic [{qb - 1}:0] {quot}(input logic [{cp.bits - 1}:0] p);",
        f"        logic [{pb - 1}:0] prod;",
        product,
        f"        {quot} = {qb}'(prod >> {k});",
        "    endfunction",
        "    /* verilator lint_on UNUSEDSIGNAL */"]))
    rounds = rounding.nearest
    if rounds:
        e = max(cp.bits, qb + 9 + frac) + 3  # room for 2p and (2q + 1) 2^(frac + 8), signed
        # up from t = 2 (p - q d) - d: t >= 0 is 2r >= d; t > 0 is 2r > d; t = 0 a tie
        rule = {Rounding.RND: "!t[E]", Rounding.RND_INF: "!t[E]", Rounding.RND_ZERO: "!t[E] && t != '0",
                Rounding.RND_MIN_INF: "!t[E] && t != '0",
                Rounding.RND_CONV: "(!t[E] && t != '0) || (t == '0 && q[0])"}[rounding].replace("E", str(e - 1))
        pipe.function(up_fn, "\n".join([
            "    /* verilator lint_off UNUSEDSIGNAL */  // RND and RND_INF read t's sign alone",
            f"    function automatic logic [{qb}:0] {up_fn}(input logic [{cp.bits - 1}:0] p, input logic [{qb - 1}:0] q);",
            f"        logic signed [{e - 1}:0] t, q2;",
            f"        q2 = $signed({e}'({{q, 1'b1}}));  // 2q + 1",
            f"        t = ($signed({e}'(p)) <<< 1) + (q2 <<< {frac}) - (q2 <<< {frac + 8});",
            f"        {up_fn} = {{q, {rule}}};",
            "    endfunction",
            "    /* verilator lint_on UNUSEDSIGNAL */"]))
    big = f"|v[{qb}:9]" if qb > 8 else "1'b0"
    top8 = f"v[{qb}:1]" if qb <= 8 else "v[8:1]"
    pipe.function(sat, "\n".join([
        *(["    /* verilator lint_off UNUSEDSIGNAL */  // a quotient of 8 bits or fewer never saturates"] if qb <= 8 else []),
        f"    function automatic logic [7:0] {sat}(input logic [{qb}:0] v);",
        "        logic [8:0] inc;",
        f"        inc = 9'({top8}) + 9'(v[0]);",
        f"        {sat} = ({big} || inc[8]) ? 8'd255 : inc[7:0];  // q > 255, or q = 255 and up",
        "    endfunction",
        *(["    /* verilator lint_on UNUSEDSIGNAL */"] if qb <= 8 else [])]))
    return quot, up_fn, sat, qb, rounds


def colour_stages(pipe: Pipeline, cfg, w: dict, cuts: tuple[str, ...] = ()) -> None:
    """color_product = R x lum (exact), then out: /255 exactly or >> 8, rounded, saturated (with the
    ``out`` cut, the /255's quotient a register stage of its own, ``out_quot``, no port)."""
    cp = w["color_product"].format()
    lum = w["lum"].format()
    pipe.stage("color_product", cp, 3, lambda r: [f"{cp.bits}'({r('rgb', i)}) * {cp.bits}'({r('lum')})"
                                                  for i in range(3)])
    out = w["out"].format()
    if cfg.color_norm == "div255" and "out" in cuts:
        quot, up_fn, sat, qb, rounds = _norm255_split(pipe, cp, lum.frac_bits, cfg.color_round)
        pipe.stage("out_quot", (qb, False), 3, lambda r: [f"{quot}({r('color_product', i)})" for i in range(3)],
                   observe=False)

        def with_up(r, i):
            return (f"{up_fn}({r('color_product', i)}, {r('out_quot', i)})" if rounds
                    else f"{{{r('out_quot', i)}, 1'b0}}")

        if "out_2" in cuts:  # the rounding decision a register stage ahead of the increment and saturation
            pipe.stage("out_up", (qb + 1, False), 3, lambda r: [with_up(r, i) for i in range(3)], observe=False)
            pipe.stage("out", out, 3, lambda r: [f"{sat}({r('out_up', i)})" for i in range(3)])
        else:
            pipe.stage("out", out, 3, lambda r: [f"{sat}({with_up(r, i)})" for i in range(3)])
        return
    if cfg.color_norm == "div255":
        fn = _norm255(pipe, cp, lum.frac_bits, cfg.color_round)
    else:
        fn = requantise(pipe, Format(cp.bits, cp.frac_bits + 8, False), out, cfg.color_round, Overflow.SAT)
    pipe.stage("out", out, 3, lambda r: [f"{fn}({r('color_product', i)})" for i in range(3)])


def vlsi_cuts(cfg) -> tuple[str, ...]:
    """vlsi's cut points, deepest first (measured on ECP5: docs/hdl.md, "Pipeline cuts"); ``out`` only where
    the colour is divided by 255 (``shift8``'s out is a shift and a rounding)."""
    return (("out", "lum", "out_2") if cfg.color_norm == "div255" else ("lum",)) + ("acc",)


@builds("vlsi", cuts=vlsi_cuts)
def build_vlsi(cfg, cuts: tuple[str, ...] = ()) -> Pipeline:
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
    if "acc" in cuts:  # two sums of three a register stage ahead (each fits s(pb + 2), so exact bits hold it)
        pipe.stage("acc_halves", (exact, True), 2, lambda r: [
            " + ".join(f"{exact}'({r('products', i)})" for i in range(3)),
            " + ".join(f"{exact}'({r('products', i)})" for i in range(3, 6)) + f" - {exact}'({r('bias_constant')})"],
            observe=False)
        pipe.stage("acc", (acc.bits, True), 1, lambda r: f"{rq_a}({r('acc_halves', 0)} + {r('acc_halves', 1)})",
                   text=acc.text)
    else:
        pipe.stage("acc", (acc.bits, True), 1,
                   lambda r: f"{rq_a}(" + " + ".join(f"{exact}'({r('products', i)})" for i in range(6))
                             + f" - {exact}'({r('bias_constant')}))", text=acc.text)
    lum = w["lum"].format()
    fw = w["weight_shift"].bits
    left = drop + lum.frac_bits  # the largest left shift, at F = 0
    sb = max(fw, (left + 1).bit_length()) + 2
    name = f"shift_lum_{cfg.lum_round.name.lower()}_{cfg.lum_overflow.name.lower()}"
    amount = lambda r: f"$signed({{{sb - fw}'b0, {r('weight_shift')}}}) - {sb}'sd{left}"  # noqa: E731
    if "lum" in cuts:  # the shifter and the rounding bits, then the adder and the saturation
        src = Format(acc.bits, 0, True)
        shift, rnd, vb, work_bits, masked = requantise_dynamic_split(pipe, src, lum.bits, False, sb, cfg.lum_round,
                                                                     cfg.lum_overflow, left, name)
        # the clamped amount and the mask below the half, once per frame (frame registers, no ports)
        clamped = lambda port: shift_amount(acc.bits, sb, amount(port))  # noqa: E731
        pipe.derived_frame("lum_shift", sb, True, lambda port: clamped(port))
        if masked:
            pipe.derived_frame("lum_below", work_bits, False, lambda port: below_mask(work_bits, clamped(port)))
        pipe.stage("lum_shifted", (vb, False), 1, lambda r: f"{shift}({r('acc')}, {r('lum_shift')}"
                                                            + (f", {r('lum_below')})" if masked else ")"), observe=False)
        pipe.stage("lum", lum, 1, lambda r: f"{rnd}({r('lum_shifted')})")
    else:
        rq_l = requantise_dynamic(pipe, Format(acc.bits, 0, True), lum.bits, False, sb, cfg.lum_round,
                                  cfg.lum_overflow, left, name)
        pipe.stage("lum", lum, 1, lambda r: f"{rq_l}({r('acc')}, {amount(r)})")
    colour_stages(pipe, cfg, w, cuts)
    return pipe
