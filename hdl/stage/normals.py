"""RTL for the normals datapath (docs/reflectance.md, "Fixed point: the normals datapath"), both forms:
the polynomial's stationary point by two exact divisions, pipelined one quotient bit per clock, and z
by a pipelined digit-recurrence square root (or the config's ROM); one texel per clock. The RGB form
(channels 3) first sums the three channels' bytes and takes 3 b from them (two stages more).

    1 centred   2 coeffs   3 det, num   4 concave and the divider's operands (no port)
    5 .. 4 + K  one quotient bit per step, K = F + 3, both quotients at once (no port)
    5 + K  the rounding of the exact quotient (no port)   6 + K  quot (SAT)   7 + K  r2
    8 + K  valid   then the root: M steps (exact; M = F + 1 floored, F + 2 rounded) or one ROM read
    z   out

The divider is restoring division of |N| = |num| 2^F by D (det where concave, else 1, as the model's
divisor) on magnitudes: step k (k = K-1 .. 0) subtracts D 2^k from the partial remainder where it
fits and sets quotient bit k. |N| >= D 2^K is flagged first: such a quotient is at least 2^K > 2^(F+1)
in magnitude and saturates whatever its low bits. Then the floor of N / D and its remainder r (0 <= r
< D) follow from the sign (for N < 0 with a remainder: -Q - 1 and D - r), and div_round adds one from
2r against D and the sign: the model's `_round_div`, exactly. The square root is the classic bit-pair
recurrence (res, rem; a trial res + b against rem, b = 4^j from the top), which gives floor(sqrt(x))
exactly; RND takes x = 4t and rounds (res + 1) / 2, as the model does."""

from __future__ import annotations

from rtl_model import Format, Rounding, normals

from .._emit import as_signed, clamp_fn, lit, round_up, sv_type
from .._registry import builds
from ._common import registers, stage_pipeline, sx

__all__ = ["build_normals"]


def normals_cuts(cfg: normals.NormalsConfig) -> tuple[str, ...]:
    """The cut points (docs/hdl.md, "Pipeline cuts"): the table form's ``z``, the root ROM's read registered
    once more (``z_read``, no port) ahead of the byte conversion 255 (x + 2^F), as the specular table's
    ``pow``; ``dv_y``, the quotient's floor and rounding decision ({qf, up}, ``dv_fu``, no port) a register
    ahead of their sum; ``out``, the bytes' RND(255 (x + 2^F) / 2^(F+1)) (``out_v``, no port) a register
    ahead of the clamp and the no-normal mux."""
    return (("z",) if cfg.sqrt != "exact" else ()) + ("dv_y", "out")


