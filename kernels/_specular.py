"""The specular unit's OpenCL kernel (ptm_specular.cl); bit-exact with rtl_model.specular.run_specular."""

from __future__ import annotations

import numpy as np

from rtl_model import specular as fixed
from rtl_model.arch._base import ROUND_CODE

from ._host import _cl, _kernel, get_context

__all__ = ["specular_options", "specular_kernel", "SpecularSession"]


def specular_options(cfg: fixed.SpecularConfig, fr: fixed.SpecularFrame) -> tuple[str, ...]:
    """Build options for a config and a frame: squaring builds one kernel per integer exponent (NEXP)."""
    d = dict(QF=cfg.normals.quot_frac, HALF_FRAC=cfg.half_frac, DOT_FRAC=cfg.dot_frac, TABLE_BITS=cfg.table_bits,
             POW_FRAC=cfg.pow_frac, COEF_FRAC=cfg.coef_frac, DOT_ROUND=ROUND_CODE[cfg.dot_round.name], POW_ROUND=ROUND_CODE[cfg.pow_round.name],
             POWER_TABLE=int(cfg.power == "table"), NEXP=int(fr.n) if cfg.power == "squaring" else 0)
    return tuple(f"-D{k}={v}" for k, v in sorted(d.items()))


def _launch_unit(ctx, queue, cfg, fr, quot_buf, valid_buf, diffuse_buf, table_buf, out_buf, ev_buf, n: int) -> None:
    h = np.zeros(4, np.int64)
    h[:3] = fr.half
    kern = _kernel(ctx, "ptm_specular.cl", "specular", specular_options(cfg, fr))
    kern(queue, (n,), None, quot_buf, valid_buf, diffuse_buf, h.view(_cl().cltypes.long4)[0], np.int64(fr.kd),
         np.int64(fr.ks), table_buf, out_buf, ev_buf, np.int32(n))


def _events(ev: np.ndarray, valid: np.ndarray) -> dict:
    """The unit's counts from its per-texel event bytes (bit 0: N.H saturated; bits 1-2: output bytes)."""
    return {"ndoth": int(np.count_nonzero(ev & 1)), "out": int((ev >> 1).sum(dtype=np.int64)),
            "invalid": int(np.count_nonzero(~valid))}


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
    out_buf, ev_buf = cl.Buffer(ctx, mf.WRITE_ONLY, 3 * k), cl.Buffer(ctx, mf.WRITE_ONLY, k)
    _launch_unit(ctx, queue, cfg, fr, up(planes), up(np.asarray(valid).reshape(-1).astype(np.uint8)),
                 up(np.asarray(diffuse).reshape(-1, 3).T.astype(np.uint8)), up(table.astype(np.int64)), out_buf, ev_buf,
                 k)
    out, events = np.empty((3, k), np.uint8), np.empty(k, np.uint8)
    cl.enqueue_copy(queue, out, out_buf)
    cl.enqueue_copy(queue, events, ev_buf)
    queue.finish()
    ok = np.asarray(valid).reshape(-1).astype(bool)
    return fixed.SpecularResult(out.T.reshape(shape + (3,)).copy(), {}, _events(events, ok))


class SpecularSession:
    """An LRGB PTM resident on the device for the specular chain: an evaluation `Session` (the diffuse bytes
    stay in its output buffer), the normals datapath's u0, v0, z and valid map (computed once: they do not
    depend on the light), and the unit per frame, all on one queue."""

    def __init__(self, p, cfg: fixed.SpecularConfig, datapath, context=None):
        from ._host import Session
        from ._normals import launch_quotients

        cl = _cl()
        self.cfg, self.datapath = cfg, datapath
        self.session = Session(p, context)
        s = self.session
        self.n = s.n
        mf = cl.mem_flags
        self.quot_buf = cl.Buffer(s.ctx, mf.READ_WRITE, 12 * s.n)
        self.valid_buf = cl.Buffer(s.ctx, mf.READ_WRITE, s.n)
        self.out_buf = cl.Buffer(s.ctx, mf.WRITE_ONLY, 3 * s.n)
        self.ev_buf = cl.Buffer(s.ctx, mf.READ_WRITE, s.n)  # an event byte per texel
        self.quot_saturations = launch_quotients(s.ctx, s.queue, cfg.normals, p, s.coef_buf, self.quot_buf,
                                                 self.valid_buf)
        self._tables: dict = {}

    def launch(self, light, kd: float, ks: float, n: float, unit_only: bool = False) -> None:
        """Enqueue one frame: the evaluation datapath's image, then the unit on it; with ``unit_only``
        the unit alone, on the image an earlier frame left (`bench --explain specular` times it so)."""
        cl = _cl()
        s, cfg = self.session, self.cfg
        fr = fixed.specular_frame(cfg, light, kd, ks, n)
        if not unit_only:
            s.launch(light, self.datapath, count_events=False)
        key = fr.n if fr.table is not None else None
        if key not in self._tables:
            table = fr.table if fr.table is not None else np.zeros(1, np.int64)
            self._tables[key] = cl.Buffer(s.ctx, cl.mem_flags.READ_ONLY | cl.mem_flags.COPY_HOST_PTR,
                                          hostbuf=table.astype(np.int64))
        _launch_unit(s.ctx, s.queue, cfg, fr, self.quot_buf, self.valid_buf, s.out_buf, self._tables[key],
                     self.out_buf, self.ev_buf, self.n)

    def launch_copy(self, unit_only: bool = False) -> None:
        """The roofline probe of a frame: the evaluation datapath's bytes and then the unit's (16 read, 4
        written per texel) moved, no arithmetic; with ``unit_only`` the unit's alone."""
        s = self.session
        if not unit_only:
            s.launch_copy()
        k = _kernel(s.ctx, "ptm_copy.cl", "copy_specular", ())
        k(s.queue, (self.n,), None, self.quot_buf, self.valid_buf, s.out_buf, self.out_buf, self.ev_buf, np.int32(self.n))

    @property
    def ctx(self):
        return self.session.ctx

    @property
    def queue(self):
        return self.session.queue

    def finish(self) -> None:
        self.session.finish()

    def run(self, light, kd: float, ks: float, n: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
        """(the image (H, W, 3), the diffuse bytes (H, W, 3), the valid map (H, W), the unit's events)."""
        cl = _cl()
        self.launch(light, kd, ks, n)
        s = self.session
        h, w = s.ptm.height, s.ptm.width
        out, events, valid = np.empty((3, self.n), np.uint8), np.empty(self.n, np.uint8), np.empty(self.n, np.uint8)
        cl.enqueue_copy(s.queue, out, self.out_buf)
        cl.enqueue_copy(s.queue, events, self.ev_buf)
        cl.enqueue_copy(s.queue, valid, self.valid_buf)
        diffuse = s.read_image()
        v = valid.reshape(h, w).astype(bool)
        return np.ascontiguousarray(out.T.reshape(h, w, 3)), diffuse, v, _events(events, v.reshape(-1))
