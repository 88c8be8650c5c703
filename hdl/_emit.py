"""Writing a datapath's SystemVerilog: a pipeline builder and the narrowing functions.

`Pipeline` takes a datapath as inputs, frame registers and stages. Stage k is
registered k cycles after its texel entered (one stage per register
boundary); its logic reads the previous cycle's values, and a reference to
an input or to an earlier stage is aligned automatically, through delay
registers the builder adds, so every value a stage combines belongs to the
same texel. Frame registers are loaded by ``frame_load`` and are not delayed:
they may change only while no texel is in flight.

Every width in the emitted text comes from a `rtl_model.Format` (the wire
table); the narrowing functions (`requantise`, `requantise_dynamic`) are the
SystemVerilog form of docs/datapath.md's requantise: round on the exact value,
then wrap or saturate.
"""

from __future__ import annotations

import dataclasses

from rtl_model import Format, Overflow, Rounding

__all__ = ["Port", "Pipeline", "Table", "round_up", "as_signed", "lit", "sv_type", "requantise", "requantise_dynamic",
           "requantise_dynamic_split", "shift_amount", "below_mask", "clamp_fn"]


def sv_type(bits: int, signed: bool) -> str:
    return f"logic {'signed ' if signed else ''}[{bits - 1}:0]"


def as_signed(x: str, signed: bool) -> str:
    """``x`` read as a signed value: itself, or zero-extended by one bit."""
    return x if signed else f"$signed({{1'b0, {x}}})"


def lit(value: int, bits: int) -> str:
    """A signed literal of ``bits`` bits (SystemVerilog has no negative literal, only negation)."""
    return f"-{bits}'sd{-value}" if value < 0 else f"{bits}'sd{value}"


@dataclasses.dataclass(frozen=True)
class Port:
    """A port: ``role`` is input (texel inputs), frame (registers), expected (a stage's observation
    port) or control; ``stage``/``lane`` as the golden files name them; ``latency`` the cycle after the
    texel's input at which an expected port holds its value (0 for inputs)."""

    name: str
    direction: str
    bits: int
    signed: bool
    role: str
    stage: str = ""
    lane: int = 0
    latency: int = 0
    format: str = ""
    file: str = ""  # the golden file (without .hex) its values are read from or compared with


@dataclasses.dataclass
class _Signal:
    name: str  # base name in the SV text
    bits: int
    signed: bool
    lanes: int
    cycle: int  # 0: an input port; k: stage k's register; -1: a frame register (never delayed)
    delays: dict = dataclasses.field(default_factory=dict)  # lane -> how many delayed copies the pipeline needs