@builds("normals", cuts=normals_cuts)
def build_normals(cfg: normals.NormalsConfig, cuts: tuple[str, ...] = ()):
    fm = cfg.stage.formats(cfg)
    f = cfg.quot_frac
    pipe = stage_pipeline(cfg, f"{cfg.name}: the seed's surface normal of an LRGB PTM's luminance polynomial, a "
                               "pipelined divider and square root, in fixed point.")
    registers(pipe, cfg, ["scale", "bias"], files={"scale": "reg_scale", "bias": "reg_bias"})
    u8 = Format.u(8)

    c9, co = fm["centred"], fm["coeffs"]
    if cfg.channels == 1:
        pipe.input("in_coef", u8, 5, port="in_coef", stage="in_coef")
        pipe.stage("centred", c9, 5, lambda r: [f"{sx(r('in_coef', i), u8, c9.bits)} - "
                                                f"{sx(r('bias', i), fm['bias'], c9.bits)}" for i in range(5)])
    else:  # RGB: the three channels' bytes summed (u10), less 3 b (computed from the bias registers, observed)
        for ch in "rgb":
            pipe.input(f"in_coef_{ch}", u8, 5, port=f"in_coef_{ch}", stage=f"in_coef_{ch}")
        sm, b3 = fm["sum"], fm["bias3"]
        pipe.stage("sum", sm, 5, lambda r: [" + ".join(f"{sm.bits}'({r(f'in_coef_{ch}', i)})" for ch in "rgb")
                                            for i in range(5)])
        pipe.stage("bias3", b3, 5, lambda r: [f"{b3.bits}'d3 * {b3.bits}'({r('bias', i)})" for i in range(5)],
                   parallel=True, file="reg_bias3")
        pipe.stage("centred", c9, 5, lambda r: [f"{sx(r('sum', i), sm, c9.bits)} - {sx(r('bias3', i), b3, c9.bits)}"
                                                for i in range(5)])
    pipe.stage("coeffs", co, 5, lambda r: [f"{sx(r('centred', i), c9, co.bits)} * {sx(r('scale', i), fm['scale'], co.bits)}"
                                           for i in range(5)])
    det, num = fm["det"], fm["num"]
    a = lambda r, i, bits: sx(r("coeffs", i), co, bits)  # noqa: E731
    pipe.stage("det", det, 1, lambda r: f"{lit(4, det.bits)} * {a(r, 0, det.bits)} * {a(r, 1, det.bits)} - "
                                        f"{a(r, 2, det.bits)} * {a(r, 2, det.bits)}")
    nb = num.bits
    pipe.stage("num", num, 2, lambda r: [f"{a(r, 2, nb)} * {a(r, 4, nb)} - {lit(2, nb)} * {a(r, 1, nb)} * {a(r, 3, nb)}",
                                         f"{a(r, 2, nb)} * {a(r, 3, nb)} - {lit(2, nb)} * {a(r, 0, nb)} * {a(r, 4, nb)}"],
               parallel=True)
    # concave (det > 0 and a0 < 0) is read from det's register, a cycle later, with the divider's operands:
    # a comparison, where the same cycle as det would have taken a second copy of det's multipliers
    is_concave = lambda r: f"(({r('det')} > 0) && ({r('coeffs', 0)} < 0))"  # noqa: E731
    pipe.stage("concave", fm["concave"], 1, is_concave)

    # -- the divider: magnitudes, one quotient bit per step -------------------------------------------------
    K = f + 3  # quotient bits: |q| < 2^K unless flagged; SAT's range is [-2^(F+1), 2^(F+1))
    MW = nb + f  # |num| 2^F <= 2^(nb - 1 + F)
    DW = det.bits  # D: 0 < D < 2^(db - 1), as an unsigned register of det's width (its top bit 0)
    RW = max(MW, DW + K) + 1
    rw_fmt, d_fmt = (RW, False), (DW, False)
    pipe.stage("dv_d", d_fmt, 1, lambda r: f"{is_concave(r)} ? $unsigned({r('det')}) : {DW}'d1", parallel=True,
               observe=False)

    def magnitude(r, i):
        n = f"({RW}'({r('num', i)}) <<< {f})"
        return f"$unsigned(({r('num', i)} < 0) ? -{n} : {n})"

    pipe.stage("dv_neg", (1, False), 2, lambda r: [f"{r('num', i)} < 0" for i in range(2)], parallel=True,
               observe=False)
    pipe.stage("dv_r", rw_fmt, 2, lambda r: [magnitude(r, i) for i in range(2)], parallel=True, observe=False)
    # D in this cycle, zero-extended (a concatenation: its operand keeps its own width)
    d_inline = lambda r: f"{{{RW - DW}'d0, ({is_concave(r)} ? $unsigned({r('det')}) : {DW}'d1)}}"  # noqa: E731
    pipe.stage("dv_ovf", (1, False), 2, lambda r: [f"{magnitude(r, i)} >= ({d_inline(r)} << {K})" for i in range(2)],
               parallel=True, observe=False)
    # step k: {Q, R} in one register per lane (one comparison for both: a stage's logic is a module, and
    # Yosys shares nothing across modules)
    pipe.function("dv_step", "\n".join([
        "    // a restoring division step: where R >= D 2^k, subtract it and set quotient bit k (mk = 2^k)",
        f"    function automatic logic [{K + RW - 1}:0] dv_step(input logic [{RW - 1}:0] r, input logic [{K - 1}:0] q,",
        f"                                                   input logic [{RW - 1}:0] dk, input logic [{K - 1}:0] mk);",
        "        logic fits;",
        "        fits = r >= dk;",
        "        dv_step = {fits ? (q | mk) : q, fits ? r - dk : r};",
        "    endfunction"]))
    R_of = lambda x: f"{x}[{RW - 1}:0]"  # noqa: E731  (the parts of a step's register)
    Q_of = lambda x: f"{x}[{K + RW - 1}:{RW}]"  # noqa: E731
    prev = None
    for k in range(K - 1, -1, -1):
        pipe.stage(f"dv_s{k}", (K + RW, False), 2, lambda r, k=k, prev=prev: [
            f"dv_step({R_of(r(prev, i)) if prev else r('dv_r', i)}, {Q_of(r(prev, i)) if prev else f'{K}' + chr(39) + 'd0'}, "
            f"{RW}'({r('dv_d')}) << {k}, {K}'d1 << {k})" for i in range(2)], observe=False)
        prev = f"dv_s{k}"
    # the floor of N / D and its remainder from the magnitudes, then div_round, before saturation
    Y = K + 3
    qmax, qmin = (1 << (f + 1)) - 1, -(1 << (f + 1))
    up = round_up(cfg.div_round, "{neg, 1'b1}", "qf", "rf2", f"{DW + 2}'(d)", Y)
    floor_only = cfg.div_round is Rounding.TRN  # the floor itself: no remainder is looked at
    rem = (lambda *lines: []) if floor_only else (lambda *lines: list(lines))

    def rounding_fn(name: str, split: bool) -> str:
        """The floor and r = N - floor D from |N| = q D + rm, then div_round: ``name`` returns qf + up
        (signed, Y bits), or with ``split`` {qf, up} (Y + 1 bits), the last adder left to the next stage;
        one text for both, so the cut form computes what the one-step form does."""
        ovf = f"neg ? {lit(qmin - 1, Y)} : {lit(qmax + 1, Y)}"
        if split:
            result, last = f"logic [{Y}:0]", f"        {name} = {{qf, {'1' + chr(39) + 'b0' if floor_only else '|(' + up + ')'}}};"
            saturated = f"        if (ovf) {name} = {{{ovf}, 1'b0}};"
        else:
            result = f"logic signed [{Y - 1}:0]"
            last = f"        {name} = qf + {up};" if not floor_only else f"        {name} = qf;"
            saturated = f"        if (ovf) {name} = {ovf};"
        return pipe.function(name, "\n".join([
            f"    // floor(N / D) and r = N - floor D (0 <= r < D) from |N| = q D + rm, then {cfg.div_round.name};",
            "    // a flagged quotient (|N| >= D 2^K) lies beyond both ends of the wire, so it saturates",
            f"    function automatic {result} {name}(input logic [{K - 1}:0] q, input logic [{RW - 1}:0] rm,",
            "                                                        input logic neg, input logic ovf"
            + ("" if floor_only else f", input logic [{DW - 1}:0] d") + ");",
            f"        logic signed [{Y - 1}:0] qf;",
            *rem(f"        logic [{DW + 1}:0] rf2;"),
            "        if (!neg) begin",
            f"            qf = {Y}'($signed({{1'b0, q}}));",
            *rem(f"            rf2 = {DW + 2}'(rm) << 1;"),
            "        end else if (rm == '0) begin",
            f"            qf = -({Y}'($signed({{1'b0, q}})));  // parenthesised: Yosys 0.23 reads -W'(x) as a cast of size -W",
            *rem("            rf2 = '0;"),
            "        end else begin",
            f"            qf = -({Y}'($signed({{1'b0, q}}))) - {lit(1, Y)};",
            *rem(f"            rf2 = ({DW + 2}'(d) - {DW + 2}'(rm)) << 1;"),
            "        end",
            last, saturated,
            "    endfunction"]))

    def dv_args(r, i) -> str:
        return (f"{Q_of(r(prev, i))}, {R_of(r(prev, i))}, {r('dv_neg', i)}, {r('dv_ovf', i)}"
                + ("" if floor_only else f", {r('dv_d')}"))

    if "dv_y" in cuts:  # {qf, up}, then qf + up
        floor_up = rounding_fn("dv_floor_up", split=True)
        pipe.stage("dv_fu", (Y + 1, False), 2, lambda r: [f"{floor_up}({dv_args(r, i)})" for i in range(2)],
                   observe=False)
        pipe.stage("dv_y", (Y, True), 2, lambda r: [f"$signed({r('dv_fu', i)}[{Y}:1]) + (({r('dv_fu', i)}[0]) ? "
                                                     f"{lit(1, Y)} : {lit(0, Y)})" for i in range(2)], observe=False)
    else:
        dv_round = rounding_fn("dv_round", split=False)
        pipe.stage("dv_y", (Y, True), 2, lambda r: [f"{dv_round}({dv_args(r, i)})" for i in range(2)], observe=False)
    qt = fm["quot"]
    sat = clamp_fn(pipe, Y, True, qt.bits, True, qmin, qmax, f"sat_quot_{qt.bits}")
    pipe.stage("quot", qt, 2, lambda r: [f"{sat}({r('dv_y', i)})" for i in range(2)])
    pipe.stage("dv_sat", (1, False), 2, lambda r: [f"({r('dv_y', i)} > {lit(qmax, Y)}) || ({r('dv_y', i)} < {lit(qmin, Y)})"
                                                    for i in range(2)], parallel=True, observe=False)
    r2 = fm["r2"]
    pipe.stage("r2", r2, 1, lambda r: " + ".join(f"$unsigned({r2.bits}'({r('quot', i)}) * {r2.bits}'({r('quot', i)}))"
                                                 for i in range(2)))
    one = 1 << (2 * f)
    ok = lambda r: (f"{r('concave')} && !{r('dv_sat', 0)} && !{r('dv_sat', 1)} && "  # noqa: E731
                    f"({r('r2')} <= {r2.bits}'d{one})")
    pipe.stage("valid", fm["valid"], 1, ok)
    tw = 2 * f + 1  # t = 2^(2F) - r2 (2F fraction bits) where valid, else 0
    pipe.stage("sq_t", (tw, False), 1, lambda r: f"({ok(r)}) ? {tw}'({r2.bits}'d{one} - {r('r2')}) : {tw}'d0",
               parallel=True, observe=False)
    z = fm["z"]
    if cfg.sqrt == "exact":
        rounded = cfg.sqrt_round.name == "RND"
        M = f + 2 if rounded else f + 1  # isqrt(4t) <= 2^(F+1), isqrt(t) <= 2^F
        XW = 2 * M + 1
        x0 = (lambda r: f"{XW}'({r('sq_t')}) << 2") if rounded else (lambda r: f"{XW}'({r('sq_t')})")
        pipe.stage("sq_rem", (XW, False), 1, x0, observe=False)
        pipe.function("sq_step", "\n".join([
            "    // a bit-pair square-root step: trial = res + b (b = 4^j); where rem >= trial, rem -= trial and",
            "    // res = res / 2 + b, else res = res / 2; {res, rem} out",
            f"    function automatic logic [{2 * XW - 1}:0] sq_step(input logic [{XW - 1}:0] rem, input logic [{XW - 1}:0] res,",
            f"                                                   input logic [{XW - 1}:0] b);",
            f"        logic [{XW - 1}:0] trial;",
            "        logic fits;",
            "        trial = res + b;",
            "        fits = rem >= trial;",
            "        sq_step = {fits ? (res >> 1) + b : (res >> 1), fits ? rem - trial : rem};",
            "    endfunction"]))
        pipe.function("sq_last", "\n".join([
            "    // the last step (b = 1): res alone (its remainder is not needed)",
            f"    function automatic logic [{XW - 1}:0] sq_last(input logic [{XW - 1}:0] rem, input logic [{XW - 1}:0] res);",
            f"        sq_last = (rem >= res + {XW}'d1) ? (res >> 1) + {XW}'d1 : (res >> 1);",
            "    endfunction"]))
        rem_of = lambda x: f"{x}[{XW - 1}:0]"  # noqa: E731
        res_of = lambda x: f"{x}[{2 * XW - 1}:{XW}]"  # noqa: E731
        prev = None
        for j in range(M - 1, -1, -1):
            args = lambda r, j=j, prev=prev: (  # noqa: E731
                f"sq_step({rem_of(r(prev)) if prev else r('sq_rem')}, {res_of(r(prev)) if prev else f'{XW}' + chr(39) + 'd0'}, "
                f"{XW}'d1 << {2 * j})")
            if j > 0:
                pipe.stage(f"sq_s{j}", (2 * XW, False), 1, args, observe=False)
            else:  # the last step (b = 1): res alone, floor(sqrt(x)) < 2^M (one bit more where RND adds 1 to it)
                width = M + rounded
                pipe.stage("sq_s0", (width, False), 1, lambda r, prev=prev: f"{width}'(sq_last({rem_of(r(prev))}, "
                           f"{res_of(r(prev))}))", observe=False)
            prev = f"sq_s{j}"
        prev_res = "sq_s0"
        pipe.stage("z", z, 1, (lambda r: f"{z.bits}'(({r(prev_res)} + {M + 1}'d1) >> 1)") if rounded
                   else (lambda r: r(prev_res)))
    else:
        k = cfg.sqrt_table_bits
        table = normals.sqrt_table(cfg)
        cases = [f"            {k + 1}'d{i}: sqrt_rom = {z.bits}'d{int(v)};" for i, v in enumerate(table)]
        pipe.function("sqrt_rom", "\n".join([
            "    // z = sqrt(i 2^(2F - k)) to F bits, nearest, for i = 0..2^k (the model's sqrt_table, a ROM)",
            f"    function automatic {sv_type(z.bits, False)} sqrt_rom(input logic [{k}:0] i);",
            "        case (i)", *cases, f"            default: sqrt_rom = {z.bits}'d0;  // i > 2^k: t <= 2^(2F) excludes it",
            "        endcase", "    endfunction"]))
        s = 2 * f - k  # the index: t's top k + 1 bits (all of them when k = 2F)
        pipe.stage("z", z, 1, lambda r: f"sqrt_rom({k + 1}'({r('sq_t')} >> {s}))" if s else f"sqrt_rom({r('sq_t')})")
    out = fm["out"]
    bw = f + 14

    def byte_fn(src_bits: int, signed: bool, name: str) -> str:
        return pipe.function(name, "\n".join([
            "    // RND(255 (x + 2^F) / 2^(F+1)), clamped to 0..255: the normal map's byte of x",
            f"    function automatic logic [7:0] {name}(input {sv_type(src_bits, signed)} x);",
            f"        logic signed [{bw - 1}:0] v;",
            f"        v = ({lit(255, bw)} * ({bw}'({as_signed('x', signed)}) + {lit(1 << f, bw)}) + {lit(1 << f, bw)}) >>> {f + 1};",
            f"        if (v > {lit(255, bw)}) v = {lit(255, bw)};",
            f"        else if (v < {lit(0, bw)}) v = {lit(0, bw)};",
            "        " + name + " = v[7:0];",
            "    endfunction"]))

    bq, bz = byte_fn(qt.bits, True, "nbyte_quot"), byte_fn(z.bits, False, "nbyte_z")
    flat = (128, 128, 255)  # a texel with no normal: straight up
    root = "z"
    if "z" in cuts:
        pipe.stage("z_read", z, 1, lambda r: r("z"), observe=False)
        root = "z_read"
    if "out" in cuts:  # the scaled value a register ahead of its clamp (the byte functions' two halves)
        scaled = lambda src_bits, signed, x: (  # noqa: E731
            f"({lit(255, bw)} * ({bw}'({as_signed(x, signed)}) + {lit(1 << f, bw)}) + {lit(1 << f, bw)}) >>> {f + 1}")
        pipe.stage("out_v", (bw, True), 3, lambda r: [scaled(qt.bits, True, r("quot", 0)), scaled(qt.bits, True, r("quot", 1)),
                                                      scaled(z.bits, False, r(root))], observe=False)
        clip = clamp_fn(pipe, bw, True, 8, False, 0, 255, "clamp_byte")
        pipe.stage("out", out, 3, lambda r: [f"{r('valid')} ? {clip}({r('out_v', c)}) : 8'd{flat[c]}" for c in range(3)])
        return pipe
    pipe.stage("out", out, 3, lambda r: [
        f"{r('valid')} ? {bq}({r('quot', 0)}) : 8'd{flat[0]}", f"{r('valid')} ? {bq}({r('quot', 1)}) : 8'd{flat[1]}",
        f"{r('valid')} ? {bz}({r(root)}) : 8'd{flat[2]}"])
    return pipe
