"""Pipeline cuts (`hdl.generate(cfg, cuts=k)`, `--pipeline-cuts K`): each splits one of the builder's deepest
stages into two register stages with every wire's value unchanged. Proved three ways: every cut design passes
its preset's golden set (every wire, the valid chain), the split functions equal the one-step ones on every
input of the /255 and on every shift amount of the luminance shifter (Icarus, each rounding mode), and an
uncut design is the design it was."""

from __future__ import annotations

import re

import pytest

import golden
import hdl
import rtl_model
from ptmsim.cli import main
from rtl_model import Rounding

pytestmark = pytest.mark.rtl

CUT_ARCHS = ["mmx16", "vlsi", "vlsi-texel"]


def test_the_cut_points_and_what_is_refused():
    assert hdl.cut_points(rtl_model.preset("vlsi")) == ("out", "lum", "out_2", "acc")
    assert hdl.cut_points(rtl_model.preset("vlsi").replace(color_norm="shift8")) == ("lum", "acc")
    assert hdl.cut_points(rtl_model.preset("mmx16")) == ("acc", "acc_2")
    assert hdl.cut_points(rtl_model.preset("mmx")) == ()
    with pytest.raises(rtl_model.ConfigError, match=r"outside 0\.\.4 \(its cut points, in order: out, lum, out_2, acc\)"):
        hdl.generate(rtl_model.preset("vlsi"), cuts=5)
    with pytest.raises(rtl_model.ConfigError, match="has no cut points"):
        hdl.generate(rtl_model.preset("mmx"), cuts=1)
    d = hdl.generate(rtl_model.preset("vlsi"), cuts=3)
    assert d.top == "ptm_vlsi_c3" and d.latency == hdl.generate(rtl_model.preset("vlsi")).latency + 3
    assert "ptm_vlsi__" not in d.sv  # every module carries the cut design's name: both can sit in one design


def _first_and_all(arch: str) -> list[int]:
    """One cut and every cut: each split appears once alone and once beside all the others (the designs
    between differ from these only in which of the same splits they take; hdl lint and the report's
    --target-mhz runs build them)."""
    return sorted({1, len(hdl.cut_points(rtl_model.preset(arch)))})


@pytest.mark.parametrize("arch,k", [(a, k) for a in CUT_ARCHS for k in _first_and_all(a)])
def test_every_cut_design_passes_its_presets_set(golden_sets, tmp_path, arch, k):
    design = hdl.generate(rtl_model.preset(arch), cuts=k)
    assert hdl.lint(design) == []
    out = hdl.run_plain_bench(design, golden_sets[arch], tmp_path)
    n = golden.read_manifest(golden_sets[arch])["vectors"]
    assert f"PASS {n} vectors" in out, out[-1500:]


def _module(sv: str, name: str) -> tuple[str, list[tuple[str, str]]]:
    """A stage module's text and its ports (direction, name)."""
    i = sv.index(f"module {name} (")
    j = sv.index("endmodule", i) + len("endmodule")
    header = sv[i:sv.index(");", i)]
    return sv[i:j], re.findall(r"^\s*(input|output)\s+logic\s+(?:signed\s+)?(?:\[\d+:\d+\]\s*)?(\w+)", header, re.M)


#: How the bench names what a stage module's port carries: the colour products p<lane>, the quotients q<lane>,
#: {q, up} v<lane>, the accumulator, the frame's weight shift and the derived amount and mask.
_SOURCES = [(r"s_color_product_(\d)(?:_d\d+)?", r"p\1"), (r"s_out_quot_(\d)", r"q\1"), (r"s_out_up_(\d)", r"v\1"),
            (r"s_acc", "acc"), (r"r_frame_weight_shift", "ws"), (r"r_frame_lum_shift", "lum_shift"),
            (r"r_frame_lum_below", "lum_below"), (r"s_lum_shifted", "ls")]


def _instance(text_ports, module: str, outputs: str) -> str:
    _, ports = text_ports
    conn = []
    for d, name in ports:
        if d == "output":
            lane = name.split("_")[-1] if name != "result" else ""
            conn.append(f".{name}({outputs}{lane})")
            continue
        conn.append(f".{name}({next(re.sub(p, r, name) for p, r in _SOURCES if re.fullmatch(p, name))})")
    return f"    {module} u_{module} ({', '.join(conn)});"


