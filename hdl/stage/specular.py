"""RTL for the specular unit (docs/reflectance.md, "Fixed point: the specular unit"): the dot product with
the frame's half vector, the power by a table written per frame or by a chain of squarings (one pipeline
step per bit of the frame's exponent n), the two scaled terms added and rounded once; one texel per clock.

    table:     1 dot   2 ndoth   3 index   4 pow (the RAM's read)   5 spec   6 mix   7 out
    squaring:  1 dot   2 ndoth   3 x_0 (ndoth to P bits)   4..14 the chain (n's bits 0..10; the last is
               pow)   15 spec   16 mix   17 out

Step j holds r_j and x_j: r_(j+1) = n_j ? RND(r_j x_j) : r_j and x_(j+1) = RND(x_j x_j), each product of two
u(P + 1).P rounded back to P by pow_round. Squaring x past n's highest set bit changes no r: the model
squares only while higher bits remain, and the chain's r is the model's for every n. The table is a RAM
of 2^k + 1 entries written through table_pow_we/_addr/_data while no texel is in flight (the golden set
holds each case's table and each vector's case)."""

from __future__ import annotations

from rtl_model import Format, Overflow, Rounding, specular

from .._emit import clamp_fn, requantise
from .._registry import builds
from ._common import registers, stage_pipeline, sx

__all__ = ["build_specular"]


def specular_cuts(cfg: specular.SpecularConfig) -> tuple[str, ...]:
    """The cut points (docs/hdl.md, "Pipeline cuts"): the table form's ``pow``, its RAM read registered once
    more (``pow_read``, no port), so that a block RAM's read meets a register and not the spec multiply;
    ``ndoth``, the dot product's rounding (``dot_rounded``, no port) a register ahead of the clamp to 0..1;
    ``dot``, its three products (``dot_products``, no port) a register ahead of their sum."""
    return (("pow",) if cfg.power == "table" else ()) + ("ndoth", "dot")


