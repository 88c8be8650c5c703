"""Parameter files: a PTM over any two parameters, not only the light (the seed's "PTMs as parametric
images": focus and aperture, time; docs/parametric.md).

The `.lp` shape with a header naming the parameters and two numbers per image in place of the light's
three::

    # ptmsim parameters: focus aperture
    25
    frames/f00_a00.png -1.0 -1.0
    ...

A parameter the header names as ``-`` is absent (``# ptmsim parameters: time -``): every image then
has v = 0 (the number may be left out), and the fit uses the terms of u alone (u^2, u, 1; a1, a2, a4
are 0). Values lie in -1..1, the domain the polynomial is fitted on (the light's disk becomes the
square); anything else is refused naming its line.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np

from ._atomic import atomic_write_bytes
from ._errors import PtmError
from ._files import read_regular

__all__ = ["ParamSet", "PARAMS_HEADER", "is_params_text", "parse_params", "read_params", "write_params",
           "read_lights_or_params"]

#: The first line of a parameter file, before the parameters' names.
PARAMS_HEADER = "# ptmsim parameters:"
_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,31}$|^-$")
_NUM = r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
_TWO_RE = re.compile(rf"^(.+?)\s+({_NUM})\s+({_NUM})$")
_ONE_RE = re.compile(rf"^(.+?)\s+({_NUM})$")
#: The terms a one-parameter set fits: u^2, u, 1 (indices into the six).
ONE_PARAMETER_TERMS = (0, 3, 5)


@dataclasses.dataclass(frozen=True, eq=False)
class ParamSet:
    """The parameter points of a parametric capture: ``values`` float64 (N, 2) (u, v), ``names`` the two
    parameters' names (the second None for a one-parameter set, whose v are 0), ``paths`` the images.
    Duck-types `LightSet` where the fit needs it: ``lu``, ``lv``, ``paths``, ``terms``, ``len``."""

    values: np.ndarray
    names: tuple[str, str | None]
    paths: tuple[str, ...]

    @property
    def lu(self) -> np.ndarray:
        return self.values[:, 0]

    @property
    def lv(self) -> np.ndarray:
        return self.values[:, 1]

    @property
    def terms(self) -> tuple[int, ...] | None:
        """The polynomial terms the fit determines: all six, or u's alone for one parameter."""
        return ONE_PARAMETER_TERMS if self.names[1] is None else None

    def __len__(self) -> int:
        return int(self.values.shape[0])

    def describe(self) -> str:
        return " and ".join(n for n in self.names if n) + " (u" + (", v" if self.names[1] else "") + ")"


def is_params_text(text: str) -> bool:
    return text.lstrip("\ufeff").startswith(PARAMS_HEADER)


def parse_params(text: str, name: str = "<params>") -> ParamSet:
    """Parse a parameter file (see the module): header, optional count, ``path u v`` lines."""
    lines = [(i + 1, ln.strip()) for i, ln in enumerate(text.lstrip("\ufeff").splitlines())]
    lines = [(n, ln) for n, ln in lines if ln]
    if not lines or not lines[0][1].startswith(PARAMS_HEADER):
        raise PtmError(f"a parameter file starts with {PARAMS_HEADER!r} and the parameters' names", file=name, line=1,
                       field="parameters")
    names = lines[0][1][len(PARAMS_HEADER):].split()
    if len(names) != 2 or not all(_NAME_RE.match(x) for x in names) or names[0] == "-":
        raise PtmError(f"the header names two parameters (letters, digits, _; the second may be '-' for none), got "
                       f"{' '.join(names)!r}", file=name, line=lines[0][0], field="parameters")
    u_name, v_name = names[0], (None if names[1] == "-" else names[1])
    body = lines[1:]
    count = None
    if body and re.match(r"^[0-9]+$", body[0][1]):
        if len(body[0][1]) > 9:
            raise PtmError("a count of more than 9 digits", file=name, line=body[0][0], field="count")
        count, body = int(body[0][1]), body[1:]
    values, paths = [], []
    for n, ln in body:
        m = _TWO_RE.match(ln)
        if m:
            path, u, v = m.group(1), float(m.group(2)), float(m.group(3))
        else:
            m1 = _ONE_RE.match(ln) if v_name is None else None
            if not m1:
                want = "'path u v'" + (" or 'path u'" if v_name is None else "")
                raise PtmError(f"cannot parse {ln[:60]!r}: expected {want} with '.' as the decimal point", file=name,
                               line=n, field="parameters")
            path, u, v = m1.group(1), float(m1.group(2)), 0.0
        for pname, x in ((u_name, u), (v_name or "v", v)):
            if not (np.isfinite(x) and -1.0 <= x <= 1.0):
                raise PtmError(f"{pname} = {x:g} is outside -1..1, the domain the polynomial is fitted on", file=name,
                               line=n, field="parameters")
        if v_name is None and v != 0.0:
            raise PtmError(f"the header names no second parameter, but this line gives v = {v:g}", file=name, line=n,
                           field="parameters")
        values.append((u, v))
        paths.append(path)
    if not values:
        raise PtmError("no parameter points found", file=name, field="parameters")
    if count is not None and count != len(values):
        raise PtmError(f"count line says {count} images, the file lists {len(values)}", file=name, field="count")
    return ParamSet(np.array(values, np.float64), (u_name, v_name), tuple(paths))


def read_params(path: str | Path) -> ParamSet:
    return parse_params(_text(path), str(path))


def _text(path) -> str:
    data = read_regular(path, "a parameter or light file")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise PtmError(f"not UTF-8 text (byte {e.start})", file=str(path), offset=e.start) from None


def read_lights_or_params(path: str | Path):
    """A `LightSet` from an `.lp` file, or a `ParamSet` from a parameter file (by its header)."""
    from ._lp import parse_lp

    text = _text(path)
    return parse_params(text, str(path)) if is_params_text(text) else parse_lp(text, str(path))


def write_params(params: ParamSet, path: str | Path) -> None:
    rows = [f"{PARAMS_HEADER} {params.names[0]} {params.names[1] or '-'}", str(len(params))]
    for p, (u, v) in zip(params.paths, params.values):
        rows.append(f"{p} {u:.9f} {v:.9f}")
    atomic_write_bytes(path, ("\n".join(rows) + "\n").encode("utf-8"))