def _equivalence_bench(one, cut, every_product: bool = True) -> str:
    """A bench of the one-step out and lum stages of ``one`` beside the split ones of ``cut``: every 21-bit
    colour product through both /255s (``every_product``; else each multiple of d = 255 x 2^4 and each
    tie, with their neighbours, and 20,000 random products: where the modes differ), and for every
    weight shift, accumulators at every rounding point of that shift (ties and their neighbours),
    powers of two and their neighbours, and random ones."""
    mods = {m: _module(one.sv, f"{one.top}__{m}") for m in ("out", "lum")}
    cuts = {m: _module(cut.sv, f"{cut.top}__{m}") for m in ("out_quot", "out_up", "out", "lum_shifted", "lum")}
    derived = dict(re.findall(r"^\s*(r_frame_lum_\w+) <= (.*);$", cut.sv, re.M))
    qb = int(re.search(r"output logic \[(\d+):0\] result_0", cuts["out_quot"][0]).group(1)) + 1
    lb = int(re.search(r"output logic \[(\d+):0\] result", cuts["lum_shifted"][0]).group(1)) + 1
    acc_bits = int(re.search(r"input  logic signed \[(\d+):0\] s_acc", mods["lum"][0]).group(1)) + 1
    wsb = int(re.search(r"input  logic \[(\d+):0\] r_frame_weight_shift", mods["lum"][0]).group(1)) + 1
    pb = int(re.search(r"input  logic \[(\d+):0\] s_color_product_0", mods["out"][0]).group(1)) + 1
    lum_bits = int(re.search(r"output logic \[(\d+):0\] result", mods["lum"][0]).group(1)) + 1
    d = 255 << one.cfg.lum_frac_bits  # the /255's divisor: its multiples and ties are where the modes differ
    lines = ["`timescale 1ns / 1ps", "module tb_cuts;",
             f"    logic [{pb - 1}:0] p0, p1, p2;", f"    logic [{qb - 1}:0] q0, q1, q2;", f"    logic [{qb}:0] v0, v1, v2;",
             "    logic [7:0] one0, one1, one2, cut0, cut1, cut2;",
             f"    logic signed [{acc_bits - 1}:0] acc;", f"    logic [{wsb - 1}:0] ws, frame_weight_shift;",
             f"    logic [{lb - 1}:0] ls;", f"    logic [{lum_bits - 1}:0] lum_one, lum_cut;",
             "    integer i, s, m, e, n, bad;"]
    for name, expr in derived.items():
        width = re.search(rf"logic (signed )?\[(\d+):0\] {name};", cut.sv)
        lines.append(f"    logic {width.group(1) or ''}[{width.group(2)}:0] {name[8:]};")
        lines.append(f"    assign {name[8:]} = {expr};")
    lines += ["    assign frame_weight_shift = ws;",
              _instance(mods["out"], f"{one.top}__out", "one"), _instance(mods["lum"], f"{one.top}__lum", "lum_one"),
              _instance(cuts["out_quot"], f"{cut.top}__out_quot", "q"), _instance(cuts["out_up"], f"{cut.top}__out_up", "v"),
              _instance(cuts["out"], f"{cut.top}__out", "cut"),
              _instance(cuts["lum_shifted"], f"{cut.top}__lum_shifted", "ls"),
              _instance(cuts["lum"], f"{cut.top}__lum", "lum_cut"),
              "    task automatic check_out(input integer at);",
              "        begin",
              "            #1; n = n + 3;",
              "            if (one0 !== cut0 || one1 !== cut1 || one2 !== cut2) begin",
              "                if (bad < 10) $display(\"OUT MISMATCH p %0d %0d %0d (at %0d): one %h %h %h cut %h %h %h\", p0, p1, p2,"
              " at, one0, one1, one2, cut0, cut1, cut2);",
              "                bad = bad + 1;",
              "            end",
              "        end",
              "    endtask",
              "    task automatic check_lum;",
              "        begin",
              "            #1; n = n + 1;",
              "            if (lum_one !== lum_cut) begin",
              "                if (bad < 10) $display(\"LUM MISMATCH ws %0d acc %0d: one %h cut %h\", ws, acc, lum_one, lum_cut);",
              "                bad = bad + 1;",
              "            end",
              "        end",
              "    endtask",
              "    initial begin",
              "        bad = 0; n = 0;",
              *([f"        for (i = 0; i < (1 << {pb}); i = i + 3) begin",
                 f"            p0 = {pb}'(i); p1 = {pb}'(i + 1); p2 = {pb}'(i + 2); check_out(i);",
                 "        end"] if every_product else
                [f"        for (m = 0; m * {d} < (1 << {pb}) + {d}; m = m + 1) begin  // d = 255 x 2^lum_frac: multiples, ties",
                 "            for (e = -1; e <= 1; e = e + 1) begin",
                 f"                p0 = {pb}'(m * {d} + e); p1 = {pb}'(m * {d} + {d // 2} + e); p2 = {pb}'(m * {d} + {d // 2} - 2 * e);"
                 f" check_out(m * {d} + e);",
                 "            end",
                 "        end",
                 f"        for (m = 0; m < 20000; m = m + 1) begin p0 = {pb}'($urandom); p1 = {pb}'($urandom); p2 = {pb}'($urandom);"
                 " check_out(-1); end"]),
              f"        for (s = 0; s < {1 << wsb}; s = s + 1) begin",
              f"            ws = {wsb}'(s);",
              f"            for (e = 0; e < {acc_bits - 1}; e = e + 1) begin  // powers of two, their neighbours, and negatives",
              f"                for (m = -1; m <= 1; m = m + 1) begin acc = {acc_bits}'((1 << e) + m); check_lum(); acc = -acc; check_lum(); end",
              "            end",
              f"            for (e = 1; e < {acc_bits - 2}; e = e + 1) begin  // k 2^e + 2^(e-1) + {{-1, 0, 1}}: the ties of a shift by e",
              "                for (m = -5; m <= 5; m = m + 1) begin",
              f"                    acc = {acc_bits}'(m * (1 << e) + (1 << (e - 1)) - 1); check_lum();",
              f"                    acc = {acc_bits}'(m * (1 << e) + (1 << (e - 1))); check_lum();",
              f"                    acc = {acc_bits}'(m * (1 << e) + (1 << (e - 1)) + 1); check_lum();",
              "                end",
              "            end",
              f"            acc = {{1'b1, {{{acc_bits - 1}{{1'b0}}}}}}; check_lum(); acc = {{1'b0, {{{acc_bits - 1}{{1'b1}}}}}}; check_lum();",
              f"            for (m = 0; m < 300; m = m + 1) begin acc = {acc_bits}'($urandom); check_lum(); end",
              "        end",
              "        if (bad == 0) $display(\"PASS %0d comparisons\", n);",
              "        else $display(\"FAIL %0d of %0d\", bad, n);",
              "        $finish;",
              "    end",
              "endmodule"]
    used = {f"{one.top}__out", f"{one.top}__lum"} | {f"{cut.top}__{m}" for m in cuts}
    return "\n".join(lines) + "\n" + "\n".join(t for name in used for t in [(_module(one.sv, name) if name.startswith(one.top + "__")
                                                                            else _module(cut.sv, name))[0]])