class Pipeline:
    """One top module: texel inputs, frame registers, stages, in order."""

    def __init__(self, top: str, doc: str, wire_files: bool = False):
        self.top = top
        self.doc = doc
        # the golden files a port reads: named as the port (an evaluator's set: in_*, frame_*, exp_*), or,
        # for a stage's set, as its wire (``<wire>[_<lane>].hex``: the stage sets name files by wire)
        self.wire_files = wire_files
        self.cycles = 0  # register boundaries so far: a parallel stage shares the last one
        self.signals: dict[str, _Signal] = {}
        self.stage_order: list[str] = []
        self.stage_logic: dict[str, tuple[dict, list[str]]] = {}  # stage -> (signals read, lane expressions)
        self.stage_conn: dict[str, dict[str, str]] = {}  # stage -> {its port: what the top connects} (bit-selects)
        self._reads: dict = {}
        self._conn: dict = {}
        self.functions: dict[str, str] = {}
        self.ports: list[Port] = []
        self._building: int | None = None
        self.flow_control = False  # ready/valid with backpressure and a held frame load (docs/hdl.md)
        self.tables: list[Table] = []  # RAMs written per frame through their ports, read by lookup stages
        self.lookups: dict[str, str] = {}  # stage -> the table it reads (its logic is the read, in the top)
        self.aliases: dict[str, str] = {}  # a name a stage body reads -> the signal it reads (`alias`)
        self.derived: dict[str, list[str]] = {}  # frame registers computed from the frame ports (`derived_frame`)
        # every stage as declared, (name, format, lanes, body, options): another pipeline can replay a
        # run of them on its own inputs (the palette lookup's colour stage after its table read)
        self.recorded: list[tuple] = []

    # -- declarations -------------------------------------------------------------
    def input(self, name: str, fmt: Format, lanes: int = 1, port: str | None = None, stage: str = "") -> None:
        """A per-texel input (in_coeff, in_rgb, in_light): ports ``port_<lane>`` (or ``port``)."""
        port = port or name
        self.signals[name] = _Signal(port, fmt.bits, fmt.signed, lanes, 0)
        for lane in range(lanes):
            pname = _lane_name(port, lane, lanes)
            self.ports.append(Port(pname, "input", fmt.bits, fmt.signed, "input", stage or name, lane, 0, str(fmt),
                                   self._file(stage or name, lane, lanes, pname)))

    def frame(self, name: str, bits: int, signed: bool, lanes: int = 1, port: str | None = None,
              text: str = "", role: str = "frame", file: str | None = None) -> None:
        """A frame (or per-PTM) register, loaded from its port when frame_load is high (``file``: its
        golden files' stem where the set does not name them by the wire)."""
        port = port or f"frame_{name}"
        self.signals[name] = _Signal(f"r_{port}", bits, signed, lanes, -1)
        for lane in range(lanes):
            pname = _lane_name(port, lane, lanes)
            self.ports.append(Port(pname, "input", bits, signed, role, name, lane, 0, text,
                                   self._file(file or name, lane, lanes, pname)))

    def derived_frame(self, name: str, bits: int, signed: bool, exprs) -> None:
        """A frame register with no port of its own: loaded with frame_load, as the others are, from
        ``exprs(port)`` (one SV expression per lane over the frame ports, ``port(register, lane)`` naming
        the port a register loads from), so that a stage reads a per-frame value (a shift amount, a
        mask) from a register instead of computing it from one every cycle."""
        def port(register: str, lane: int | None = None) -> str:
            sig = self.signals[register]
            assert sig.cycle < 0 and register not in self.derived, register
            return _lane_name(sig.name, lane or 0, sig.lanes)[2:]

        values = exprs(port)
        values = [values] if isinstance(values, str) else values
        # named as the frame registers are (r_frame_*): the timing report and the SDC know them by it
        self.signals[name] = _Signal(f"r_frame_{name}", bits, signed, len(values), -1)
        self.derived[name] = values

    def table(self, name: str, bits: int, depth: int, file_pattern: str, case_file: str, text: str = "") -> "Table":
        """A RAM of ``depth`` entries of ``bits`` bits written through ``table_<name>_we``, ``_addr`` and
        ``_data`` (one entry per clock, only while no texel is in flight, as a frame register), read by a
        `lookup` stage. A golden set holds a table per case (``file_pattern`` % case: a $readmemh file of
        ``depth`` entries) and each vector's case number (``<case_file>.hex``): the testbenches reload
        the table where the case changes."""
        t = Table(name, bits, depth, max(1, (depth - 1).bit_length()), file_pattern, case_file)
        self.tables.append(t)
        for port, b in ((t.we, 1), (t.addr, t.addr_bits), (t.data, bits)):
            self.ports.append(Port(port, "input", b, False, "table", name, 0, 0, text, ""))
        return t

    def lookup(self, name: str, fmt: Format, table: "Table", index, parallel: bool = False,
               observe: bool = True) -> None:
        """Stage ``name``: the entry of ``table`` at ``index(ref)`` (an expression of ``table.addr_bits``
        bits), registered as any stage; the read is in the top, where the RAM is (no module of its own)."""
        self.stage(name, fmt, 1, index, parallel=parallel, observe=observe)
        self.lookups[name] = table.name

    def alias(self, name: str, signal: str) -> None:
        """Stage bodies that read ``name`` read ``signal`` instead (a replayed stage written for another
        pipeline: the base's colour stage reading the looked-up luminance by the base's name for it)."""
        self.aliases[name] = signal

    def outputs_only(self) -> None:
        """Keep the last stage's observation ports only (the result), for integration."""
        last = self.stage_order[-1]
        self.ports = [p for p in self.ports if p.role != "expected" or p.stage == last]

    def _file(self, wire: str, lane: int, lanes: int, port: str) -> str:
        return _lane_name(wire, lane, lanes) if self.wire_files else port

    def stage(self, name: str, fmt: Format | tuple[int, bool], lanes: int, body, text: str = "",
              parallel: bool = False, observe: bool = True, file: str | None = None) -> None:
        """Stage ``name``: ``body(ref)`` returns one SV expression per lane, where ``ref(signal, lane)``
        names a signal's value for this texel. Its logic becomes the module ``<top>__<name>`` (so
        synthesis reports its area), its register lives in the top, and its observation ports are
        ``exp_<name>[_<lane>]``. ``parallel``: registered at the same boundary as the stage before it
        (it reads what that stage reads, not that stage). ``observe=False``: a register of the
        pipeline that is no wire of the table (a step of a chain), so it has no port and no golden file.
        ``file``: its golden files' stem where the set does not name them by the stage."""
        self.recorded.append((name, fmt, lanes, body, {"text": text, "parallel": parallel, "observe": observe,
                                                      "file": file}))
        bits, signed = (fmt.bits, fmt.signed) if isinstance(fmt, Format) else fmt
        if not parallel or not self.stage_order:
            self.cycles += 1
        cycle = self.cycles
        self._building = cycle
        self._reads, self._conn = {}, {}
        exprs = body(self.ref)
        self._building = None
        if isinstance(exprs, str):
            exprs = [exprs]
        if len(exprs) != lanes:
            raise ValueError(f"stage {name}: {len(exprs)} expressions for {lanes} lanes")
        sig = _Signal(f"s_{name}", bits, signed, lanes, cycle)
        self.signals[name] = sig
        self.stage_order.append(name)
        self.stage_logic[name] = (dict(self._reads), exprs)
        self.stage_conn[name] = dict(self._conn)
        for lane in range(lanes if observe else 0):
            pname = _lane_name(f"exp_{name}", lane, lanes)
            self.ports.append(Port(pname, "output", bits, signed, "expected", name, lane, cycle,
                                   text or (str(fmt) if isinstance(fmt, Format) else ""),
                                   self._file(file or name, lane, lanes, pname)))

    def function(self, name: str, text: str) -> str:
        self.functions.setdefault(name, text)
        return name

    def ref(self, name: str, lane: int | None = None, bit: int | None = None) -> str:
        """The SV name of ``name`` (lane ``lane``) aligned to the stage being built; with ``bit``, one bit of
        a frame register (the stage's module takes that bit alone, not the register)."""
        sig = self.signals[self.aliases.get(name, name)]
        if lane is None and sig.lanes > 1:
            raise ValueError(f"{name} has {sig.lanes} lanes: name one")
        base = _lane_name(sig.name, lane or 0, sig.lanes)
        if bit is not None:
            if sig.cycle >= 0 or not 0 <= bit < sig.bits:
                raise ValueError(f"bit {bit} of {name}: only a frame register's bits 0..{sig.bits - 1} are taken one by one")
            port = f"{base}_b{bit}"
            self._reads[port] = (1, False)
            self._conn[port] = f"{base}[{bit}]"
            return port
        if sig.cycle < 0:
            aligned = base
        else:
            delay = self._building - 1 - sig.cycle
            if delay < 0:
                raise ValueError(f"stage {self.stage_order[-1] if self.stage_order else '?'} reads {name}, "
                                 "which is not computed yet")
            sig.delays[lane or 0] = max(sig.delays.get(lane or 0, 0), delay)
            aligned = base if delay == 0 else f"{base}_d{delay}"
        self._reads[aligned] = (sig.bits, sig.signed)
        return aligned

    # -- output -------------------------------------------------------------------
    @property
    def latency(self) -> int:
        return self.cycles

    def _assertions(self, frame) -> list[str]:
        """The SVA block: without flow control, a frame load (or table write) only with nothing in flight
        and no texel entering; with it, what the handshake promises: no texel enters while a load or a
        write is requested, a frame register changes only on an edge with frame_load and frame_ready,
        and a result not taken stays valid and unchanged."""
        fc = getattr(self, "flow_control", False)
        regs = [_lane_name(s.name, lane, s.lanes) for s in frame for lane in range(s.lanes)]
        outs = [p.name for p in self.ports if p.role == "expected" and p.stage == self.stage_order[-1]]
        clk = "@(posedge clk) disable iff (!rst_n)"
        out = ["", _assertions_doc(), "`ifdef PTMSIM_SVA"]
        if not fc:
            for req in ["frame_load"] + [t.we for t in self.tables]:
                out.append(f"    a_{req}_idle: assert property ({clk} {req} |-> !in_valid && valid_q == '0)")
                out.append(f"        else $error(\"{self.top}: {req} while texels are in flight\");")
        else:
            for req in ["frame_load"] + [t.we for t in self.tables]:
                out.append(f"    a_{req}_blocks_texels: assert property ({clk} {req} |-> !in_ready)")
                out.append(f"        else $error(\"{self.top}: a texel could enter during {req}\");")
            if regs:
                out.append(f"    a_frame_stable: assert property ({clk} !(frame_load && frame_ready) |=> "
                           f"$stable({{{', '.join(regs)}}}))")
                out.append(f"        else $error(\"{self.top}: a frame register changed without a load\");")
            out.append(f"    a_result_held: assert property ({clk} out_valid && !out_ready |=> out_valid && "
                       f"$stable({{{', '.join(outs)}}}))")
            out.append(f"        else $error(\"{self.top}: a result not taken changed or left\");")
        return out + ["`endif"]

    def _frame_registers(self) -> list[_Signal]:
        """The frame registers some stage reads: a register whose port only feeds a derived register
        (`derived_frame`: vlsi's weight_shift under the lum cut) is no register of its own."""
        read = {x.split("[")[0] for name in self.stage_order for r in self.stage_logic[name][0]
                for x in (r, self.stage_conn[name].get(r, r))}
        return [s for s in self.signals.values() if s.cycle < 0
                and any(_lane_name(s.name, lane, s.lanes) in read for lane in range(s.lanes))]

    def frame_reads(self) -> list[tuple[str, int, tuple[str, ...], tuple[str, ...]]]:
        """(stage, its cycle, the frame registers and tables its logic reads, the stage's registers) for
        every stage that reads one: under the frame protocol such a path has as many cycles as the stage's
        number (docs/hdl.md)."""
        registers = {_lane_name(s.name, lane, s.lanes) for s in self.signals.values() if s.cycle < 0
                     for lane in range(s.lanes)}
        out = []
        for name in self.stage_order:
            reads, _ = self.stage_logic[name]
            # what the top connects to each of the stage's inputs, a bit-select read as its register
            frame = sorted({self.stage_conn[name].get(r, r).split("[")[0] for r in reads} & registers)
            if name in self.lookups:
                frame.append(f"t_{self.lookups[name]}")
            if frame:
                sig = self.signals[name]
                out.append((name, sig.cycle, tuple(frame), tuple(_lane_name(sig.name, lane, sig.lanes)
                                                                for lane in range(sig.lanes))))
        return out

    def _stage_module(self, name: str) -> list[str]:
        reads, exprs = self.stage_logic[name]
        sig = self.signals[name]
        ports = [f"    input  {sv_type(b, sg)} {r}" for r, (b, sg) in reads.items()]
        ports += [f"    output {sv_type(sig.bits, sig.signed)} {_lane_name('result', lane, sig.lanes)}"
                  for lane in range(sig.lanes)]
        text = " ".join(exprs)
        used = [f for fname, f in self.functions.items() if fname + "(" in text]
        lines = [f"// Stage {name} of {self.top}: combinational; the top registers its output.",
                 f"module {self.top}__{name} (", ",\n".join(ports), ");", *used]
        lines += [f"    assign {_lane_name('result', lane, sig.lanes)} = {e};" for lane, e in enumerate(exprs)]
        lines += ["endmodule", ""]
        return lines

    def emit(self) -> str:
        n = self.latency
        fc = self.flow_control
        lines = [f"// {self.top}: generated by ptmsim (hdl/) from its config's wire table; do not edit.",
                 *(f"// {ln}" if ln else "//" for ln in self.doc.splitlines()),
                 "//",
                 f"// Pipeline: {n} stages, one register each; stage k's exp_* ports hold texel t's value k cycles",
                 "// after t was presented with in_valid. out_valid is in_valid delayed by the latency; stage_valid[k-1]",
                 "// says stage k holds a texel. Frame registers load from the frame_* (ptm_*) ports while frame_load",
                 "// is high; change them only while no texel is in flight. Each stage's logic is a module of its",
                 f"// own ({self.top}__<stage>), so synthesis reports the area of each.",
                 *(["// Flow control: every register advances only when out_valid is low or out_ready high; a",
                    "// texel enters when in_valid and in_ready; frame_load is a request held until frame_ready",
                    "// (nothing in flight), and while it is high no texel enters, so the pipeline drains."]
                   if fc else []),
                 "`timescale 1ns / 1ps", "`default_nettype none", "", f"module {self.top} ("]
        decl = ["    input  logic clk", "    input  logic rst_n", "    input  logic in_valid",
                "    input  logic frame_load"] + (["    input  logic out_ready"] if fc else [])
        for p in self.ports:
            decl.append(f"    {p.direction:<6} {sv_type(p.bits, p.signed)} {p.name}")
        decl += ["    output logic out_valid", f"    output logic [{n - 1}:0] stage_valid"]
        decl += ["    output logic in_ready", "    output logic frame_ready"] if fc else []
        lines.append(",\n".join(decl))
        lines.append(");")
        body = []
        if fc:  # the handshake first: the registers below read it
            body += [f"    logic [{n - 1}:0] valid_q;", "    logic advance;",
                     f"    assign advance = !valid_q[{n - 1}] || out_ready;  // the last stage's texel leaves, or none",
                     "    assign in_ready = advance && !frame_load"
                     + "".join(f" && !{t.we}" for t in self.tables) + ";  // a load or a table write drains the pipeline",
                     "    assign frame_ready = (valid_q == '0);", ""]
        # frame registers
        frame = self._frame_registers()
        for s in frame:
            for lane in range(s.lanes):
                body.append(f"    {sv_type(s.bits, s.signed)} {_lane_name(s.name, lane, s.lanes)};")
        if frame:
            body.append("    always_ff @(posedge clk) begin")
            body.append("        if (frame_load && frame_ready) begin" if fc else "        if (frame_load) begin")
            derived = {self.signals[n].name: v for n, v in self.derived.items()}
            for s in frame:
                for lane in range(s.lanes):
                    reg = _lane_name(s.name, lane, s.lanes)
                    body.append(f"            {reg} <= {derived[s.name][lane] if s.name in derived else reg[2:]};")
            body += ["        end", "    end", ""]
        # stage logic (a module each), stage registers, and delay chains for every signal read later:
        # every net declared before any instance reads it (strict tools refuse a use before the declaration)
        for t in self.tables:  # written while nothing is in flight; read by its lookup stage
            # with flow control a write is taken only with nothing in flight (frame_ready), as a frame load
            # is: hold it until then; while it is high no texel enters
            body += [f"    logic [{t.bits - 1}:0] {t.mem} [0:{t.depth - 1}];",
                     "    always_ff @(posedge clk) begin",
                     f"        if ({t.we}{' && frame_ready' if fc else ''}) {t.mem}[{t.addr}] <= {t.data};",
                     "    end", ""]
        reg_lines, instances = [], []
        for name in self.stage_order:
            s = self.signals[name]
            reads, exprs = self.stage_logic[name]
            if name in self.lookups:
                t = next(t for t in self.tables if t.name == self.lookups[name])
                body.append(f"    {sv_type(s.bits, s.signed)} {s.name};")
                body.append(f"    {sv_type(s.bits, s.signed)} c_{name};")
                read = f"{t.mem}[{exprs[0]}]"  # a RAM word is unsigned: a signed stage says so ($signed)
                instances.append(f"    assign c_{name} = {f'$signed({read})' if s.signed else read};  // the table's read")
                reg_lines.append(f"        {s.name} <= c_{name};")
                continue
            conn = [f".{r}({self.stage_conn[name].get(r, r)})" for r in reads]
            for lane in range(s.lanes):
                body.append(f"    {sv_type(s.bits, s.signed)} {_lane_name(s.name, lane, s.lanes)};")
                body.append(f"    {sv_type(s.bits, s.signed)} {_lane_name('c_' + name, lane, s.lanes)};")
                conn.append(f".{_lane_name('result', lane, s.lanes)}({_lane_name('c_' + name, lane, s.lanes)})")
                reg_lines.append(f"        {_lane_name(s.name, lane, s.lanes)} <= {_lane_name('c_' + name, lane, s.lanes)};")
            instances.append(f"    {self.top}__{name} u_{name} ({', '.join(conn)});")
        delay_lines = []
        for s in self.signals.values():
            if s.cycle < 0 or not any(s.delays.values()):
                continue
            for lane in range(s.lanes):
                base = _lane_name(s.name, lane, s.lanes)
                for d in range(1, s.delays.get(lane, 0) + 1):
                    body.append(f"    {sv_type(s.bits, s.signed)} {base}_d{d};")
                    prev = base if d == 1 else f"{base}_d{d - 1}"
                    delay_lines.append(f"        {base}_d{d} <= {prev};")
        body += instances
        if fc:
            entering = "in_valid && in_ready"
            body += ["", "    always_ff @(posedge clk) begin", "        if (advance) begin",
                     *("    " + ln for ln in reg_lines + delay_lines), "        end", "    end", "",
                     "    always_ff @(posedge clk) begin",
                     "        if (!rst_n) valid_q <= '0;",
                     f"        else if (advance) valid_q <= {{valid_q[{n - 2}:0], {entering}}};" if n > 1 else
                     f"        else if (advance) valid_q <= {entering};",
                     "    end",
                     "    assign stage_valid = valid_q;",
                     f"    assign out_valid = valid_q[{n - 1}];"]
        else:
            body += ["", "    always_ff @(posedge clk) begin", *reg_lines, *delay_lines, "    end", ""]
        body += [] if fc else [
                 f"    logic [{n - 1}:0] valid_q;",
                 "    always_ff @(posedge clk) begin",
                 "        if (!rst_n) valid_q <= '0;",
                 f"        else valid_q <= {{valid_q[{n - 2}:0], in_valid}};" if n > 1 else
                 "        else valid_q <= in_valid;",
                 "    end",
                 "    assign stage_valid = valid_q;",
                 f"    assign out_valid = valid_q[{n - 1}];",
                 "",
                 "    // The frame protocol (docs/hdl.md): frame registers load only with no texel in flight.",
                 "    // Simulation only: a testbench or an integration that breaks it stops with an error.",
                 "`ifndef SYNTHESIS",
                 "    always_ff @(posedge clk) begin",
                 "        if (rst_n && frame_load && (in_valid || valid_q != '0))",
                 f"            $error(\"{self.top}: frame_load while texels are in flight (stage_valid %b, in_valid %b)\","
                 " valid_q, in_valid);",
                 *(f"        if (rst_n && {t.we} && (in_valid || valid_q != '0))\n"
                   f"            $error(\"{self.top}: {t.we} while texels are in flight (stage_valid %b, in_valid %b)\","
                   " valid_q, in_valid);" for t in self.tables),
                 "    end",
                 "`endif"]
        for p in self.ports:
            if p.role == "expected":
                body.append(f"    assign {p.name} = {_lane_name('s_' + p.stage, p.lane, self.signals[p.stage].lanes)};")
        body += self._assertions(frame)
        lines += body
        lines += ["endmodule", "",
                  "// The stages' logic. Kept in the top's file, so that one file is the design.",
                  "/* verilator lint_off DECLFILENAME */"]
        for name in self.stage_order:
            if name not in self.lookups:
                lines += self._stage_module(name)
        lines.append("/* verilator lint_on DECLFILENAME */")
        lines.append("`default_nettype wire  // as the next file expects it")
        return "\n".join(lines) + "\n"


