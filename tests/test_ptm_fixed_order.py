"""ptm._fixed_order: sums in a fixed order (the same bits on any BLAS), and exact_pinv remembered by its matrix."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from ptm import _fixed_order


def _matrix(seed: int, n: int, k: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, (n, k))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(1, 7), k=st.integers(1, 9), n=st.integers(1, 40))
def test_matmul_sums_each_product_in_index_order(seed, m, k, n):
    """Equal bit for bit to a scalar loop: 0 + a[i,0] b[0,j] + a[i,1] b[1,j] + ..., each product and sum
    rounded once (Python floats are IEEE doubles)."""
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(-3, 3, (m, k)), rng.uniform(-3, 3, (k, n))
    want = np.empty((m, n))
    for i in range(m):
        for j in range(n):
            acc = 0.0
            for t in range(k):
                acc = acc + float(a[i, t]) * float(b[t, j])
            want[i, j] = acc
    assert np.array_equal(_fixed_order.matmul(a, b), want)


def test_exact_pinv_is_a_left_inverse_and_is_remembered_read_only():
    a = _matrix(3, 50, 6)
    p = _fixed_order.exact_pinv(a)
    assert np.allclose(p @ a, np.eye(6), atol=1e-12) and np.allclose(p, np.linalg.pinv(a), rtol=1e-10, atol=1e-12)
    again = _fixed_order.exact_pinv(a.copy())  # the same values: the remembered array itself
    assert again is p and not p.flags.writeable
    with pytest.raises(ValueError):
        p[0, 0] = 1.0
    assert np.array_equal(p, _fixed_order._exact_pinv(a))  # what the cache holds is the uncached result
    b = a.copy()
    b[0, 0] += 2.0 ** -40  # one last bit elsewhere: another matrix, another entry
    other = _fixed_order.exact_pinv(b)
    assert other is not p and not np.array_equal(other, p)
    a[:] = 0.0  # the caller's array changing later does not reach the remembered result
    assert np.array_equal(_fixed_order.exact_pinv(_matrix(3, 50, 6)), p)


_SHADINGS = """
import hashlib, sys
import numpy as np
from ptm import _brdf, _bump
n = _bump.table_normals(*np.random.default_rng(0).integers(0, 256, (2, 64, 64)))
h = hashlib.sha256()
for light in _bump.bump_lights()[::97]:
    h.update(_bump.shade(n, light).tobytes() + _bump.shade(n, light, 20.0).tobytes())
    for model in _brdf.BRDF_MODELS:
        h.update(_brdf.brdf_shade(_brdf.Brdf(model), n, light).tobytes())
sys.stdout.write(h.hexdigest())
"""


def test_bump_and_brdf_shading_do_not_depend_on_the_blas_kernel():
    """The shadings behind bump2ptm's and brdf2ptm's tables, here and under OpenBLAS's SSE3 kernels (Prescott:
    no FMA, any x86-64): the same bits. With ``n @ light`` (BLAS) a third of them differed between kernels."""
    import os
    import subprocess
    import sys

    from tests.helpers import REPO

    def digest(coretype):
        env = {**os.environ, "PYTHONPATH": str(REPO)}
        if coretype:
            env["OPENBLAS_CORETYPE"] = coretype
        r = subprocess.run([sys.executable, "-c", _SHADINGS], capture_output=True, text=True, env=env, cwd=REPO)
        assert r.returncode == 0, r.stderr[-2000:]
        return r.stdout

    assert digest(None) == digest("Prescott")