@pytest.mark.parametrize("mode", [pytest.param(m, marks=pytest.mark.slow) if m is Rounding.RND else m for m in Rounding])
def test_the_split_functions_equal_the_one_step_ones(tmp_path, mode):  # RND: every product, some 6 s (slow)
    """The colour products through the one-step /255 and the cut one (quotient, rounding decision, increment
    and saturation, three modules): every 21-bit product for RND (the preset's), the multiples, ties and
    their neighbours and 60,000 random ones for the other modes (they differ from RND only there); and
    every weight shift of the luminance shifter at its ties, powers of two and random accumulators: equal,
    for each rounding mode of both."""
    cfg = rtl_model.preset("vlsi").replace(name="m", color_round=mode, lum_round=mode)
    one, cut = hdl.generate(cfg), hdl.generate(cfg, cuts=4)
    if mode not in (Rounding.TRN, Rounding.RND):
        assert "r_frame_lum_below" in cut.sv  # the modes that look below the half take the mask as a frame register
    every = mode is Rounding.RND  # the preset's mode on every product; the others where modes differ
    src = tmp_path / "tb.sv"
    src.write_text(_equivalence_bench(one, cut, every_product=every))
    # every product on Verilator: 2.2 million comparisons take Icarus 16-18 s, a Verilator build and run 5-7 s
    out = hdl.simulate([src], "tb_cuts", tmp_path / "sim", simulator="verilator" if every else None)
    assert "PASS" in out and "MISMATCH" not in out, out[-1500:]
    n = int(re.search(r"PASS (\d+) comparisons", out).group(1))
    assert n > ((1 << 21) if every else 60000) + 64 * 500  # the products, and every shift's accumulators


