"""The normals datapath's OpenCL kernel (ptm_normals.cl): build options from a NormalsConfig, launch,
read back; bit-exact with rtl_model.normals.run_normals."""

from __future__ import annotations

import numpy as np

import ptm
from rtl_model import normals as fixed
from rtl_model.arch._base import ROUND_CODE

from ._host import _cl, _kernel, get_context

__all__ = ["normals_options", "NormalsSession", "run_normals", "normals_quotients", "launch_quotients"]


def launch_by_8(ctx, queue, source: str, name: str, options: tuple[str, ...], n: int, *args) -> None:
    """Enqueue a kernel that evaluates 8 texels per work-item (texels8.h): one launch over the whole
    vectors, built without the partial-vector path (its loads and stores are whole vectors), and for
    n not a multiple of 8 one work-item more, at the last vector, built with it (PARTIAL_VECTOR)."""
    whole, rest = divmod(n, 8)
    if whole:
        _kernel(ctx, source, name, options)(queue, (whole,), None, *args)
    if rest:
        _kernel(ctx, source, name, options + ("-DPARTIAL_VECTOR=1",))(queue, (1,), None, *args,
                                                                        global_offset=(whole,))


def normals_options(cfg: fixed.NormalsConfig) -> tuple[str, ...]:
    d = dict(QUOT_FRAC=cfg.quot_frac, DIV_ROUND=ROUND_CODE[cfg.div_round.name], SQRT_TABLE=int(cfg.sqrt == "table"),
             SQRT_RND=int(cfg.sqrt_round.name == "RND"), SQRT_TABLE_BITS=cfg.sqrt_table_bits)
    return tuple(f"-D{k}={v}" for k, v in sorted(d.items()))


class NormalsSession:
    """An LRGB PTM's coefficient planes resident on the device, its normals computed by any config."""

    def __init__(self, p: ptm.Ptm, context=None):
        if p.kind != "LRGB":
            raise ptm.PtmError("the normals datapath takes an LRGB PTM's luminance coefficients", field="format")
        cl = _cl()
        self.ptm, self.ctx = p, context or get_context()
        self.queue = cl.CommandQueue(self.ctx)
        self.n = n = p.height * p.width
        mf = cl.mem_flags
        self.coef_buf = cl.Buffer(self.ctx, mf.READ_ONLY | mf.COPY_HOST_PTR,
                                  hostbuf=np.ascontiguousarray(p.coeffs.reshape(n, 6).T))
        self.out_buf = cl.Buffer(self.ctx, mf.WRITE_ONLY, 3 * n)
        self.valid_buf = cl.Buffer(self.ctx, mf.WRITE_ONLY, n)
        self.sat_buf = cl.Buffer(self.ctx, mf.READ_WRITE, n)  # a flag per texel: quotient saturated
        self._tables: dict = {}

    def launch(self, cfg: fixed.NormalsConfig) -> None:
        """Enqueue the kernel (the registers refused as the model refuses them)."""
        cl = _cl()
        S, b = fixed.registers(cfg, self.ptm.scale, self.ptm.bias)
        key = (cfg.quot_frac, cfg.sqrt, cfg.sqrt_table_bits)
        if key not in self._tables:
            table = fixed.sqrt_table(cfg).astype(np.int64) if cfg.sqrt == "table" else np.zeros(1, np.int64)
            self._tables[key] = cl.Buffer(self.ctx, cl.mem_flags.READ_ONLY | cl.mem_flags.COPY_HOST_PTR, hostbuf=table)
        s8, b8 = np.zeros(8, np.int64), np.zeros(8, np.int32)
        s8[:5], b8[:5] = S, b
        launch_by_8(self.ctx, self.queue, "ptm_normals.cl", "normals", normals_options(cfg), self.n, self.coef_buf,
                    s8.view(cl.cltypes.long8)[0], b8.view(cl.cltypes.int8)[0],
          self._tables[key], self.out_buf, self.valid_buf, self.sat_buf, np.int32(self.n))

    def launch_copy(self) -> None:
        """The roofline probe: the kernel's bytes moved (five planes read, five written), no arithmetic."""
        k = _kernel(self.ctx, "ptm_copy.cl", "copy_normals", ())
        k(self.queue, (self.n,), None, self.coef_buf, self.out_buf, self.valid_buf, self.sat_buf, np.int32(self.n))

    def finish(self) -> None:
        self.queue.finish()

    def run(self, cfg: fixed.NormalsConfig) -> fixed.NormalsResult:
        """out (H, W, 3) uint8, valid (H, W) bool, events {"quot", "invalid"}."""
        cl = _cl()
        self.launch(cfg)
        out, valid, sat = np.empty((3, self.n), np.uint8), np.empty(self.n, np.uint8), np.empty(self.n, np.uint8)
        cl.enqueue_copy(self.queue, out, self.out_buf)
        cl.enqueue_copy(self.queue, valid, self.valid_buf)
        cl.enqueue_copy(self.queue, sat, self.sat_buf)
        self.queue.finish()
        h, w = self.ptm.height, self.ptm.width
        v = valid.reshape(h, w).astype(bool)
        return fixed.NormalsResult(out.T.reshape(h, w, 3).copy(), v, {},
                                   {"quot": int(np.count_nonzero(sat)), "invalid": int(np.count_nonzero(~v))})


