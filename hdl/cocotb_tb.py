"""cocotb testbench for a generated datapath (run by `hdl.run_cocotb`; cocotb 2.x API).

Two scoreboards, each comparing every stage's observation port (``exp_*``) at its latency and, every
cycle, ``stage_valid`` and ``out_valid`` with the transactions in flight; both insert idle cycles
(X on the texel inputs) between transactions:

- ``random_transactions``: seeded random frames (scale, bias, light) and texels; the expected value
  of every stage comes from `golden.expected_stages`, the scalar oracle, one transaction at a time.
  A stage's design (normals, gain, specular, mip) replays instead a set its own generator drew
  with the seed (PTMSIM_RANDOM_SET, written by the runner: corners, seeded random inputs, a PTM).
- ``golden_files``: the vectors of a `ptmsim golden generate` set, every file.

Both sample functional coverage (`hdl._coverage`, cocotb-coverage) on every transaction they drive:
the evaluation datapaths' rounding ties and saturation thresholds, written with the counts and as
cocotb-coverage's YAML (``coverage.yml`` beside the summary).

Configured by environment variables set by the runner: PTMSIM_PORTS (the design's port map JSON),
PTMSIM_GOLDEN (a golden set's directory), PTMSIM_RANDOM (transactions) and PTMSIM_SEED,
PTMSIM_RANDOM_SET (a stage's seeded set), PTMSIM_SUMMARY (where to write the counts as JSON).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import cocotb
import numpy as np
from cocotb.clock import Clock
from cocotb.triggers import FallingEdge, ReadOnly, RisingEdge
from cocotb.types import LogicArray

import golden
from golden import config_from_manifest, decode_hex
from hdl._coverage import Coverage
from rtl_model import ConfigError
from rtl_model.stage import stage_of


def _flags(value) -> int | str:
    """A bit or a bit vector (cocotb's Logic or LogicArray) as an unsigned int; its text when X or Z."""
    bits = str(value)
    return int(bits, 2) if bits and set(bits) <= {"0", "1"} else bits


class _Scoreboard:
    """Drives transactions one per clock and compares every stage at its latency."""

    def __init__(self, dut, port_map: dict):
        self.dut = dut
        self.latency = port_map["latency"]
        self.flow_control = port_map.get("flow_control", False)
        self.ports = port_map["ports"]
        self.expected = [p for p in self.ports if p["role"] == "expected"]
        self.frame_ports = [p["name"] for p in self.ports if p["role"] in ("frame", "ptm")]
        self.input_ports = [p["name"] for p in self.ports if p["role"] == "input"]
        self.mask = {p["name"]: (1 << p["bits"]) - 1 for p in self.ports}  # drive two's complement patterns
        self.inflight: list = [None] * (self.latency + 1)  # inflight[k]: the expected dict at stage k
        self.frame: dict | None = None
        self.checks = 0
        self.valid_checks = 0
        self.cycles = 0
        self.mismatches: list[str] = []
        self.coverage: Coverage | None = None  # sampled on every transaction sent

    async def start(self):
        cocotb.start_soon(Clock(self.dut.clk, 10, unit="ns").start())
        d = self.dut
        d.rst_n.value = 0
        d.in_valid.value = 0
        d.frame_load.value = 0
        if self.flow_control:  # never stalled here: the plain bench is the one that applies backpressure
            d.out_ready.value = 1
        for name in self.frame_ports + self.input_ports:
            getattr(d, name).value = 0
        await RisingEdge(d.clk)
        await RisingEdge(d.clk)
        await FallingEdge(d.clk)
        d.rst_n.value = 1

    async def _cycle(self, transaction):
        await RisingEdge(self.dut.clk)
        await ReadOnly()
        self.inflight = [None, transaction] + self.inflight[1:-1]
        self.cycles += 1
        self._check_valid()
        for p in self.expected:
            t = self.inflight[p["latency"]]
            if t is None:
                continue
            v = getattr(self.dut, p["name"]).value
            self.checks += 1
            if not hasattr(v, "to_unsigned"):  # a one-bit port reads as a Logic, not a LogicArray
                got = _flags(v)
            else:
                got = (v.to_signed() if p["signed"] else v.to_unsigned()) if v.is_resolvable else str(v)
            if got != t["expected"][p["name"]]:
                self.mismatches.append(f"transaction {t['id']}: {p['name']} (stage {p['stage']} lane {p['lane']}): "
                                       f"rtl {got}, expected {t['expected'][p['name']]}")
        await FallingEdge(self.dut.clk)

    def _check_valid(self) -> None:
        """stage_valid bit k-1 is set exactly when a transaction is at stage k; out_valid is the last stage's."""
        want = sum(1 << (k - 1) for k in range(1, self.latency + 1) if self.inflight[k] is not None)
        want_out = int(self.inflight[self.latency] is not None)
        self.valid_checks += 1
        got, got_out = _flags(self.dut.stage_valid.value), _flags(self.dut.out_valid.value)
        if got != want or got_out != want_out:
            self.mismatches.append(f"cycle {self.cycles}: stage_valid rtl {got}, expected {want}; "
                                   f"out_valid rtl {got_out}, expected {want_out}")

    async def idle(self, cycles: int) -> None:
        """Bubbles: ``cycles`` clocks with in_valid low and X on every texel input."""
        self.dut.in_valid.value = 0
        for name in self.input_ports:
            getattr(self.dut, name).value = LogicArray("X" * self.mask[name].bit_length())
        for _ in range(cycles):
            await self._cycle(None)

    async def send(self, transaction: dict) -> None:
        """``transaction``: ``frame`` and ``inputs`` (port -> int), ``expected`` (port -> int), ``id``."""
        d = self.dut
        if transaction["frame"] != self.frame:
            d.in_valid.value = 0
            for _ in range(self.latency):  # drain: frame registers change only with no texel in flight
                await self._cycle(None)
            for name, v in transaction["frame"].items():
                getattr(d, name).value = v & self.mask[name]
            d.frame_load.value = 1
            await self._cycle(None)
            d.frame_load.value = 0
            self.frame = transaction["frame"]
        for name, v in transaction["inputs"].items():
            getattr(d, name).value = v & self.mask[name]
        d.in_valid.value = 1
        if self.coverage is not None:
            self.coverage.sample(transaction["frame"], transaction["expected"])
        await self._cycle(transaction)

    async def load_table(self, table: dict, entries) -> None:
        """Drain, then write every entry of ``table`` (the port map's) through its write port, one per clock."""
        assert len(entries) == table["depth"], f"a table file holds {len(entries)} entries, not {table['depth']}"
        d = self.dut
        d.in_valid.value = 0
        for _ in range(self.latency):
            await self._cycle(None)
        for e, v in enumerate(entries):
            getattr(d, table["we"]).value = 1
            getattr(d, table["addr"]).value = e
            getattr(d, table["data"]).value = int(v)
            await self._cycle(None)
        getattr(d, table["we"]).value = 0

    async def finish(self) -> None:
        self.dut.in_valid.value = 0
        for _ in range(self.latency):
            await self._cycle(None)


def _summary(name: str, sb: _Scoreboard, transactions: int) -> None:
    path = os.environ.get("PTMSIM_SUMMARY")
    if path:
        p = Path(path)
        data = json.loads(p.read_text()) if p.exists() else {}
        data[name] = {"transactions": transactions, "comparisons": sb.checks, "valid_checks": sb.valid_checks,
                      "cycles": sb.cycles, "mismatches": len(sb.mismatches),
                      "first": sb.mismatches[:5], "coverage": sb.coverage.result() if sb.coverage else None}
        p.write_text(json.dumps(data, indent=1))
        if sb.coverage is not None:
            sb.coverage.db.export_to_yaml(str(p.with_name("coverage.yml")))


def _coverage(pm: dict, board: str) -> Coverage | None:
    """The board's coverage on the design's config: an evaluation datapath's, or a stage's (its preset
    named first in the port map's ``datapath``); None for a config neither reads."""
    try:
        return Coverage(config_from_manifest(pm["config"]), pm, board)
    except (ConfigError, KeyError, TypeError, ValueError):
        pass
    stage = stage_of(str(pm.get("datapath", "")).split("+")[0])
    if stage is None:
        return None
    try:
        return Coverage(stage.config_from_dict(pm["config"]), pm, board)
    except (ConfigError, KeyError, TypeError, ValueError):
        return None


def _port_map() -> dict:
    return json.loads(Path(os.environ["PTMSIM_PORTS"]).read_text())


@cocotb.test()
async def random_transactions(dut):
    """Seeded random frames and texels against the scalar oracle, stage by stage."""
    n = int(os.environ.get("PTMSIM_RANDOM", "0"))
    if n <= 0:
        return
    if os.environ.get("PTMSIM_RANDOM_SET"):  # a stage: its seeded set, drawn by the stage's own generator
        await _replay(dut, Path(os.environ["PTMSIM_RANDOM_SET"]), "random_transactions")
        return
    pm = _port_map()
    cfg = config_from_manifest(pm["config"])
    rng = np.random.default_rng(int(os.environ.get("PTMSIM_SEED", "0")))
    port_names = {p["name"] for p in pm["ports"]}
    sb = _Scoreboard(dut, pm)
    sb.coverage = Coverage(cfg, pm, "random_transactions")
    await sb.start()
    sent = 0
    while sent < n:
        scale = rng.uniform(0.05, 3.9, 6)
        bias = rng.integers(0, 256, 6)
        radius = rng.uniform(0, 2.0)
        t = rng.uniform(0, 2 * np.pi)
        frame_light = (radius * np.cos(t), radius * np.sin(t))
        for _ in range(int(rng.integers(1, 40))):
            coeffs = rng.integers(0, 256, 6).tolist()
            rgb = rng.integers(0, 256, 3).tolist()
            light = (rng.uniform(-2, 2), rng.uniform(-2, 2)) if cfg.texel_light else frame_light
            try:
                exp = golden.expected_stages(cfg, coeffs, rgb, scale.tolist(), bias.tolist(), light)
            except ConfigError:
                break  # a frame this config refuses: draw another
            inputs = {f"in_coeff_{i}": coeffs[i] for i in range(6)} | {f"in_rgb_{i}": rgb[i] for i in range(3)}
            inputs |= {k: v for k, v in exp.items() if k.startswith("in_")}
            frame = {k: v for k, v in exp.items() if k in port_names and (k.startswith("frame_") or k.startswith("ptm_"))}
            expected = {k: v for k, v in exp.items() if k.startswith("exp_")}
            if rng.random() < 0.2:
                await sb.idle(int(rng.integers(1, 4)))
            await sb.send({"id": sent, "frame": frame, "inputs": inputs, "expected": expected})
            sent += 1
    await sb.finish()
    _summary("random_transactions", sb, sent)
    assert sb.checks > 0
    assert not sb.mismatches, "\n".join(sb.mismatches[:10])


@cocotb.test()
async def golden_files(dut):
    """Every vector of a golden set, every stage file."""
    directory = os.environ.get("PTMSIM_GOLDEN")
    if not directory:
        return
    await _replay(dut, Path(directory), "golden_files")


async def _replay(dut, directory: Path, board: str) -> None:
    """Every vector of the set in ``directory`` through the scoreboard, its counts under ``board``."""
    pm = _port_map()
    manifest = json.loads((directory / "manifest.json").read_text())
    files = {name[:-4]: decode_hex((directory / name).read_bytes(), meta["bits"], meta["signed"])
             for name, meta in manifest["files"].items() if name.endswith(".hex")}
    frame_ports = [p["name"] for p in pm["ports"] if p["role"] in ("frame", "ptm")]
    input_ports = [p["name"] for p in pm["ports"] if p["role"] == "input"]
    exp_ports = [p["name"] for p in pm["ports"] if p["role"] == "expected"]
    file_of = {p["name"]: p["file"] for p in pm["ports"]}  # an evaluator's set names files by port, a stage's by wire
    missing = [p for p in frame_ports + input_ports + exp_ports if file_of[p] not in files]
    assert not missing, f"ports without a golden file: {missing}"
    files = {p: files[file_of[p]] for p in frame_ports + input_ports + exp_ports}
    tables = pm.get("tables", [])  # RAMs filled per case from the set's table files
    cases = {t["name"]: decode_hex((directory / f"{t['case_file']}.hex").read_bytes(), 16, False) for t in tables}
    sb = _Scoreboard(dut, pm)
    sb.coverage = _coverage(pm, board)
    await sb.start()
    for t in tables:
        getattr(dut, t["we"]).value = 0
    n = manifest["vectors"]
    for i in range(n):
        for t in tables:
            case = int(cases[t["name"]][i])
            if i == 0 or case != int(cases[t["name"]][i - 1]):
                await sb.load_table(t, decode_hex((directory / (t["file_pattern"] % case)).read_bytes(), t["bits"], False))
        if (i * 37 + 11) % 13 < 3:  # the plain testbench's bubbles
            await sb.idle(1 + i % 2)
        await sb.send({"id": i, "frame": {p: int(files[p][i]) for p in frame_ports},
                       "inputs": {p: int(files[p][i]) for p in input_ports},
                       "expected": {p: int(files[p][i]) for p in exp_ports}})
    await sb.finish()
    _summary(board, sb, n)
    assert sb.checks > 0
    assert not sb.mismatches, "\n".join(sb.mismatches[:10])