def test_a_wrong_split_fails_the_equivalence_bench(tmp_path):
    """The saturation of a quotient of 255 that rounds up (255.5 -> 256 -> 255), which no golden vector
    of the preset's set happens to reach, is pinned here: without it the bench fails."""
    cfg = rtl_model.preset("vlsi")
    one, cut = hdl.generate(cfg), hdl.generate(cfg, cuts=4)
    old = "(|v[10:9] || inc[8])"
    assert old in cut.sv
    cut_bad = hdl._design.Design(cut.cfg, cut.top, cut.sv.replace(old, "(|v[10:9])"), cut.ports, cut.latency)
    src = tmp_path / "tb.sv"
    src.write_text(_equivalence_bench(one, cut_bad, every_product=False))  # the tie at q = 255 is among the points
    out = hdl.simulate([src], "tb_cuts", tmp_path / "sim")
    assert "PASS" not in out and "OUT MISMATCH" in out, out[-1500:]


def test_hdl_generate_takes_the_cuts(tmp_path, capsys):
    assert main(["hdl", "generate", "--datapath", "vlsi", "--pipeline-cuts", "3", "-o", str(tmp_path / "rtl")]) == 0
    assert (tmp_path / "rtl" / "ptm_vlsi_c3.sv").is_file() and "8 pipeline stages" in capsys.readouterr().out
    assert main(["hdl", "generate", "--datapath", "mmx", "--pipeline-cuts", "1", "-o", str(tmp_path / "x")]) != 0
    err = capsys.readouterr().err
    assert "has no cut points" in err and "Traceback" not in err


#: Widths and modes away from the preset's: a wider fraction with WRAP, no fraction with SAT_SYM, a narrow
#: accumulator that wraps and an 8.8 luminance.
DRAWN = [dict(lum_int_bits=11, lum_frac_bits=6, lum_overflow="WRAP", lum_round="RND_CONV", color_round="RND_ZERO"),
         dict(lum_frac_bits=0, lum_overflow="SAT_SYM", weight_bits=12, lum_round="RND_INF", color_round="RND_MIN_INF"),
         dict(lum_int_bits=8, lum_frac_bits=8, product_bits=18, acc_bits=24, acc_overflow="WRAP", lum_round="TRN_ZERO",
              color_round="RND")]


@pytest.mark.parametrize("fields", DRAWN, ids=["frac6-wrap", "frac0-satsym", "acc24-wrap"])
def test_the_split_functions_equal_the_one_step_ones_on_other_widths(tmp_path, fields):
    from rtl_model import Overflow

    conv = {k: (Rounding.parse(v) if k.endswith("_round") else Overflow.parse(v) if k.endswith("_overflow") else v)
            for k, v in fields.items()}
    cfg = rtl_model.preset("vlsi").replace(name="drawn", **conv)
    one, cut = hdl.generate(cfg), hdl.generate(cfg, cuts=4)
    src = tmp_path / "tb.sv"
    src.write_text(_equivalence_bench(one, cut, every_product=False))
    out = hdl.simulate([src], "tb_cuts", tmp_path / "sim")
    assert "PASS" in out and "MISMATCH" not in out, out[-1500:]


def test_a_stages_cut_the_specular_tables_read(tmp_path):
    """A stage builder registers cut points too: the specular unit's table read registered once more, its N.H
    rounding ahead of its clamp and its products ahead of their sum pass the specular sets (every wire, the
    tables reloaded per case)."""
    cfg = rtl_model.STAGES["specular"].preset("specular")
    squaring = rtl_model.STAGES["specular"].preset("specular-squaring")
    assert hdl.cut_points(cfg) == ("pow", "ndoth", "dot") and hdl.cut_points(squaring) == ("ndoth", "dot")
    for c, k in ((cfg, 3), (squaring, 2)):
        d = tmp_path / c.name / "set"
        golden.generate_stage_set("specular", c, d, seed=5, count=300)
        design = hdl.generate(c, cuts=k)
        assert design.latency == hdl.generate(c).latency + k and hdl.lint(design) == []
        out = hdl.run_plain_bench(design, d, tmp_path / c.name / "sim")
        assert f"PASS {golden.read_manifest(d)['vectors']} vectors" in out, out[-1500:]