def _assertions_doc() -> str:
    return ("    // SystemVerilog assertions of the frame protocol (docs/hdl.md, \"Assertions\"): compiled only with\n"
            "    // +define+PTMSIM_SVA (Verilator --assert runs them; Icarus and Yosys never see them).")


@dataclasses.dataclass(frozen=True)
class Table:
    """A RAM of the pipeline (`Pipeline.table`): its write ports and the golden files that fill it."""

    name: str
    bits: int
    depth: int
    addr_bits: int
    file_pattern: str  # a case's table file, %-formatted with the case number ("pow_table_%03d.hex")
    case_file: str  # the per-vector file of case numbers, without .hex

    @property
    def mem(self) -> str:
        return f"t_{self.name}"

    @property
    def we(self) -> str:
        return f"table_{self.name}_we"

    @property
    def addr(self) -> str:
        return f"table_{self.name}_addr"

    @property
    def data(self) -> str:
        return f"table_{self.name}_data"


def _lane_name(base: str, lane: int, lanes: int) -> str:
    return f"{base}_{lane}" if lanes > 1 else base


# ---------------------------------------------------------------------------
# narrowing functions, specialised per (source, destination, rounding, overflow)
# ---------------------------------------------------------------------------
def round_up(mode: Rounding, x: str, q: str, r: str, half: str, width: int) -> str:
    """The round-up condition of x = q 2^s + r against half = 2^(s-1) (any two expressions compared as
    r against half: the normals divider passes 2r and D), in SystemVerilog, by `rtl_model.round_up`'s rules."""
    if mode is Rounding.TRN:
        return f"{width}'sd0"
    if mode is Rounding.TRN_ZERO:
        return f"{width}'(($signed({x}) < 0 && {r} != 0) ? 1 : 0)"
    if mode is Rounding.RND:
        return f"{width}'(({r} >= {half}) ? 1 : 0)"
    if mode is Rounding.RND_ZERO:
        return f"{width}'((({r} > {half}) || ({r} == {half} && $signed({x}) < 0)) ? 1 : 0)"
    if mode is Rounding.RND_INF:
        return f"{width}'((({r} > {half}) || ({r} == {half} && $signed({x}) >= 0)) ? 1 : 0)"
    if mode is Rounding.RND_MIN_INF:
        return f"{width}'(({r} > {half}) ? 1 : 0)"
    return f"{width}'((({r} > {half}) || ({r} == {half} && {q}[0])) ? 1 : 0)"  # RND_CONV


