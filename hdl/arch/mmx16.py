"""RTL for mmx16 (docs/datapath.md): PSUBW, PSLLW 7, PMULHW, PADDSW in register order, PSRAW; mmx's colour."""

from __future__ import annotations

from .._registry import builds
from .._emit import Pipeline, clamp_fn
from ._common import coefficient_inputs, doc_header, frame_registers, module_name, wires
from .mmx import mmx_colour

__all__ = ["build_mmx16"]


@builds("mmx16", cuts=("acc", "acc_2"))
def build_mmx16(cfg, cuts: tuple[str, ...] = ()) -> Pipeline:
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
    # PADDSW in register order, four saturating adds deep: level 1 (t0 + t4, t1 + t5), level 2 (+ t2, + t3),
    # level 3 their sum, level 4 the rounding offset. The cuts register levels: acc after 2, acc_2 after 1 and 3.
    after = {1: "acc_2" in cuts, 2: "acc" in cuts, 3: "acc_2" in cuts}
    lanes = {1: 2, 2: 2, 3: 1}

    def level(r, k: int, lane: int) -> str:
        """Level k's lane, reading level k - 1 from its register where a cut put one."""
        def prev(j: int) -> str:
            if after.get(k - 1):
                return r(f"acc_l{k - 1}", j if lanes[k - 1] > 1 else None)
            return level(r, k - 1, j)

        if k == 1:
            return f"paddsw({r('terms', lane)}, {r('terms', 4 + lane)})"
        if k == 2:
            return f"paddsw({prev(lane)}, {r('terms', 2 + lane)})"
        if k == 3:
            return f"paddsw({prev(0)}, {prev(1)})"
        return f"paddsw({prev(0)}, {r('round_offset')})"

    for k in (1, 2, 3):
        if after[k]:
            pipe.stage(f"acc_l{k}", (16, True), lanes[k], lambda r, k=k: [level(r, k, j) for j in range(lanes[k])],
                       observe=False)
    def acc_body(r) -> str:
        if not cuts:  # the terms in lane order first: the uncut design's port order, as before the cuts
            for i in range(6):
                r("terms", i)
        return level(r, 4, 0)

    pipe.stage("acc", (acc.bits, True), 1, acc_body, text=acc.text)
    l16 = w["lum16"].format()
    fb = w["weight_shift"].bits
    pipe.stage("lum16", l16, 1, lambda r: f"{r('acc')} >>> ({r('weight_shift')} - {fb}'d9)")
    l8 = w["lum8"].format()
    pack = clamp_fn(pipe, l16.bits, True, l8.bits, False, 0, 255, "packuswb_s16")
    pipe.stage("lum8", l8, 1, lambda r: f"{pack}({r('lum16')})")
    mmx_colour(pipe, w, "lum8")
    return pipe
