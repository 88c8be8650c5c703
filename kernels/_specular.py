"""The specular unit's OpenCL kernel (ptm_specular.cl); bit-exact with rtl_model.specular.run_specular."""

from __future__ import annotations

import numpy as np

from rtl_model import specular as fixed
from rtl_model.arch._base import ROUND_CODE

from ._host import _cl, _kernel, get_context

__all__ = ["specular_options", "specular_kernel"]


def specular_options(cfg: fixed.SpecularConfig) -> tuple[str, ...]:
    d = dict(QF=cfg.normals.quot_frac, HALF_FRAC=cfg.half_frac, DOT_FRAC=cfg.dot_frac, TABLE_BITS=cfg.table_bits,
             POW_FRAC=cfg.pow_frac, COEF_FRAC=cfg.coef_frac, DOT_ROUND=ROUND_CODE[cfg.dot_round.name], POW_ROUND=ROUND_CODE[cfg.pow_round.name],
             POWER_TABLE=int(cfg.power == "table"))
    return tuple(f"-D{k}={v}" for k, v in sorted(d.items()))


def specular_kernel(cfg: fixed.SpecularConfig, quot, z, valid, diffuse, light, kd: float, ks: float, n: float,
                    context=None) -> fixed.SpecularResult:
    """The unit on given inputs (the normals' raw quot (..., 2), z (...), valid (...), diffuse bytes (..., 3)),
    one frame: the same as `rtl_model.specular.run_specular` untraced."""
    cl = _cl()
    fr = fixed.specular_frame(cfg, light, kd, ks, n)  # refused as the model refuses
    ctx = context or get_context()
    queue = cl.CommandQueue(ctx)
    shape = np.asarray(valid).shape
    q = np.asarray(quot).reshape(-1, 2)
    k = q.shape[0]
    planes = np.ascontiguousarray(np.stack([q[:, 0], q[:, 1], np.asarray(z).reshape(-1)]).astype(np.int32))
    mf = cl.mem_flags

    def up(a):
        return cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=np.ascontiguousarray(a))

    table = fr.table if fr.table is not None else np.zeros(1, np.int64)
    out_buf = cl.Buffer(ctx, mf.WRITE_ONLY, 3 * k)
    events = np.zeros(2, np.int32)
    ev_buf = cl.Buffer(ctx, mf.READ_WRITE | mf.COPY_HOST_PTR, hostbuf=events)
    h = np.zeros(4, np.int64)
    h[:3] = fr.half
    kern = _kernel(ctx, "ptm_specular.cl", "specular", specular_options(cfg))
    kern(queue, (k,), None, up(planes), up(np.asarray(valid).reshape(-1).astype(np.uint8)),
         up(np.asarray(diffuse).reshape(-1, 3).T.astype(np.uint8)), h.view(cl.cltypes.long4)[0], np.int64(fr.kd),
         np.int64(fr.ks), np.int32(int(fr.n) if cfg.power == "squaring" else 0), up(table.astype(np.int64)), out_buf,
         ev_buf, np.int32(k))
    out = np.empty((3, k), np.uint8)
    cl.enqueue_copy(queue, out, out_buf)
    cl.enqueue_copy(queue, events, ev_buf)
    queue.finish()
    ok = np.asarray(valid).reshape(-1).astype(bool)
    return fixed.SpecularResult(out.T.reshape(shape + (3,)).copy(), {},
                                {"ndoth": int(events[0]), "out": int(events[1]), "invalid": int(np.count_nonzero(~ok))})