def _overflow(y: str, dst: Format, overflow: Overflow, width: int, fname: str) -> list[str]:
    """y (``width`` bits, signed) narrowed to ``dst`` by ``overflow``. Saturation tests bits, not
    magnitudes: a signed y fits D bits exactly when its bits D-1 .. width-1 are all equal (all 0 or all
    1), an unsigned destination when bits D .. width-1 are all 0; the sign bit then says which end. Two
    comparators (a carry chain each) became an AND and an OR of the high bits (fewer logic levels)."""
    # Results are assigned to the function's name, not returned: Yosys 0.23 reads no `return`.
    # a part-select is unsigned: a signed result says so ($signed), as strict tools ask
    d = dst.bits
    low = f"$signed({y}[{d - 1}:0])" if dst.signed else f"{y}[{d - 1}:0]"
    if overflow is Overflow.WRAP:
        return [f"        {fname} = {low};"]
    neg = f"{y}[{width - 1}]"
    hi_max, hi_min = lit(dst.max_raw, d), lit(dst.min_raw, d)
    if dst.signed:
        top = f"{y}[{width - 1}:{d - 1}]"
        lines = [f"        if (!(&{top} || !(|{top}))) {fname} = {neg} ? {hi_min} : {hi_max};",
                 f"        else {fname} = {low};"]
        if overflow is Overflow.SAT_SYM:  # -max..max: the most negative value is never produced
            lines.append(f"        if ({fname} == {hi_min}) {fname} = {lit(dst.min_raw + 1, d)};")
        return lines
    top = f"{y}[{width - 1}:{d}]"
    return [f"        if ({neg}) {fname} = {d}'d0;",
            f"        else if (|{top}) {fname} = {d}'d{dst.max_raw};",
            f"        else {fname} = {low};"]