def run_normals(p: ptm.Ptm, cfg: fixed.NormalsConfig, context=None) -> fixed.NormalsResult:
    """One PTM, one config: `NormalsSession(p).run(cfg)` (the session refuses other kinds before uploading)."""
    fixed.registers(cfg, p.scale, p.bias)  # refused before anything is uploaded
    return NormalsSession(p, context).run(cfg)


def launch_quotients(ctx, queue, cfg: fixed.NormalsConfig, p: ptm.Ptm, coef_buf, quot_buf, valid_buf) -> int:
    """The normals kernel built with QUOT_OUT on resident coefficient planes (6 of n bytes): u0, v0 and z
    into ``quot_buf`` (three int planes), the valid map into ``valid_buf``; waits, and returns the
    quotient saturations."""
    cl = _cl()
    S, b = fixed.registers(cfg, p.scale, p.bias)
    n = p.width * p.height
    mf = cl.mem_flags
    table = fixed.sqrt_table(cfg).astype(np.int64) if cfg.sqrt == "table" else np.zeros(1, np.int64)
    table_buf = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=table)
    out_buf = cl.Buffer(ctx, mf.WRITE_ONLY, 3 * n)  # the normal-map bytes, not needed here
    sat = np.empty(n, np.uint8)  # a flag per texel: quotient saturated
    sat_buf = cl.Buffer(ctx, mf.READ_WRITE, n)
    s8, b8 = np.zeros(8, np.int64), np.zeros(8, np.int32)
    s8[:5], b8[:5] = S, b
    launch_by_8(ctx, queue, "ptm_normals.cl", "normals", normals_options(cfg) + ("-DQUOT_OUT=1",), n, coef_buf,
                s8.view(cl.cltypes.long8)[0], b8.view(cl.cltypes.int8)[0], table_buf, out_buf,
      valid_buf, sat_buf, np.int32(n), quot_buf)
    cl.enqueue_copy(queue, sat, sat_buf)
    queue.finish()
    return int(np.count_nonzero(sat))


def normals_quotients(p: ptm.Ptm, cfg: fixed.NormalsConfig, context=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The normals kernel built with QUOT_OUT: its quotients (H, W, 2) and z (H, W) raw (int64) and valid
    (H, W) bool, the inputs of the diffuse-gain stage and the specular unit."""
    cl = _cl()
    fixed.registers(cfg, p.scale, p.bias)  # refused before anything is uploaded
    ctx = context or get_context()
    queue = cl.CommandQueue(ctx)
    n = p.width * p.height
    mf = cl.mem_flags
    coef = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=np.ascontiguousarray(p.coeffs.reshape(n, 6).T))
    quot_buf, valid_buf = cl.Buffer(ctx, mf.READ_WRITE, 12 * n), cl.Buffer(ctx, mf.READ_WRITE, n)
    launch_quotients(ctx, queue, cfg, p, coef, quot_buf, valid_buf)
    planes, valid = np.empty((3, n), np.int32), np.empty(n, np.uint8)
    cl.enqueue_copy(queue, planes, quot_buf)
    cl.enqueue_copy(queue, valid, valid_buf)
    queue.finish()
    h, w = p.height, p.width
    return (planes[:2].T.reshape(h, w, 2).astype(np.int64), planes[2].reshape(h, w).astype(np.int64),
            valid.reshape(h, w).astype(bool))
