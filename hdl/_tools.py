"""The simulators and synthesiser the hdl room runs: found on PATH, or a clear error saying how to get them."""

from __future__ import annotations

import shutil

import ptm

__all__ = ["require", "which"]

_HOW = {
    "iverilog": "Debian's iverilog (make test installs it: apt-get install iverilog)",
    "vvp": "Debian's iverilog (make test installs it: apt-get install iverilog)",
    "verilator": "Debian's verilator (make test installs it: apt-get install verilator)",
    "yosys": "Debian's yosys (make test installs it: apt-get install yosys)",
}


def which(tool: str) -> str | None:
    return shutil.which(tool)


def require(tool: str) -> str:
    path = shutil.which(tool)
    if path is None:
        raise ptm.PtmError(f"{tool} is not installed; install {_HOW.get(tool, tool)}")
    return path
