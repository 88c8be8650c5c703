"""RTL for the palette lookup datapaths (docs/palettes.md, "The lookup RTL"): a two-phase design of
an LRGB palette in either form, chosen per PTM by the register ``ptm_colour_in_table``.

    entry unit (u_entry): the base's whole pipeline, one table entry per clock (in_entry_*); at the
        base's luminance stage an entry's luminance is written into lum_table[addr], at its last stage
        its three output bytes into out_table[addr] (the entry's address travels beside it)
    texel unit (u_texel): 1 lum_lookup = lum_table[index] and (no port) out_table[index]; then the
        base's colour stages on lum_lookup and the texel's R, G, B; out = ptm_colour_in_table ?
        out_table[index] : the colour stage's out

Per frame: load the frame registers with nothing in flight in either unit, run the K entries, let
them drain (the last write lands entry_latency cycles after the last entry), then the texels. The
units are the base's own stage builders (the texel unit replays the base's stages after the
luminance on its own inputs), so every wire keeps the base's width and rounding."""

from __future__ import annotations

from dataclasses import replace as _replace

from rtl_model import Format, lookup
from rtl_model.arch import architecture

from .._emit import Pipeline, Port, sv_type
from .._registry import builder, builds, cut_points
from ._common import stage_module_name

__all__ = ["build_lookup", "LookupPipeline"]

U8 = Format.u(8)
DEPTH = 256  # entries: the index is one byte
ENTRY_ROLES = {"input": "entry_input", "expected": "entry_expected"}


def lookup_cuts(cfg: lookup.LookupConfig) -> tuple[str, ...]:
    """The base's cut points: a cut splits the base's stage in both units (the texel unit replays the
    base's colour stages as the cut base has them)."""
    return cut_points(cfg.base)


@builds("lookup", cuts=lookup_cuts)
def build_lookup(cfg: lookup.LookupConfig, cuts: tuple[str, ...] = ()) -> "LookupPipeline":
    return LookupPipeline(cfg, cuts)


