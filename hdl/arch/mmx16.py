"""RTL for mmx16 (docs/datapath.md): PSUBW, PSLLW 7, PMULHW, PADDSW in register order, PSRAW; mmx's colour."""

from __future__ import annotations

from .._registry import builds
from .._emit import Pipeline, clamp_fn
from ._common import coefficient_inputs, doc_header, frame_registers, module_name, wires
from .mmx import mmx_colour

__all__ = ["build_mmx16"]


@builds("mmx16")
def build_mmx16(cfg) -> Pipeline:
    w = wires(cfg)
    pipe = Pipeline(module_name(cfg), doc_header(cfg, "mmx16: sixteen-bit lanes only (PMULHW products, PADDSW "
                                                       "accumulation, PSRAW), then mmx's clamp and colour stage."))
    coefficient_inputs(pipe)
    frame_registers(pipe, cfg)
    cw = w["coeff_words"].format()
    pipe.stage("coeff_words", cw, 6, lambda r: [f"{cw.bits}'({r('coeff', i)})" for i in range(6)])
    cc = w["coeff_centred"].format()
    pipe.stage("coeff_centred", cc, 6, lambda r: [f"$signed({r('coeff_words', i)}) - {r('bias', i)}"
                                                  for i in range(6)])
    cs = w["coeff_shifted"].format()
    pipe.stage("coeff_shifted", cs, 6, lambda r: [f"{r('coeff_centred', i)} <<< 7" for i in range(6)])
    t = w["terms"]
    pipe.function("pmulhw", "\n".join([
        "    function automatic logic signed [15:0] pmulhw(input logic signed [15:0] a, input logic signed [15:0] b);",
        "        pmulhw = 16'((32'(a) * 32'(b)) >>> 16);  // the high half of the signed product: floor(a b / 2^16)",
        "    endfunction"]))
    pipe.stage("terms", (t.bits, True), 6, lambda r: [f"pmulhw({r('coeff_shifted', i)}, {r('weights', i)})"
                                                      for i in range(6)], text=t.text)
    pipe.function("paddsw", "\n".join([
        "    function automatic logic signed [15:0] paddsw(input logic signed [15:0] a, input logic signed [15:0] b);",
        "        logic signed [16:0] s;",
        "        s = 17'(a) + 17'(b);",
        "        if (s > 17'sd32767) s = 17'sd32767;",
        "        else if (s < -17'sd32768) s = -17'sd32768;",
        "        paddsw = $signed(s[15:0]);",
        "    endfunction"]))
    acc = w["acc"]

    def tree(r):
        t_ = [r("terms", i) for i in range(6)]
        b0 = f"paddsw(paddsw({t_[0]}, {t_[4]}), {t_[2]})"
        b1 = f"paddsw(paddsw({t_[1]}, {t_[5]}), {t_[3]})"
        return f"paddsw(paddsw({b0}, {b1}), {r('round_offset')})"

    pipe.stage("acc", (acc.bits, True), 1, tree, text=acc.text)
    l16 = w["lum16"].format()
    fb = w["weight_shift"].bits
    pipe.stage("lum16", l16, 1, lambda r: f"{r('acc')} >>> ({r('weight_shift')} - {fb}'d9)")
    l8 = w["lum8"].format()
    pack = clamp_fn(pipe, l16.bits, True, l8.bits, False, 0, 255, "packuswb_s16")
    pipe.stage("lum8", l8, 1, lambda r: f"{pack}({r('lum16')})")
    mmx_colour(pipe, w, "lum8")
    return pipe
