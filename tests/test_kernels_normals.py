"""The normals datapath's OpenCL kernel equals rtl_model.normals bit for bit, events included."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import kernels
import ptm
from rtl_model import ConfigError, Rounding
from rtl_model import normals as N
from rtl_model.arch._base import ROUND_CODE
from tests.helpers import examples, random_ptm
from tests.test_rtl_model_normals import _dome, _rgb_dome, normals_configs


def _same(p, cfg, ctx):
    m = N.run_normals(cfg, p.coeffs, p.scale, p.bias)
    k = kernels.run_normals_ptm(cfg, p, context=ctx)
    assert np.array_equal(k.out, m.out) and np.array_equal(k.valid, m.valid)
    assert k.events == m.events
    return m


@pytest.mark.parametrize("rounding", list(Rounding))
@pytest.mark.parametrize("sqrt", ["exact", "table"])
def test_every_rounding_and_root_on_a_dome(ctx, rounding, sqrt):
    m = _same(_dome(), N.NormalsConfig(quot_frac=9, div_round=rounding, sqrt=sqrt, sqrt_table_bits=7), ctx)
    assert 0 < m.valid.sum() < m.valid.size


def test_presets_on_the_fitted_ptm(ctx, fitted):
    for cfg in N.NORMALS_PRESETS.values():
        m = _same(fitted["LRGB" if cfg.channels == 1 else "RGB"], cfg, ctx)
        assert m.valid.any()


@pytest.mark.parametrize("rounding", list(Rounding))
def test_rgb_channel_sums_on_a_dome(ctx, rounding):
    """channels 3: the kernel sums the 18 planes itself (CHANNELS=3) and takes 3 b as its biases."""
    for sqrt in ("exact", "table"):
        cfg = N.NormalsConfig(quot_frac=9, div_round=rounding, sqrt=sqrt, sqrt_table_bits=7, channels=3,
                              scale_fmt=N.NORMALS.preset("normals-rgb").scale_fmt)
        m = _same(_rgb_dome(), cfg, ctx)
        assert 0 < m.valid.sum() < m.valid.size


def test_saturation_is_counted_alike(ctx):
    a = np.array([[[-1, -1, 0, 500, 0, 0], [-60, -60, 0, 30, 20, 100]]], dtype=float)
    m = _same(ptm.quantise(ptm.FloatPtm(a, np.zeros((1, 2, 3)))), N.NormalsConfig(), ctx)
    assert m.events["quot"] == 1


@pytest.mark.slow
@settings(max_examples=examples(20), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cfg=normals_configs(), seed=st.integers(0, 2**32 - 1))
def test_drawn_configs(ctx, cfg, seed):
    for p in (_dome(9, 11), random_ptm(np.random.default_rng(seed), 6, 7).replace(scale=np.full(6, 0.75))):
        try:
            _same(p, cfg, ctx)
        except ConfigError as e:
            assert e.field == "scale"


def test_refusals_are_the_models(ctx):
    p = random_ptm(np.random.default_rng(1), 2, 2)
    with pytest.raises(ConfigError, match="bias"):
        kernels.run_normals_ptm(N.NormalsConfig(), p.replace(bias=np.array([0, 0, 300, 0, 0, 0])), context=ctx)
    with pytest.raises(ptm.PtmError, match="LRGB"):
        kernels.run_normals_ptm(N.NormalsConfig(), random_ptm(np.random.default_rng(1), 2, 2, "RGB"), context=ctx)


def _rounded_quotient(n: int, d: int, mode: Rounding) -> int:
    """n / d rounded by ``mode``, in exact integers (the reference for the kernel's division)."""
    q, r = divmod(n, d)  # floor, 0 <= r < d
    up = {Rounding.TRN: False, Rounding.TRN_ZERO: n < 0 and r != 0, Rounding.RND: 2 * r >= d,
          Rounding.RND_ZERO: 2 * r > d or (2 * r == d and n < 0), Rounding.RND_INF: 2 * r > d or (2 * r == d and n >= 0),
          Rounding.RND_MIN_INF: 2 * r > d, Rounding.RND_CONV: 2 * r > d or (2 * r == d and q % 2 == 1)}[mode]
    return q + int(up)


@pytest.mark.parametrize("rounding", list(Rounding))
def test_division_by_double_and_one_correction_is_exact(ctx, rounding):
    """The kernel's division (a double quotient corrected once by the exact remainder) against
    exact integers over the widths the host allows (|n| < 2^62, 0 < d < 2^59) and quotient
    fractions F up to 42: quotients at and around both ends of the wire and of its clamp,
    around zero, every remainder class that decides a rounding (0, 1, half - 1, half, half + 1,
    d - 1), and random pairs."""
    import pyopencl as cl

    source = (Path(__file__).parent / "oracle" / "div_grid.cl").read_text()
    rng = np.random.default_rng(list(Rounding).index(rounding))
    queue = cl.CommandQueue(ctx)
    for f in (0, 2, 10, 20, 42):
        lo, hi = -(1 << (f + 1)), (1 << (f + 1)) - 1
        options = [f"-DQUOT_FRAC={f}", f"-DDIV_ROUND={ROUND_CODE[rounding.name]}", "-DSQRT_TABLE=0", "-DSQRT_RND=0",
                   "-DSQRT_TABLE_BITS=1"]
        prog = kernels.program(ctx, "oracle/div_grid.cl", tuple(options), text=source)
        pairs = []
        for d in [1, 2, 3, 254, 255, 256, (1 << 59) - 1, 1 << 58] + [int(x) for x in np.exp2(rng.uniform(0, 59, 40))]:
            d = max(1, min(d, (1 << 59) - 1))
            for k in [lo - 3, lo - 2, lo - 1, lo, lo + 1, -1, 0, 1, hi - 1, hi, hi + 1, hi + 2, hi + 3,
                      int(rng.integers(lo, hi + 1))]:
                for r in {0, 1, d // 2 - 1, d // 2, d // 2 + 1, d - 1}:
                    n = k * d + r
                    if 0 <= r < d and abs(n) < 1 << 62:
                        pairs.append((n, d))
        for _ in range(2000):
            d = int(rng.integers(1, 1 << 59))
            pairs.append((int(rng.integers(-(1 << 62) + 1, 1 << 62)), d))
        pairs += [(0, 1)] * (-len(pairs) % 8)  # whole vectors: 8 pairs per work-item
        num = np.array([n for n, _ in pairs], np.int64)
        den = np.array([d for _, d in pairs], np.int64)
        mf = cl.mem_flags
        bufs = [cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=a) for a in (num, den)]
        q, sat = np.empty(len(pairs), np.int64), np.empty(len(pairs), np.uint8)
        q_buf, sat_buf = cl.Buffer(ctx, mf.WRITE_ONLY, q.nbytes), cl.Buffer(ctx, mf.WRITE_ONLY, sat.nbytes)
        prog.div_grid(queue, (len(pairs) // 8,), None, *bufs, q_buf, sat_buf, np.int64(lo), np.int64(hi))
        cl.enqueue_copy(queue, q, q_buf)
        cl.enqueue_copy(queue, sat, sat_buf)
        want = [_rounded_quotient(n, d, rounding) for n, d in pairs]
        want_q = np.array([min(max(w, lo), hi) for w in want], np.int64)
        want_sat = np.array([not lo <= w <= hi for w in want])
        bad = np.flatnonzero((q != want_q) | (sat.astype(bool) != want_sat))
        assert bad.size == 0, (f, [(pairs[i], int(q[i]), int(want_q[i])) for i in bad[:3]])
        assert want_sat.any() and (~want_sat).any()