def _round_up_bits(mode: Rounding, x: str, q: str, s: int, width: int) -> str:
    """Whether x (``width`` bits, signed) shifted right by a constant s > 0 rounds up from floor(x / 2^s)
    = q: from the remainder's bits, x[s-1] being the half (r >= half) and x[s-2:0] any bit below it
    (r > half when both); the same rules as `round_up` (a test runs every mode against the model)."""
    below = f"(|{x}[{s - 2}:0])" if s > 1 else "1'b0"
    return _round_rule(mode, f"{x}[{s - 1}]", below, f"{x}[{width - 1}]", f"{q}[0]")


def _round_rule(mode: Rounding, half: str, below: str, neg: str, q0: str) -> str:
    """The round-up condition from the remainder's top bit ``half`` (r >= 2^(s-1)), ``below`` (a bit under
    it is set), the sign ``neg`` and q's lowest bit ``q0``."""
    if mode is Rounding.TRN_ZERO:
        return f"{neg} && ({half} || {below})"
    if mode is Rounding.RND:
        return half
    if mode is Rounding.RND_ZERO:
        return f"{half} && ({below} || {neg})"
    if mode is Rounding.RND_INF:
        return f"{half} && ({below} || !{neg})"
    if mode is Rounding.RND_MIN_INF:
        return f"{half} && {below}"
    if mode is Rounding.RND_CONV:
        return f"{half} && ({below} || {q0})"
    raise ValueError(f"no bit rule for {mode!r}")


