"""RTL for the diffuse-gain stage (docs/reflectance.md, "Fixed point: the diffuse-gain stage"): each
texel's six coefficients transformed about the normals datapath's (u0, v0) with the frame's gain, one
texel per clock. Seven register stages, one per row group of the wire table:

    1 centred, one_minus_g   2 coeffs (and u0^2, v0^2, u0 v0: no port)   3 p3, p4, q, curv   4 p3r, p4r, qr
    5 d3, d4, e5             6 lin3, lin4, const5            7 out (the valid mux after both roundings)

Every product is written at its wire's width with both operands sign-extended to it: the wire holds
the exact value (the table's widths are bounds), so arithmetic modulo 2^W gives it exactly."""

from __future__ import annotations

from rtl_model import Format, Overflow, gain

from .._emit import lit, requantise
from .._registry import builds
from ._common import registers, stage_pipeline, sx

__all__ = ["build_gain"]


#: Where a product's factor wider than a MULT18X18D's 18-bit signed input splits: its low 17 bits
#: (unsigned, so 18 bits signed) and its high bits, every partial product then within one DSP.
_SPLIT = 17


def _parts(x: str, fmt, width: int) -> list[tuple[str, int]]:
    """The signal ``x`` (of format ``fmt``) as (part, shift) pairs summing to it, each part a signed value of
    ``width`` bits: the value itself when it fits 18 signed bits, else its low `_SPLIT` bits (unsigned) at 0
    and its high bits (of x's signedness) at `_SPLIT`."""
    def signed(y: str, unsigned: bool) -> str:
        return f"{width}'($signed({{1'b0, {y}}}))" if unsigned else f"{width}'($signed({y}))"

    if fmt.bits + (not fmt.signed) <= 18:
        return [(signed(x, not fmt.signed), 0)]
    return [(signed(f"{x}[{_SPLIT - 1}:0]", True), 0), (signed(f"{x}[{fmt.bits - 1}:{_SPLIT}]", not fmt.signed), _SPLIT)]


def gain_cuts(cfg: gain.GainConfig) -> tuple[str, ...]:
    """The cut points (docs/hdl.md, "Pipeline cuts"): ``terms``, the seven products of p3, p4 and q
    (``p3_products``, ``p4_products``, ``q_products``, no port) a register ahead of their sums; ``split``,
    those products and curv's as the partial products of their factors' 17-bit low parts (unsigned) and
    high parts (``<stage>_partials``, no port; each within one MULT18X18D) a register ahead of their sums,
    shifted into place (the same products exactly)."""
    return ("terms", "split")


