"""cocotb (2.x) test of my_colour.sv against a ptmsim golden set (its directory in GOLDEN_DIR).

The golden files are read with ptmsim's own decoder (`golden.decode_hex`, widths and signedness
from manifest.json); every vector is driven and every output compared one clock later.
"""

import json
import os
from pathlib import Path

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import FallingEdge, ReadOnly, RisingEdge

import golden


def load(directory: Path) -> dict:
    manifest = json.loads((directory / "manifest.json").read_text())
    return {name[:-4]: golden.decode_hex((directory / name).read_bytes(), meta["bits"], meta["signed"])
            for name, meta in manifest["files"].items() if name.endswith(".hex")}


@cocotb.test()
async def every_golden_vector(dut):
    files = load(Path(os.environ["GOLDEN_DIR"]))
    cocotb.start_soon(Clock(dut.clk, 10, unit="ns").start())
    mismatches = 0
    n = len(files["exp_lum16"])
    for i in range(n):
        await FallingEdge(dut.clk)
        dut.lum16.value = int(files["exp_lum16"][i]) & 0xFFFF  # drive the two's complement pattern
        dut.r.value, dut.g.value, dut.b.value = (int(files[f"in_rgb_{k}"][i]) for k in range(3))
        await RisingEdge(dut.clk)
        await ReadOnly()
        got = [dut.out_r.value.to_unsigned(), dut.out_g.value.to_unsigned(), dut.out_b.value.to_unsigned()]
        want = [int(files[f"exp_out_{k}"][i]) for k in range(3)]
        if got != want:
            mismatches += 1
            dut._log.error("vector %d: rtl %s, golden %s", i, got, want)
    assert mismatches == 0, f"{mismatches} of {n} vectors differ"