@builds("specular", cuts=specular_cuts)
def build_specular(cfg: specular.SpecularConfig, cuts: tuple[str, ...] = ()):
    table = cfg.power == "table"
    f = cfg.stage.formats(cfg)
    p = cfg.pow_frac
    pipe = stage_pipeline(cfg, f"{cfg.name}: the seed's kd D + 255 ks (N.H)^n, the power by "
                               + ("a table written per frame" if table else "repeated squaring") + ", in fixed point.")
    registers(pipe, cfg, ["half", "kd", "ks"] + ([] if table else ["n"]))
    pipe.input("in_quot", f["in_quot"], 2, port="in_quot", stage="in_quot")
    pipe.input("in_z", f["in_z"], 1, port="in_z", stage="in_z")
    # in_valid is the top's handshake: the normals datapath's flag comes in as in_normal_valid
    pipe.input("in_valid", f["in_valid"], 1, port="in_normal_valid", stage="in_valid")
    pipe.input("in_diffuse", f["in_diffuse"], 3, port="in_diffuse", stage="in_diffuse")

    dot = f["dot"]

    def products(r) -> list[str]:
        return [f"{sx(r(a, la), f[a], dot.bits)} * {sx(r('half', h), f['half'], dot.bits)}"
                for a, la, h in (("in_quot", 0, 0), ("in_quot", 1, 1), ("in_z", None, 2))]

    if "dot" in cuts:  # each product fits the sum's width, which the wire table bounds over every input
        pipe.stage("dot_products", dot, 3, products, observe=False)
        pipe.stage("dot", dot, 1, lambda r: " + ".join(r("dot_products", i) for i in range(3)))
    else:
        pipe.stage("dot", dot, 1, lambda r: " + ".join(products(r)))
    d = cfg.dot_frac
    shrink = Format(dot.bits - (dot.frac_bits - d), d, True)  # dot at D fraction bits: the model's intermediate
    rq_dot = requantise(pipe, dot, shrink, cfg.dot_round, Overflow.SAT)  # cannot saturate: the width drops with the fraction
    nd = f["ndoth"]
    # N.H below 0 is 0 by definition; above 1 (a rounding up) saturates to 1.0 (the model's ndoth events)
    clip = clamp_fn(pipe, shrink.bits, True, nd.bits, False, 0, 1 << d, f"clamp_unit_{nd.bits}")
    if "ndoth" in cuts:
        pipe.stage("dot_rounded", shrink, 1, lambda r: f"{rq_dot}({r('dot')})", observe=False)
        pipe.stage("ndoth", nd, 1, lambda r: f"{clip}({r('dot_rounded')})")
    else:
        pipe.stage("ndoth", nd, 1, lambda r: f"{clip}({rq_dot}({r('dot')}))")
    pw = f["pow"]
    if table:
        k = cfg.table_bits
        ix = f["index"]
        # the bin ndoth falls in: TRN to k fraction bits (a left shift when k > D)
        pipe.stage("index", ix, 1, lambda r: f"{ix.bits}'({r('ndoth')} >> {d - k})" if d > k else
                   (f"{ix.bits}'({r('ndoth')}) << {k - d}" if k > d else r("ndoth")))
        rom = pipe.table("pow", pw.bits, (1 << k) + 1, "pow_table_%03d.hex", "table_case",
                         text=f"entry i = RND((i / 2^k)^n 2^P), {pw}")
        pipe.lookup("pow", pw, rom, lambda r: r("index"))
        if "pow" in cuts:
            pipe.stage("pow_read", pw, 1, lambda r: r("pow"), observe=False)
        _terms(pipe, cfg, f, pw, "pow_read" if "pow" in cuts else "pow")
        return pipe
    sq = Format(2 * p + 2, 2 * p, False)  # a product of two u(P + 1).P
    rq_pow = requantise(pipe, nd, pw, cfg.pow_round, Overflow.SAT)
    rq_sq = requantise(pipe, sq, pw, cfg.pow_round, Overflow.SAT)  # at most 1.0: cannot saturate
    pipe.stage("x_0", pw, 1, lambda r: f"{rq_pow}({r('ndoth')})", observe=False)
    steps = specular.N_BITS
    one = f"{pw.bits}'d{1 << p}"

    def product(a: str, b: str) -> str:
        return f"{rq_sq}({sq.bits}'({a}) * {sq.bits}'({b}))"

    for j in range(steps):
        last = j == steps - 1
        r_name = "pow" if last else f"r_{j + 1}"
        r_prev = (lambda r: one) if j == 0 else (lambda r, j=j: r(f"r_{j}"))
        pipe.stage(r_name, pw, 1, lambda r, j=j, r_prev=r_prev:
                   f"{r('n', bit=j)} ? {product(r_prev(r), r(f'x_{j}'))} : {r_prev(r)}", observe=last)
        if not last:
            pipe.stage(f"x_{j + 1}", pw, 1, lambda r, j=j: product(r(f"x_{j}"), r(f"x_{j}")), parallel=True,
                       observe=False)
    _terms(pipe, cfg, f, pw)
    return pipe


def _terms(pipe, cfg, f: dict, pw: Format, power: str = "pow") -> None:
    """spec, mix and out after the power (read from ``power``), in both forms."""
    p = cfg.pow_frac

    def ux(x: str, fmt: Format, bits: int) -> str:
        """An unsigned x (of format fmt) zero-extended to ``bits`` (no cast where it has them)."""
        return x if fmt.bits == bits else f"{bits}'({x})"

    sp = f["spec"]
    # 255 KS beside pow (no port; from the frame register): spec is then one multiply
    ks255 = Format(f["ks"].bits + 8, f["ks"].frac_bits, False)
    pipe.stage("ks255", ks255, 1, lambda r: f"{ks255.bits}'d255 * {ks255.bits}'({r('ks')})", parallel=True,
               observe=False)
    pipe.stage("spec", sp, 1, lambda r: f"{ux(r('ks255'), ks255, sp.bits)} * {ux(r(power), pw, sp.bits)}")
    mx = f["mix"]
    pipe.stage("mix", mx, 3, lambda r: [f"({ux(r('kd'), f['kd'], mx.bits)} * {ux(r('in_diffuse', c), f['in_diffuse'], mx.bits)}"
                                        f" <<< {p}) + {ux(r('spec'), sp, mx.bits)}" for c in range(3)])
    out = f["out"]
    rq_out = requantise(pipe, mx, out, Rounding.RND, Overflow.SAT)
    # no normal: the diffuse term alone, KD D_c 2^P = mix_c - spec exactly, rounded and saturated the same way
    pipe.stage("out", out, 3, lambda r: [f"{r('in_valid')} ? {rq_out}({r('mix', c)}) : "
                                         f"{rq_out}({r('mix', c)} - {ux(r('spec'), sp, mx.bits)})" for c in range(3)])