def _function(name: str, header: str, local_decl: list[str], body: list[str], wraps: bool) -> str:
    lines = [header, *local_decl, *body, "    endfunction"]
    if wraps:  # wrapping keeps the low bits of a wider value on purpose: the high ones are discarded
        lines = ["    /* verilator lint_off UNUSEDSIGNAL */", *lines, "    /* verilator lint_on UNUSEDSIGNAL */"]
    return "\n".join(lines)


def requantise(pipe: Pipeline, src: Format, dst: Format, rounding: Rounding, overflow: Overflow) -> str:
    """A function ``name(x)`` narrowing raw ``src`` values to ``dst``: the binary point moves by
    ``src.frac - dst.frac`` (rounded), then ``overflow``. Returns its name."""
    s = src.frac_bits - dst.frac_bits
    name = (f"rq_{'s' if src.signed else 'u'}{src.bits}f{src.frac_bits}_{'s' if dst.signed else 'u'}{dst.bits}"
            f"f{dst.frac_bits}_{rounding.name.lower()}_{overflow.name.lower()}").replace("-", "m")
    w = max(src.bits, dst.bits) + abs(s) + 3  # room for the sign, the rounding carry and a left shift
    header = f"    function automatic {sv_type(dst.bits, dst.signed)} {name}(input {sv_type(src.bits, src.signed)} x);"
    body = [f"        xw = {w}'({as_signed('x', src.signed)});"]
    names = ["xw", "y"]
    if s > 0 and rounding is not Rounding.TRN:
        # q = floor(x / 2^s) is wiring; the remainder r is x's low s bits (no subtractor); the rounding
        # looks at r's top bit (the half) and whether any bit below it is set: one adder in all
        names.append("q")
        body += [f"        q = xw >>> {s};",
                 f"        y = q + (({_round_up_bits(rounding, 'xw', 'q', s, w)}) ? {w}'sd1 : {w}'sd0);"]
    elif s > 0:
        body.append(f"        y = xw >>> {s};")
    elif s < 0:
        body.append(f"        y = xw <<< {-s};")
    else:
        body.append("        y = xw;")
    body += _overflow("y", dst, overflow, w, name)
    decl = [f"        logic signed [{w - 1}:0] {', '.join(names)};"]
    return pipe.function(name, _function(name, header, decl, body, overflow is Overflow.WRAP))


