"""The house's rules, checked on its code: no module imports from a room above its own (not even inside
a function), so no import circle spans two rooms; rtl_model never imports pyopencl or kernels; every
function of the command line is at most 80 lines (docs/extending.md, "Rooms")."""

from __future__ import annotations

import ast

import pytest

from tests.helpers import REPO

#: Lowest first: a room may import the rooms before it.
ROOMS = ["ptm", "rtl_model", "kernels", "engines", "golden", "hdl", "sweep", "reports", "ptmsim"]


def _imports(path):
    """(line, the room a module imports) for every import in the file, function bodies included."""
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.lineno, node.module.split(".")[0]


@pytest.mark.parametrize("room", ROOMS)
def test_no_room_imports_one_above_it(room):
    above = set(ROOMS[ROOMS.index(room) + 1:])
    bad = [f"{f.relative_to(REPO)}:{line} imports {mod}" for f in sorted((REPO / room).rglob("*.py"))
           for line, mod in _imports(f) if mod in above]
    assert not bad, bad


def test_the_model_needs_no_opencl():
    bad = [f"{f.relative_to(REPO)}:{line}" for f in sorted((REPO / "rtl_model").rglob("*.py"))
           for line, mod in _imports(f) if mod in ("pyopencl", "kernels")]
    assert not bad, bad


def test_no_command_line_function_is_long():
    long = []
    for f in sorted((REPO / "ptmsim").rglob("*.py")):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno - node.lineno + 1 > 80:
                long.append(f"{f.relative_to(REPO)}:{node.lineno} {node.name} ({node.end_lineno - node.lineno + 1} lines)")
    assert not long, long
