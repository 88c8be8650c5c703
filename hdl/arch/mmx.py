"""RTL for mmx and mmx-wide (docs/datapath.md): the PMADDWD luminance, then each one's colour stage."""

from __future__ import annotations


from .._registry import builds
from .._emit import Pipeline, clamp_fn
from ._common import coefficient_inputs, doc_header, frame_registers, module_name, wires

__all__ = ["build_mmx", "build_mmx_wide", "mmx_luminance", "mmx_colour"]


def mmx_luminance(pipe: Pipeline, cfg, w: dict) -> None:
    """coeff_words .. lum16: PUNPCKLBW, PMADDWD, PADDD, PSUBD K, PSRAD F, PACKSSDW."""
    coefficient_inputs(pipe)
    frame_registers(pipe, cfg)
    cw = w["coeff_words"].format()
    pipe.stage("coeff_words", cw, 6, lambda r: [f"{cw.bits}'({r('coeff', i)})" for i in range(6)])
    mp = w["madd_pairs"]
    b = mp.bits

    def madd(r):
        def prod(i):
            return f"{b}'($signed({{1'b0, {r('coeff_words', i)}}})) * {b}'({r('weights', i)})"
        return [f"{prod(2 * j)} + {prod(2 * j + 1)}" for j in range(3)]

    pipe.stage("madd_pairs", (b, True), 3, madd, text=mp.text)
    acc = w["acc"]
    pipe.stage("acc", (acc.bits, True), 1,
               lambda r: f"{r('madd_pairs', 0)} + {r('madd_pairs', 2)} + {r('madd_pairs', 1)}", text=acc.text)
    la = w["lum_acc"]
    pipe.stage("lum_acc", (la.bits, True), 1, lambda r: f"{r('acc')} - {r('bias_constant')}", text=la.text)
    l32 = w["lum32"].format()
    pipe.stage("lum32", l32, 1, lambda r: f"{r('lum_acc')} >>> {r('weight_shift')}")
    l16 = w["lum16"].format()
    sat = clamp_fn(pipe, l32.bits, True, l16.bits, True, l16.min_raw, l16.max_raw, "packssdw")
    pipe.stage("lum16", l16, 1, lambda r: f"{sat}({r('lum32')})")


def mmx_colour(pipe: Pipeline, w: dict, lum: str) -> None:
    """color_product, color_shifted, out: PMULLW by the byte luminance, PSRLW 8, PACKUSWB."""
    cp = w["color_product"].format()
    pipe.stage("color_product", cp, 3, lambda r: [f"{cp.bits}'({r('rgb', i)}) * {cp.bits}'({r(lum)})"
                                                  for i in range(3)])
    cs = w["color_shifted"].format()
    pipe.stage("color_shifted", cs, 3, lambda r: [f"{r('color_product', i)} >> 8" for i in range(3)])
    out = w["out"].format()
    pack = clamp_fn(pipe, cs.bits, False, out.bits, False, 0, 255, "packuswb_u16")
    pipe.stage("out", out, 3, lambda r: [f"{pack}({r('color_shifted', i)})" for i in range(3)])


@builds("mmx")
def build_mmx(cfg) -> Pipeline:
    w = wires(cfg)
    pipe = Pipeline(module_name(cfg), doc_header(cfg, "mmx: the seed's MMX datapath (PMADDWD into s32, L clamped "
                                                       "to u8, PMULLW + PSRLW 8)."))
    mmx_luminance(pipe, cfg, w)
    l16, l8 = w["lum16"].format(), w["lum8"].format()
    pack = clamp_fn(pipe, l16.bits, True, l8.bits, False, 0, 255, "packuswb_s16")
    pipe.stage("lum8", l8, 1, lambda r: f"{pack}({r('lum16')})")
    mmx_colour(pipe, w, "lum8")
    return pipe


@builds("mmx-wide")
def build_mmx_wide(cfg) -> Pipeline:
    w = wires(cfg)
    pipe = Pipeline(module_name(cfg), doc_header(cfg, "mmx-wide: mmx's luminance kept as s16; PMAXSW 0, PSLLW 1, "
                                                       "PMULHUW by R x 257, PAVGW 0, PACKUSWB."))
    mmx_luminance(pipe, cfg, w)
    lp = w["lum_pos"].format()
    pmaxsw = clamp_fn(pipe, 16, True, lp.bits, True, 0, 32767, "pmaxsw_zero")
    pipe.stage("lum_pos", lp, 1, lambda r: f"{pmaxsw}({r('lum16')})")
    x2 = w["lum_x2"].format()
    pipe.stage("lum_x2", x2, 1, lambda r: f"$unsigned({r('lum_pos')}) << 1")  # PSLLW 1: lum_pos <= 32767
    rw = w["rgb_words"].format()
    pipe.stage("rgb_words", rw, 3, lambda r: [f"{{{r('rgb', i)}, {r('rgb', i)}}}" for i in range(3)])
    cp = w["color_product"].format()
    pipe.function("pmulhuw", "\n".join([
        "    function automatic logic [15:0] pmulhuw(input logic [15:0] a, input logic [15:0] b);",
        "        pmulhuw = 16'((32'(a) * 32'(b)) >> 16);  // the high half of the unsigned product",
        "    endfunction"]))
    pipe.stage("color_product", cp, 3, lambda r: [f"pmulhuw({r('rgb_words', i)}, {r('lum_x2')})" for i in range(3)])
    cr = w["color_rounded"].format()
    pipe.function("pavgw_zero", "\n".join([
        "    function automatic logic [15:0] pavgw_zero(input logic [15:0] a);",
        "        pavgw_zero = 16'((17'(a) + 17'd1) >> 1);  // (a + 0 + 1) >> 1 in 17 bits",
        "    endfunction"]))
    pipe.stage("color_rounded", cr, 3, lambda r: [f"pavgw_zero({r('color_product', i)})" for i in range(3)])
    out = w["out"].format()
    pack = clamp_fn(pipe, cr.bits, False, out.bits, False, 0, 255, "packuswb_u16")
    pipe.stage("out", out, 3, lambda r: [f"{pack}({r('color_rounded', i)})" for i in range(3)])
    return pipe