def requantise_dynamic(pipe: Pipeline, src: Format, dst_bits: int, dst_signed: bool, shift_bits: int,
                       rounding: Rounding, overflow: Overflow, max_left: int, name: str) -> str:
    """A function ``name(x, s)`` moving the binary point right by the signed run-time amount s (a left
    shift for s < 0, at most ``max_left``), rounded, then narrowed to ``dst_bits`` with ``overflow``.

    A right shift past B + 1 (B the source's width) is done as one of B + 1: |x| <= 2^(B-1), so
    x / 2^s lies within +-1/4 for every s >= B + 1, where no rounding mode has a tie and each gives
    the same value as at B + 1 (0, or -1 for the floor of a negative x). Without the clamp the
    rounding's half, 2^(s-1), overflowed the working width into its sign for s >= w and every such
    value rounded up (found by the drawn-config Icarus test: a 12-bit accumulator, F = 15)."""
    dst = Format(dst_bits, 0, dst_signed)
    w = max(src.bits + max_left, dst_bits) + 3
    header = (f"    function automatic {sv_type(dst_bits, dst_signed)} {name}(input {sv_type(src.bits, src.signed)} x, "
              f"input logic signed [{shift_bits - 1}:0] s);")
    names = ["xw", "y"]
    cap = src.bits + 1
    clamp = cap < 1 << (shift_bits - 1)  # else s cannot exceed it
    body = [f"        xw = {w}'({as_signed('x', src.signed)});",
            f"        sr = (s > {shift_bits}'sd{cap}) ? {shift_bits}'sd{cap} : s;" if clamp else "        sr = s;",
            "        if (s > 0) begin"]
    if rounding is Rounding.TRN:
        body.append("            y = xw >>> sr;")
    else:
        # the remainder's bits instead of the remainder: its top bit (the half) by a shift, the bits under
        # it by a mask, so the rounding is one adder after the shifter (no subtractor, no comparator)
        names.append("q")
        uses_below = rounding is not Rounding.RND  # RND looks at the half bit alone
        body += ["            q = xw >>> sr;",
                 "            hb = xw[sr - 1];",
                 *([f"            below = |($unsigned(xw) & ~({{{w}{{1'b1}}}} << (sr - 1)));"] if uses_below else []),
                 f"            y = q + (({_round_rule(rounding, 'hb', 'below', f'xw[{w - 1}]', 'q[0]')}) ? {w}'sd1 : {w}'sd0);"]
    body += ["        end else begin", "            y = xw <<< (-s);", "        end"]
    body += _overflow("y", dst, overflow, w, name)
    decl = [f"        logic signed [{w - 1}:0] {', '.join(names)};", f"        logic signed [{shift_bits - 1}:0] sr;"]
    if rounding is not Rounding.TRN:
        decl.append("        logic hb, below;" if rounding is not Rounding.RND else "        logic hb;")
    return pipe.function(name, _function(name, header, decl, body, overflow is Overflow.WRAP))