@pytest.mark.parametrize("preset", ["normals", "normals-table", "normals-rgb"])
def test_the_normals_cuts_pass_their_sets(tmp_path, preset):
    """normals-table's root ROM read registered once more (z_read) ahead of the byte conversion, every form's
    quotient floor and rounding decision ({qf, up}) a register ahead of their sum, and the bytes' scaling ahead
    of their clamp: each set passes; a tie rounded the wrong way in the cut form, or its up bit dropped, fails."""
    cfg = rtl_model.STAGES["normals"].preset(preset)
    assert hdl.cut_points(cfg) == (("z",) if preset == "normals-table" else ()) + ("dv_y", "out")
    d = tmp_path / "set"
    golden.generate_stage_set("normals", cfg, d, seed=5, count=300)
    k = len(hdl.cut_points(cfg))
    design = hdl.generate(cfg, cuts=k)
    assert design.latency == hdl.generate(cfg).latency + k and hdl.lint(design) == []
    out = hdl.run_plain_bench(design, d, tmp_path / "sim")
    assert f"PASS {golden.read_manifest(d)['vectors']} vectors" in out, out[-1500:]
    if preset == "normals":  # RND: the set's ties catch a strict compare, and the up bit not added
        old = "dv_floor_up = {qf, |(18'((rf2 >= 54'(d)) ? 1 : 0))};"
        assert old in design.sv
        for mutant in (design.sv.replace(old, old.replace(">=", ">")),
                       design.sv.replace("(s_dv_fu_0[0]) ? 18'sd1", "(s_dv_fu_0[0]) ? 18'sd0")):
            out = hdl.run_plain_bench(design, d, tmp_path / "mutant", sv_text=mutant)
            assert "PASS" not in out and "MISMATCH" in out, out[-1500:]


@pytest.mark.parametrize("mode", list(Rounding))
def test_the_normals_divider_cut_in_every_rounding_mode(tmp_path, mode):
    cfg = rtl_model.STAGES["normals"].preset("normals").replace(name="m", div_round=mode)
    d = tmp_path / "set"
    golden.generate_stage_set("normals", cfg, d, seed=4, count=200)
    design = hdl.generate(cfg, cuts=1)
    assert hdl.lint(design) == []
    out = hdl.run_plain_bench(design, d, tmp_path / "sim")
    assert f"PASS {golden.read_manifest(d)['vectors']} vectors" in out, out[-1500:]


def test_the_gain_cuts_register_its_products_then_their_partial_products(tmp_path):
    """The gain stage's seven products of p3, p4 and q a register ahead of their sums (`terms`), then those
    products and curv's as partial products of their factors' 17-bit halves a register ahead of theirs
    (`split`): one more cycle each, lint clean, its set passes (every wire at its new latency); a sum that
    drops one of q's products fails, and so do a high partial of q, or of curv, shifted one bit short."""
    cfg = rtl_model.STAGES["gain"].preset("gain")
    assert hdl.cut_points(cfg) == ("terms", "split")
    d = tmp_path / "set"
    golden.generate_stage_set("gain", cfg, d, seed=5, count=300)
    uncut = hdl.generate(cfg).latency
    q_sum = "assign result = s_q_products_0 + s_q_products_1 + s_q_products_2;"
    q_hi = "(s_q_partials_11 <<< 34);"
    curv_hi = "assign result_0 = s_curv_partials_0_d1 + (s_curv_partials_1_d1 <<< 17);"
    for k, mutants in ((1, [(q_sum, q_sum.replace(" + s_q_products_2", ""), "stage q ")]),
                       (2, [(q_hi, q_hi.replace("34", "33"), "stage q "), (curv_hi, curv_hi.replace("17", "16"), "stage curv ")])):
        design = hdl.generate(cfg, cuts=k)
        assert design.latency == uncut + k and hdl.lint(design) == []
        out = hdl.run_plain_bench(design, d, tmp_path / f"sim{k}")
        assert f"PASS {golden.read_manifest(d)['vectors']} vectors" in out, out[-1500:]
        for n, (old, bad, says) in enumerate(mutants):
            assert design.sv.count(old) == 1, old
            out = hdl.run_plain_bench(design, d, tmp_path / f"mutant{k}_{n}", sv_text=design.sv.replace(old, bad))
            assert "PASS" not in out and says in out, out[-1500:]
