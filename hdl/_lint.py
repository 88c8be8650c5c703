"""Two independent lints of a generated design: Verilator's and slang's.

Verilator (``--lint-only -Wall``) checks what a synthesis flow cares about: widths,
unused and undriven signals, combinational loops.  slang (pyslang, ``-Weverything``)
is a second front end with a stricter reading of the language: implicit
sign conversions, declarations used before they are declared, implicit nets.
The two disagree on what they catch (Verilator accepts an unsigned part-select
assigned to a signed wire; slang does not), so a design is clean only when both
are.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
from pathlib import Path

from ._design import Design
from ._tools import verilator_lint

__all__ = ["lint", "lint_verilator", "lint_slang"]


def lint(design: Design, sv_text: str | None = None) -> list[str]:
    """Both lints on the design; returns their warnings and errors, Verilator's first (empty: clean)."""
    text = sv_text if sv_text is not None else design.sv
    return lint_verilator(design.top, text) + lint_slang(design.top, text)


def lint_verilator(top: str, sv_text: str, others: dict[str, str] | None = None) -> list[str]:
    """``verilator --lint-only -Wall``: its ``%Warning``/``%Error`` lines. ``others``: more modules the top
    instantiates, {module: text}, each in a file of its own name (as -Wall's DECLFILENAME wants)."""
    verilator, env = verilator_lint()
    with tempfile.TemporaryDirectory(prefix="ptmsim_lint_") as tmp:
        srcs = []
        for name, text in {top: sv_text, **(others or {})}.items():
            srcs.append(Path(tmp) / f"{name}.sv")
            srcs[-1].write_text(text)
        r = subprocess.run([verilator, "--lint-only", "-Wall", "--top-module", top, *map(str, srcs)],
                           capture_output=True, text=True, env={**os.environ, **env})
    return [ln for ln in (r.stdout + r.stderr).splitlines() if ln.startswith("%")]


def lint_slang(top: str, sv_text: str) -> list[str]:
    """slang with every warning on: one line per diagnostic, ``file:line:col: severity: message [-Wflag]``."""
    import pyslang
    from pyslang import ast, syntax

    tree = syntax.SyntaxTree.fromText(sv_text, f"{top}.sv")
    compilation = ast.Compilation()
    compilation.addSyntaxTree(tree)
    engine = pyslang.DiagnosticEngine(tree.sourceManager)
    engine.setWarningOptions(["everything"])
    client = pyslang.TextDiagnosticClient()
    engine.addClient(client)
    for diagnostic in compilation.getAllDiagnostics():
        engine.issue(diagnostic)
    # The client adds the source line and a caret under each diagnostic; keep the headline.
    return [ln for ln in client.getString().splitlines()
            if ln.startswith(f"{top}.sv:") and (": warning: " in ln or ": error: " in ln)]