def requantise_dynamic_split(pipe: Pipeline, src: Format, dst_bits: int, dst_signed: bool, shift_bits: int,
                             rounding: Rounding, overflow: Overflow, max_left: int, name: str):
    """`requantise_dynamic` in two steps for two register stages (a pipeline cut), its per-frame parts in
    frame registers: ``<name>_shift(x, sr[, mask])`` returns {y0, up} (the shifted value, w bits, and whether
    it rounds up, from the same bits as the one-step form), where ``sr`` is the amount already clamped
    (`shift_amount`) and ``mask`` the bits below the half (`below_mask`; only the modes that look below
    it take one); ``<name>_round(v)`` is y0 + up narrowed by ``overflow``. The barrel shifter and the
    remainder's bits in one cycle, the adder and the saturation in the next, the amount's arithmetic
    once per frame. Returns (both names, the width of {y0, up}, the working width w, whether a mask is
    taken). Every value is the one-step function's (tested on every rounding mode through the vlsi cuts)."""
    dst = Format(dst_bits, 0, dst_signed)
    w = max(src.bits + max_left, dst_bits) + 3
    first, second = f"{name}_shift", f"{name}_round"
    uses_below = rounding not in (Rounding.TRN, Rounding.RND)
    header = (f"    function automatic logic [{w}:0] {first}(input {sv_type(src.bits, src.signed)} x, "
              f"input logic signed [{shift_bits - 1}:0] sr" + (f", input logic [{w - 1}:0] mask" if uses_below else "")
              + ");")
    body = [f"        xw = {w}'({as_signed('x', src.signed)});", "        up = 1'b0;", "        if (sr > 0) begin"]
    decl = [f"        logic signed [{w - 1}:0] xw, y0;", "        logic up;"]
    if rounding is Rounding.TRN:
        body.append("            y0 = xw >>> sr;")
    else:
        decl.append("        logic hb, below;" if uses_below else "        logic hb;")
        body += ["            y0 = xw >>> sr;",
                 "            hb = xw[sr - 1];",
                 *(["            below = |($unsigned(xw) & mask);"] if uses_below else []),
                 f"            up = {_round_rule(rounding, 'hb', 'below', f'xw[{w - 1}]', 'y0[0]')};"]
    body += ["        end else begin", "            y0 = xw <<< (-sr);", "        end",
             f"        {first} = {{y0, up}};"]
    pipe.function(first, _function(first, header, decl, body, False))
    header = f"    function automatic {sv_type(dst_bits, dst_signed)} {second}(input logic [{w}:0] v);"
    body = [f"        y = $signed(v[{w}:1]) + (v[0] ? {w}'sd1 : {w}'sd0);"] + _overflow("y", dst, overflow, w, second)
    pipe.function(second, _function(second, header, [f"        logic signed [{w - 1}:0] y;"], body,
                                    overflow is Overflow.WRAP))
    return first, second, w + 1, w, uses_below


def shift_amount(src_bits: int, shift_bits: int, s: str) -> str:
    """The amount s (``shift_bits``, signed) clamped as `requantise_dynamic` clamps it: a right shift past
    B + 1 is one of B + 1 (B the source's width; see there why every mode agrees)."""
    cap = src_bits + 1
    if cap >= 1 << (shift_bits - 1):
        return s
    return f"(({s}) > {shift_bits}'sd{cap}) ? {shift_bits}'sd{cap} : ({s})"


def below_mask(w: int, sr: str) -> str:
    """The bits of a w-bit value below the half of a right shift by sr > 0: ~({w{1}} << (sr - 1))."""
    return f"~({{{w}{{1'b1}}}} << (({sr}) - 1))"


def clamp_fn(pipe: Pipeline, src_bits: int, src_signed: bool, dst_bits: int, dst_signed: bool, lo: int, hi: int,
             name: str) -> str:
    """``name(x)``: x clamped to lo..hi, as ``dst_bits`` bits."""
    w = max(src_bits, dst_bits) + 2
    lines = [f"    function automatic {sv_type(dst_bits, dst_signed)} {name}(input {sv_type(src_bits, src_signed)} x);",
             f"        logic signed [{w - 1}:0] y;",
             f"        y = {w}'({as_signed('x', src_signed)});",
             f"        if (y > {lit(hi, w)}) y = {lit(hi, w)};",
             f"        else if (y < {lit(lo, w)}) y = {lit(lo, w)};",
             f"        {name} = " + (f"$signed(y[{dst_bits - 1}:0]);" if dst_signed else f"y[{dst_bits - 1}:0];"),
             "    endfunction"]
    return pipe.function(name, "\n".join(lines))
