"""What every OpenCL session shares (`kernels.DeviceSession`): a program cache bounded per context, least
recently used dropped first, and buffers that round-trip."""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

import kernels
from kernels import _session

_SOURCE = "__kernel void add(__global int *x, const int k) { x[get_global_id(0)] += k + ADD; }\n"


def test_the_program_cache_is_bounded_and_keeps_the_recent(ctx, monkeypatch):
    monkeypatch.setattr(_session, "PROGRAM_CACHE_SIZE", 2)
    monkeypatch.setitem(_session._PROGRAMS, ctx.int_ptr, OrderedDict())  # this test's cache, emptied
    a = kernels.program(ctx, "test_add.cl", ("-DADD=1",), text=_SOURCE)
    b = kernels.program(ctx, "test_add.cl", ("-DADD=2",), text=_SOURCE)
    assert kernels.program(ctx, "test_add.cl", ("-DADD=1",), text=_SOURCE) is a  # a hit, now the most recent
    kernels.program(ctx, "test_add.cl", ("-DADD=3",), text=_SOURCE)  # evicts b, the least recently used
    cache = _session._PROGRAMS[ctx.int_ptr]
    assert len(cache) == 2 and all(p is not b for p in cache.values())
    assert kernels.program(ctx, "test_add.cl", ("-DADD=1",), text=_SOURCE) is a


def test_a_session_uploads_launches_and_reads_back(ctx):
    s = kernels.DeviceSession(None, ctx, n=5)
    buf = s.upload(np.arange(5, dtype=np.int32))
    k = kernels.kernel(ctx, "test_add.cl", "add", ("-DADD=10",), text=_SOURCE)
    k(s.queue, (5,), None, buf, np.int32(1))
    assert s.read(buf, 5, np.int32).tolist() == [11, 12, 13, 14, 15]
    t = kernels.DeviceSession(None, share=s, n=5)  # the same queue: its work follows s's in order
    assert t.queue is s.queue and t.ctx is s.ctx
    t.write(buf, np.zeros(5, np.int32))
    assert t.read(buf, 5, np.int32).tolist() == [0] * 5
