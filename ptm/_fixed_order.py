"""Linear algebra whose float64 results are the same bits on every machine.

A BLAS or LAPACK result (numpy's ``@``, ``linalg.pinv``, ``solve``, ``det``) sums in the order its CPU
kernel chooses, with or without FMA: an AMD Zen 5 host's OpenBLAS kernels gave fitted PTMs, golden sets
and normal maps other last bits than an Intel host's. Elementwise numpy operations round each result
once (IEEE 754), so sums written as a fixed sequence of them are reproducible: these helpers are that.
"""

from __future__ import annotations

import functools

import numpy as np

__all__ = ["matmul", "solve3", "det3", "exact_pinv", "dot3", "unit3"]


_BLOCK_BYTES = 1 << 19  # an output block that stays in a core's L2 while the k products are added into it


def matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a @ b`` for (m, k) by (k, n), the k products summed in index order, block by block of the output
    (the block stays in cache across the k passes)."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    m, n = a.shape[0], b.shape[1]
    out = np.zeros((m, n), dtype=np.float64)
    if n >= m:  # few rows (a fit's 6 coefficients): blocks of columns
        step = max(1, _BLOCK_BYTES // (8 * max(1, m)))
        for c in range(0, n, step):
            blk = out[:, c:c + step]
            for j in range(a.shape[1]):
                blk += a[:, j:j + 1] * b[j, c:c + step]
    else:  # few columns (normals' 3, a light set's k): blocks of rows
        step = max(1, _BLOCK_BYTES // (8 * max(1, n)))
        for r in range(0, m, step):
            blk = out[r:r + step]
            for j in range(a.shape[1]):
                blk += a[r:r + step, j:j + 1] * b[j]
    return out


def dot3(a: np.ndarray, v) -> np.ndarray:
    """``a @ v`` for vectors a (..., 3) and one v (3,): a0 v0 + a1 v1 + a2 v2, left to right. numpy's ``@``
    with a vector is BLAS's dot or gemv, whose FMA use varies with the CPU's kernel: OpenBLAS's Haswell and
    Sandybridge kernels gave a third of a bump table's shadings other last bits."""
    return a[..., 0] * v[0] + a[..., 1] * v[1] + a[..., 2] * v[2]


def unit3(v) -> np.ndarray:
    """One 3-vector over its length, the squares summed left to right (``np.linalg.norm`` of a vector is
    BLAS's dot product)."""
    v = np.asarray(v, np.float64)
    return v / np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def det3(A: np.ndarray) -> np.ndarray:
    """Determinants of stacked 3x3 matrices (..., 3, 3), by the cofactor expansion along the first row."""
    return (A[..., 0, 0] * (A[..., 1, 1] * A[..., 2, 2] - A[..., 1, 2] * A[..., 2, 1])
            - A[..., 0, 1] * (A[..., 1, 0] * A[..., 2, 2] - A[..., 1, 2] * A[..., 2, 0])
            + A[..., 0, 2] * (A[..., 1, 0] * A[..., 2, 1] - A[..., 1, 1] * A[..., 2, 0]))


def solve3(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with A x = b for stacked 3x3 systems (m, 3, 3), (m, 3), by Cramer's rule: the callers solve
    normal equations whose determinant they have checked against a threshold (the normals fits against
    their trace cubed, photometric stereo against 1e-9), so no determinant here is zero."""
    d = det3(A)
    out = np.empty(b.shape, dtype=np.float64)
    for i in range(3):
        Ai = A.copy()
        Ai[..., :, i] = b
        out[..., i] = det3(Ai) / d
    return out


def exact_pinv(a: np.ndarray) -> np.ndarray:
    """`_exact_pinv` of ``a``, remembered by its values (read-only): a report asks for the same light set's
    pseudo-inverse several times (the bump table's two shadings, the fit), at about 2 s each in rationals."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    return _exact_pinv_cached(a.shape, a.tobytes())


@functools.lru_cache(maxsize=16)
def _exact_pinv_cached(shape: tuple, data: bytes) -> np.ndarray:
    out = _exact_pinv(np.frombuffer(data, np.float64).reshape(shape))
    out.setflags(write=False)
    return out


def _exact_pinv(a: np.ndarray) -> np.ndarray:
    """The pseudo-inverse (A^T A)^-1 A^T of a full-column-rank float64 matrix A (N, k), computed exactly in
    rationals from A's float64 values and rounded to float64 once per entry: the same bits on every machine
    (LAPACK's SVD, like any BLAS-built result, changes in its last bits with the CPU's kernels: an AMD host's
    fitted bytes differed from an Intel host's), and at least as accurate as the SVD's."""
    from fractions import Fraction

    n, k = a.shape
    cols = [[Fraction(float(x)) for x in a[:, j]] for j in range(k)]
    # [A^T A | A^T], reduced by Gauss-Jordan to [I | pinv]
    rows = [[sum((cols[i][t] * cols[j][t] for t in range(n)), Fraction(0)) for j in range(k)] + cols[i]
            for i in range(k)]
    for c in range(k):
        pivot = max(range(c, k), key=lambda r: abs(rows[r][c]))
        rows[c], rows[pivot] = rows[pivot], rows[c]
        inv = 1 / rows[c][c]
        rows[c] = [x * inv for x in rows[c]]
        for r in range(k):
            if r != c and rows[r][c]:
                f = rows[r][c]
                rows[r] = [x - f * y for x, y in zip(rows[r], rows[c])]
    return np.array([[float(x) for x in row[k:]] for row in rows], dtype=np.float64)
