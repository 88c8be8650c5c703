"""Verilator's lint on a generated design (synthesisable, every width explicit)."""

from __future__ import annotations

import subprocess
import tempfile
from pathlib import Path

from ._design import Design
from ._tools import require

__all__ = ["lint"]


def lint(design: Design, sv_text: str | None = None) -> list[str]:
    """``verilator --lint-only -Wall`` on the design; returns its warnings and errors (empty: clean)."""
    verilator = require("verilator")
    with tempfile.TemporaryDirectory(prefix="ptmsim_lint_") as tmp:
        src = Path(tmp) / f"{design.top}.sv"
        src.write_text(sv_text if sv_text is not None else design.sv)
        r = subprocess.run([verilator, "--lint-only", "-Wall", str(src)], capture_output=True, text=True)
    return [ln for ln in (r.stdout + r.stderr).splitlines() if ln.startswith("%")]