class LookupPipeline:
    """The two units and the top that joins them; what `hdl.generate` reads of a `Pipeline` (``top``,
    ``ports``, ``latency``, ``tables``, ``emit``, ``frame_reads``, ``outputs_only``), and ``entry_latency``."""

    no_flow_control = ("the palette lookup's two phases have a valid-in/valid-out handshake only; "
                       "backpressure on the entry and texel streams is not built")
    tables: tuple = ()  # its RAMs are written by its own entry unit, not through ports

    def __init__(self, cfg: lookup.LookupConfig, cuts: tuple[str, ...] = ()):
        self.cfg = cfg
        base, arch = cfg.base, architecture(cfg.base)
        self._top = stage_module_name(cfg)
        self.lum_stage = arch.lum_stage
        self.entry = builder(base)(base, cuts=cuts) if cuts else builder(base)(base)
        self.entry.top = f"{self.top}__entry"
        self.lum_cycle = self.entry.signals[self.lum_stage].cycle
        self.entry_latency = self.entry.latency
        self.texel = self._texel_unit()
        self.latency = self.texel.latency
        self.observe = True

    @property
    def top(self) -> str:
        return self._top

    @top.setter
    def top(self, name: str) -> None:
        """A renamed top (`hdl.generate`'s ``_c<k>``) renames its units with it."""
        self._top = name
        self.entry.top, self.texel.top = f"{name}__entry", f"{name}__texel"
        self.texel.doc = _texel_doc(name)

    # -- the texel unit ---------------------------------------------------------------
    def _texel_unit(self) -> Pipeline:
        e = self.entry
        lum = e.signals[self.lum_stage]
        lum_fmt = Format(lum.bits, 0, lum.signed)
        t = Pipeline(f"{self.top}__texel", _texel_doc(self.top))
        t.functions = dict(e.functions)  # the replayed stages' narrowing functions
        t.frame("colour_in_table", 1, False, port="ptm_colour_in_table", role="ptm",
                text="1: the colour in the table (PTM_C_LUT), 0: per texel (PTM_LUT)")
        t.input("index", U8, 1, port="in_index")
        t.input("rgb", U8, 3, port="in_rgb")
        lum_t = t.table("lum_table", lum.bits, DEPTH, "", "", text=f"K entries' {self.lum_stage}")
        out_t = t.table("out_table", 24, DEPTH, "", "", text="K entries' out: {B, G, R}")
        t.lookup("lum_lookup", lum_fmt, lum_t, lambda r: r("index"))
        t.lookup("entry_read", Format.u(24), out_t, lambda r: r("index"), parallel=True, observe=False)
        # the word again a cycle later (no port): a block RAM's read then meets a register, not the colour
        # stage's multiplier (ECP5: the read's clock-to-out and the multiply in one cycle held mmx-lut to 73 MHz)
        t.stage("lum_read", lum_fmt, 1, lambda r: r("lum_lookup"), observe=False)
        t.alias(self.lum_stage, "lum_read")
        names = [s[0] for s in e.recorded]
        after = e.recorded[names.index(self.lum_stage) + 1:]
        assert after and not after[0][4]["parallel"], "the colour stage starts a register after the luminance"
        for name, fmt, lanes, body, options in after:
            if name == "out":
                body = _choose_form(body)
            t.stage(name, fmt, lanes, body, **options)
        assert t.stage_order[-1] == "out"
        return t

    def outputs_only(self) -> None:
        """The result ports only at the top; the entry unit keeps the two wires that fill the tables."""
        self.observe = False
        self.texel.outputs_only()
        keep = {self.lum_stage, "out"}
        self.entry.ports = [p for p in self.entry.ports if p.role != "expected" or p.stage in keep]

    # -- the top ------------------------------------------------------------------------
    @property
    def ports(self) -> list[Port]:
        """The top's ports: the frame and per-PTM registers (each once), the entry stream
        (``in_entry_*``, roles entry_input; ``exp_entry_*``, entry_expected, named as the set's
        ``entry_*`` files: the base's ``out`` is ``entry_out``), then the texel stream (files
        ``texel_*``, ``texel_in_rgb_*``)."""
        out, seen = [], set()
        for p in self.entry.ports + self.texel.ports:
            if p.role in ("frame", "ptm") and p.name not in seen:
                seen.add(p.name)
                out.append(p if p.name != "ptm_colour_in_table" else _replace(p, file=""))
        out.append(Port("in_entry_addr", "input", 8, False, "entry_input", "addr", 0, 0, str(U8), ""))
        for p in self.entry.ports:
            if p.role == "input":
                stem = "table" if p.stage == "coeff" else "table_colour"
                out.append(_replace(p, name="in_entry_" + p.name[3:], role="entry_input", file=f"{stem}_{p.lane}"))
        for p in self.entry.ports:
            if p.role == "expected" and self.observe:
                wire = "entry_out" if p.stage == "out" else p.stage
                out.append(_replace(p, name="exp_entry_" + p.name[4:], role="entry_expected",
                                    file="entry_" + (f"{wire}_{p.lane}" if _lanes(self.entry, p.stage) > 1 else wire)))
        for p in self.texel.ports:
            if p.role == "input":
                file = "texel_index" if p.stage == "index" else f"texel_in_rgb_{p.lane}"
                out.append(_replace(p, file=file))
        for p in self.texel.ports:
            if p.role == "expected":
                out.append(_replace(p, file="texel_" + (f"{p.stage}_{p.lane}" if _lanes(self.texel, p.stage) > 1
                                                        else p.stage)))
        return out

    def frame_reads(self) -> list:
        """Each unit's multicycle paths, by the instance's hierarchical names."""
        return [(f"{unit}.{stage}", cycle, tuple(f"{unit}/{r}" for r in regs), tuple(f"{unit}/{d}" for d in dst))
                for unit, pipe in (("u_entry", self.entry), ("u_texel", self.texel))
                for stage, cycle, regs, dst in pipe.frame_reads()]

    def emit(self) -> str:
        ports = self.ports
        le, lt, lc = self.entry_latency, self.latency, self.lum_cycle
        lum = self.entry.signals[self.lum_stage]
        head = [f"// {self.top}: generated by ptmsim (hdl/) from its config's wire table; do not edit.",
                f"// The palette lookup of {self.cfg.base.name} (config hash {self.cfg.config_hash()}): see "
                "docs/palettes.md (\"The lookup RTL\") and docs/hdl.md.",
                "//",
                "// Two phases per frame. Entries: in_entry_valid with in_entry_addr (0..K-1) and the entry's a0..a5",
                f"// (and, C_LUT, its R, G, B) run the base's {le}-stage pipeline; an entry's {self.lum_stage} is written into",
                f"// lum_table[addr] {lc} cycles after it entered, its out bytes into out_table[addr] {le} cycles after.",
                f"// Texels: in_valid with in_index (and, LUT, in_rgb_*): {lt} stages; out = ptm_colour_in_table ?",
                "// out_table[index] : the base's colour stage on lum_table[index]. Load the frame (frame_load) with",
                "// nothing in flight in either unit; send texels only once no entry is in flight, entries only",
                "// once no texel is (the checks below stop a simulation that breaks this).",
                "`timescale 1ns / 1ps", "`default_nettype none", "", f"module {self.top} ("]
        decl = ["    input  logic clk", "    input  logic rst_n", "    input  logic frame_load",
                "    input  logic in_entry_valid", "    input  logic in_valid"]
        decl += [f"    {p.direction:<6} {sv_type(p.bits, p.signed)} {p.name}" for p in ports]
        decl += ["    output logic entry_out_valid", f"    output logic [{le - 1}:0] entry_stage_valid",
                 "    output logic out_valid", f"    output logic [{lt - 1}:0] stage_valid"]
        body = [",\n".join(decl), ");"]
        # the entry's address beside it, one register per entry stage
        body += [f"    logic [7:0] entry_addr_d{k};" for k in range(1, le + 1)]
        body += ["    always_ff @(posedge clk) begin", "        entry_addr_d1 <= in_entry_addr;",
                 *(f"        entry_addr_d{k} <= entry_addr_d{k - 1};" for k in range(2, le + 1)), "    end"]
        # the entry unit's results that fill the tables; its other observation ports go to the top's
        top_names = {p.name for p in ports}
        lum_port = f"exp_{self.lum_stage}"
        body += [f"    {sv_type(lum.bits, lum.signed)} entry_lum;", "    logic [7:0] entry_out_0, entry_out_1, entry_out_2;"]
        conn = [".clk(clk)", ".rst_n(rst_n)", ".in_valid(in_entry_valid)", ".frame_load(frame_load)",
                ".out_valid(entry_out_valid)", ".stage_valid(entry_stage_valid)"]
        for p in self.entry.ports:
            if p.role in ("frame", "ptm"):
                conn.append(f".{p.name}({p.name})")
            elif p.role == "input":
                conn.append(f".{p.name}(in_entry_{p.name[3:]})")
            elif p.name == lum_port:
                conn.append(f".{p.name}(entry_lum)")
            elif p.stage == "out":
                conn.append(f".{p.name}(entry_out_{p.lane})")
            else:
                conn.append(f".{p.name}(exp_entry_{p.name[4:]})")
        body.append(f"    {self.entry.top} u_entry ({', '.join(conn)});")
        for name, src in ((f"exp_entry_{self.lum_stage}", "entry_lum"),
                          *((f"exp_entry_out_{c}", f"entry_out_{c}") for c in range(3))):
            if name in top_names:
                body.append(f"    assign {name} = {src};")
        conn = [".clk(clk)", ".rst_n(rst_n)", ".in_valid(in_valid)", ".frame_load(frame_load)",
                ".out_valid(out_valid)", ".stage_valid(stage_valid)",
                f".table_lum_table_we(entry_stage_valid[{lc - 1}])", f".table_lum_table_addr(entry_addr_d{lc})",
                f".table_lum_table_data({_as_bits('entry_lum', lum.signed)})",
                ".table_out_table_we(entry_out_valid)", f".table_out_table_addr(entry_addr_d{le})",
                ".table_out_table_data({entry_out_2, entry_out_1, entry_out_0})"]
        conn += [f".{p.name}({p.name})" for p in self.texel.ports if p.role != "table"]
        body.append(f"    {self.texel.top} u_texel ({', '.join(conn)});")
        entry_busy = "in_entry_valid || entry_stage_valid != '0"
        texel_busy = "in_valid || stage_valid != '0"
        body += ["", "    // The phases' protocol: no entry (entering or in flight) beside a texel (entering or in flight):",
                 "    // a texel would read a table word still on its way. Simulation only; the same rule as the SVA.",
                 "`ifndef SYNTHESIS", "    always_ff @(posedge clk) begin",
                 f"        if (rst_n && ({entry_busy}) && ({texel_busy}))",
                 f"            $error(\"{self.top}: an entry and a texel in flight together (entry_stage_valid %b, in_entry_valid"
                 " %b, stage_valid %b, in_valid %b)\", entry_stage_valid, in_entry_valid, stage_valid, in_valid);",
                 "    end", "`endif",
                 "`ifdef PTMSIM_SVA",
                 f"    a_entry_texel_apart: assert property (@(posedge clk) disable iff (!rst_n) !(({entry_busy}) && "
                 f"({texel_busy})))",
                 f"        else $error(\"{self.top}: an entry and a texel in flight together\");",
                 "`endif", "endmodule", ""]
        # the units follow the top in its file (each one's stage modules after it, as in any design)
        off = "/* verilator lint_off DECLFILENAME */\n"
        return "\n".join(head + body) + off + self.entry.emit() + off + self.texel.emit()


def _texel_doc(top: str) -> str:
    return f"The texel unit of {top}: one table read, then the base's colour stages."


def _choose_form(body):
    """The base's ``out`` stage with the C_LUT form beside it: the entry's bytes read from out_table."""
    def out(r):
        exprs = body(r)
        exprs = [exprs] if isinstance(exprs, str) else exprs
        sel, read = r("colour_in_table"), r("entry_read")
        return [f"{sel} ? {read}[{8 * c + 7}:{8 * c}] : {e}" for c, e in enumerate(exprs)]
    return out


def _as_bits(x: str, signed: bool) -> str:
    return f"$unsigned({x})" if signed else x


def _lanes(pipe: Pipeline, stage: str) -> int:
    return pipe.signals[stage].lanes
