"""`.lp` light-position files of RTI captures."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np

from ._atomic import atomic_write_bytes
from ._errors import PtmError
from ._files import read_regular

__all__ = ["LightSet", "read_lp", "parse_lp", "write_lp"]

_NUM = r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
_XYZ_RE = re.compile(rf"^({_NUM})\s+({_NUM})\s+({_NUM})$")
_COUNT_RE = re.compile(r"^[0-9]+$")


@dataclasses.dataclass(frozen=True, eq=False)
class LightSet:
    """Light directions of a capture.

    ``directions``: float64 (N, 3), unit vectors (x, y, z); ``lu = x``,
    ``lv = y``. ``paths``: the image path of each light as written in the file
    (relative to the file's folder), or ``None`` for a bare ``x y z`` list.
    """

    directions: np.ndarray
    paths: tuple[str, ...] | None = None

    @property
    def lu(self) -> np.ndarray:
        return self.directions[:, 0]

    @property
    def lv(self) -> np.ndarray:
        return self.directions[:, 1]

    def __len__(self) -> int:
        return int(self.directions.shape[0])


def parse_lp(text: str, name: str = "<lp>") -> LightSet:
    """Parse `.lp` text: a count line then ``path x y z`` lines, or bare ``x y z`` lines.

    Blank lines and trailing spaces are ignored and the last line may lack its
    newline. Vectors are normalised (lu, lv are the projection of the *unit*
    light vector); a zero or non-finite vector is an error naming its line.
    """
    lines = [(i + 1, ln.strip()) for i, ln in enumerate(text.splitlines())]
    lines = [(n, ln) for n, ln in lines if ln]
    if not lines:
        raise PtmError("no light directions found", file=name, field="light")
    count = None
    if _COUNT_RE.match(lines[0][1]):
        if len(lines[0][1]) > 9:
            raise PtmError(f"a count of {len(lines[0][1])} digits is beyond any light set (at most 9 digits)",
                           file=name, line=lines[0][0], field="count")
        count = int(lines[0][1])
        lines = lines[1:]
    dirs, paths = [], []
    for n, ln in lines:
        m = _XYZ_RE.match(ln)
        if m:
            path = None
        else:
            parts = ln.rsplit(None, 3)
            m = _XYZ_RE.match(" ".join(parts[1:])) if len(parts) == 4 else None
            if not m:
                raise PtmError(f"cannot parse {ln[:60]!r}: expected 'path x y z' or 'x y z' with '.' as the "
                               "decimal point", file=name, line=n, field="light")
            path = parts[0]
        v = np.array([float(g) for g in m.groups()])
        norm = _norm(v)
        if not np.isfinite(norm) or norm == 0.0:
            raise PtmError(f"light vector {v.tolist()} cannot be normalised", file=name, line=n, field="light")
        dirs.append(v / norm)
        paths.append(path)
    if not dirs:
        raise PtmError("no light directions found after the count line", file=name, field="light")
    has_path = [p is not None for p in paths]
    if any(has_path) and not all(has_path):
        n = lines[has_path.index(not has_path[0])][0]
        raise PtmError("mixes 'path x y z' and bare 'x y z' lines", file=name, line=n, field="light")
    if count is not None and count != len(dirs):
        raise PtmError(f"count line says {count} lights, the file lists {len(dirs)}", file=name, line=1,
                       field="count")
    return LightSet(np.array(dirs, dtype=np.float64), tuple(paths) if all(has_path) else None)


def _norm(v: np.ndarray) -> float:
    """|v| as sqrt(x^2 + y^2 + z^2) in float64 (the rounding every fitted PTM was made with); where the
    squares overflow or vanish, scaled by the largest component first: (0, 0, 1e300) is overhead, and no
    overflow warning is printed."""
    if not np.all(np.isfinite(v)):
        return float("inf")
    with np.errstate(over="ignore", under="ignore"):
        norm = float(np.sqrt(np.sum(v * v)))
    big = float(np.max(np.abs(v)))
    if (not np.isfinite(norm) or norm == 0.0) and big > 0.0:
        norm = big * float(np.sqrt(np.sum((v / big) ** 2)))
    return norm


def read_lp(path: str | Path) -> LightSet:
    """Read an `.lp` file (see `parse_lp`)."""
    data = read_regular(path, "an .lp file")
    try:
        text = data.decode("utf-8-sig")  # a byte-order mark (some Windows editors write one) is not text
    except UnicodeDecodeError as e:
        raise PtmError(f"not UTF-8 text (byte {e.start})", file=str(path), offset=e.start) from None
    return parse_lp(text, name=str(path))


def write_lp(lights: LightSet, path: str | Path) -> None:
    """Write an `.lp` file: count line, then ``path x y z`` (or bare) lines."""
    rows = [str(len(lights))]
    for i, d in enumerate(lights.directions):
        xyz = " ".join(f"{c:.9f}" for c in d)
        rows.append(f"{lights.paths[i]} {xyz}" if lights.paths else xyz)
    atomic_write_bytes(path, ("\n".join(rows) + "\n").encode("utf-8"))