@builds("gain", cuts=gain_cuts)
def build_gain(cfg: gain.GainConfig, cuts: tuple[str, ...] = ()):
    f = cfg.stage.formats(cfg)
    pipe = stage_pipeline(cfg, "gain: the seed's diffuse-gain transform of a texel's six coefficients about its "
                               "normal (u0, v0), in fixed point.")
    registers(pipe, cfg, ["scale", "bias", "gain"])
    pipe.input("in_coef", f["in_coef"], 6, port="in_coef", stage="in_coef")
    pipe.input("in_quot", f["in_quot"], 2, port="in_quot", stage="in_quot")
    # in_valid is the top's handshake: the normals datapath's flag comes in as in_normal_valid
    pipe.input("in_valid", f["in_valid"], 1, port="in_normal_valid", stage="in_valid")

    c9 = f["centred"]
    pipe.stage("centred", c9, 6, lambda r: [f"{sx(r('in_coef', i), f['in_coef'], 9)} - {sx(r('bias', i), f['bias'], 9)}"
                                            for i in range(6)])
    om = f["one_minus_g"]  # 1 - g as the frame's register G gives it: 2^FG - G, exact
    pipe.stage("one_minus_g", om, 1,
               lambda r: f"{lit(1 << cfg.gain_frac, om.bits)} - {sx(r('gain'), f['gain'], om.bits)}", parallel=True)
    co = f["coeffs"]
    pipe.stage("coeffs", co, 6, lambda r: [f"{sx(r('centred', i), c9, co.bits)} * {sx(r('scale', i), f['scale'], co.bits)}"
                                           for i in range(6)])
    qf = f["in_quot"]
    # u0^2, v0^2, u0 v0 beside coeffs (no port): q is then one multiply deep, as p3 and p4 are
    uvf = Format(2 * qf.bits, 2 * qf.frac_bits, True)  # a product of two s(F + 2).F, exact
    pipe.stage("uv", uvf, 3, lambda r: [f"{sx(r('in_quot', a), qf, uvf.bits)} * {sx(r('in_quot', b), qf, uvf.bits)}"
                                        for a, b in ((0, 0), (1, 1), (0, 1))], parallel=True, observe=False)

    def products(r, bits, *terms) -> list[str]:
        """Each product, every factor sign-extended to ``bits``: terms are (factor, ...) tuples of (signal,
        lane, format) and an optional leading integer constant."""
        out = []
        for t in terms:
            k = t[0] if isinstance(t[0], int) else 1
            factors = [sx(r(s, lane), fmt, bits) for s, lane, fmt in (t[1:] if isinstance(t[0], int) else t)]
            out.append(" * ".join(([lit(k, bits)] if k != 1 else []) + factors))
        return out

    a = lambda i: ("coeffs", i, co)  # noqa: E731
    u, v = ("in_quot", 0, qf), ("in_quot", 1, qf)
    p3, q = f["p3"], f["q"]
    sums = {"p3": (p3, lambda r: products(r, p3.bits, (2, a(0), u), (a(2), v))),
            "p4": (f["p4"], lambda r: products(r, p3.bits, (2, a(1), v), (a(2), u))),
            "q": (q, lambda r: products(r, q.bits, (a(0), ("uv", 0, uvf)), (a(1), ("uv", 1, uvf)), (a(2), ("uv", 2, uvf))))}
    # The same products as (factor, factor, constant shift), for the split: p3 = 2 a0 u + a2 v, p4 = 2 a1 v + a2 u,
    # q = sum a_i uv_i, curv_i = G a_i (sums keeps the one-step text the uncut RTL has always had, byte for byte)
    factors = {"p3": [(a(0), u, 1), (a(2), v, 0)], "p4": [(a(1), v, 1), (a(2), u, 0)],
               "q": [(a(i), ("uv", i, uvf), 0) for i in range(3)],
               "curv": [(("gain", None, f["gain"]), a(i), 0) for i in range(3)]}
    widths = {"p3": p3.bits, "p4": p3.bits, "q": q.bits, "curv": f["curv"].bits}

    def partials(name: str) -> list[tuple[int, tuple, tuple, str, int]]:
        """(product, factor, factor, part template with @A@ and @B@ for them, shift) for each partial product."""
        out = []
        for j, (fa, fb, k) in enumerate(factors[name]):
            out += [(j, fa, fb, f"{pa} * {pb}", sa + sb + k) for pa, sa in _parts("@A@", fa[2], widths[name])
                    for pb, sb in _parts("@B@", fb[2], widths[name])]
        return out

    def summed(name: str):
        """The body of the stage summing ``name``'s partial products, per product, shifted into place."""
        ps = partials(name)
        return lambda r: [" + ".join(f"({r(f'{name}_partials', m)} <<< {ps[m][4]})" if ps[m][4] else r(f"{name}_partials", m)
                                     for m in range(len(ps)) if ps[m][0] == j) for j in range(len(factors[name]))]

    if "split" in cuts:  # each partial product fits its sum's width, as the whole product does
        for j, name in enumerate(("p3", "p4", "q", "curv")):
            ps = partials(name)
            pipe.stage(f"{name}_partials", (widths[name], True), len(ps), lambda r, ps=ps: [
                t.replace("@A@", r(fa[0], fa[1])).replace("@B@", r(fb[0], fb[1])) for _, fa, fb, t, _ in ps],
                parallel=j > 0, observe=False)
        for name in ("p3", "p4", "q"):
            sums[name] = (sums[name][0], summed(name))
    if "terms" in cuts:
        # each product fits its sum's width, which the wire table bounds over every input: the products a
        # register, then the sums (and curv beside them, so that the stages after read what they read uncut)
        for j, (name, (fmt, body)) in enumerate(sums.items()):
            pipe.stage(f"{name}_products", fmt, len(body(lambda *x, **k: "x")), body, parallel=j > 0, observe=False)
        for j, (name, (fmt, body)) in enumerate(sums.items()):
            k = len(body(lambda *x, **kw: "x"))
            pipe.stage(name, fmt, 1, lambda r, name=name, k=k: " + ".join(r(f"{name}_products", i) for i in range(k)),
                       parallel=j > 0)
    else:
        for j, (name, (fmt, body)) in enumerate(sums.items()):
            pipe.stage(name, fmt, 1, lambda r, body=body: " + ".join(body(r)), parallel=j > 0)
    cv = f["curv"]
    pipe.stage("curv", cv, 3, summed("curv") if "split" in cuts else
               lambda r: [f"{sx(r('gain'), f['gain'], cv.bits)} * {sx(r('coeffs', i), co, cv.bits)}" for i in range(3)],
               parallel=True)
    rq_p = requantise(pipe, p3, f["p3r"], cfg.term_round, Overflow.SAT)  # cannot saturate: the widths are bounds
    rq_q = requantise(pipe, q, f["qr"], cfg.term_round, Overflow.SAT)
    pipe.stage("p3r", f["p3r"], 1, lambda r: f"{rq_p}({r('p3')})")
    pipe.stage("p4r", f["p4r"], 1, lambda r: f"{rq_p}({r('p4')})", parallel=True)
    pipe.stage("qr", f["qr"], 1, lambda r: f"{rq_q}({r('q')})", parallel=True)
    for name, src in (("d3", "p3r"), ("d4", "p4r"), ("e5", "qr")):
        d = f[name]
        pipe.stage(name, d, 1, lambda r, d=d, src=src: f"{sx(r('one_minus_g'), om, d.bits)} * {sx(r(src), f[src], d.bits)}",
                   parallel=name != "d3")
    align = cfg.term_frac + cfg.gain_frac - cfg.normals.scale_fmt.frac_bits  # >= 0, a config precondition
    for name, lane, src, op in (("lin3", 3, "d3", "+"), ("lin4", 4, "d4", "+"), ("const5", 5, "e5", "-")):
        d = f[name]
        pipe.stage(name, d, 1, lambda r, d=d, lane=lane, src=src, op=op:
                   f"({sx(r('coeffs', lane), co, d.bits)} <<< {align}) {op} {sx(r(src), f[src], d.bits)}",
                   parallel=name != "lin3")
    out = f["out"]
    rq_c = requantise(pipe, cv, out, cfg.out_round, Overflow.SAT)
    rq_l = requantise(pipe, f["lin3"], out, cfg.out_round, Overflow.SAT)
    rq_k = requantise(pipe, f["const5"], out, cfg.out_round, Overflow.SAT)
    rq_a = requantise(pipe, co, out, cfg.out_round, Overflow.SAT)

    def mux(r):
        gained = [f"{rq_c}({r('curv', i)})" for i in range(3)] + [f"{rq_l}({r('lin3')})", f"{rq_l}({r('lin4')})",
                                                                    f"{rq_k}({r('const5')})"]
        # a texel the normals datapath flags invalid passes its own coefficients, rounded the same way
        return [f"{r('in_valid')} ? {g} : {rq_a}({r('coeffs', i)})" for i, g in enumerate(gained)]

    pipe.stage("out", out, 6, mux)
    return pipe
