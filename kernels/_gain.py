"""The diffuse-gain stage's OpenCL kernel (ptm_gain.cl), after the normals kernel's quotients
(ptm_normals.cl built with QUOT_OUT); bit-exact with rtl_model.gain.run_gain."""

from __future__ import annotations

import numpy as np

import ptm
from rtl_model import gain as fixed
from rtl_model import normals as nfixed
from rtl_model.arch._base import ROUND_CODE

from ._host import _cl, _kernel, get_context
from ._normals import launch_by_8, launch_quotients

__all__ = ["gain_options", "gain_kernel", "GainSession", "run_gain"]


def gain_options(cfg: fixed.GainConfig) -> tuple[str, ...]:
    d = dict(SF=cfg.normals.scale_fmt.frac_bits, QF=cfg.normals.quot_frac, FG=cfg.gain_frac, FT=cfg.term_frac,
             FO=cfg.out_frac, OUT_BITS=cfg.out_bits, TERM_ROUND=ROUND_CODE[cfg.term_round.name],
             OUT_ROUND=ROUND_CODE[cfg.out_round.name])
    return tuple(f"-D{k}={v}" for k, v in sorted(d.items()))


def _enqueue_gain(ctx, queue, cfg, bufs: dict, n: int, scale, bias, g) -> None:
    """The gain kernel on resident buffers (coef, quot, valid -> out, sat: a count per texel)."""
    cl = _cl()
    S, b = fixed.gain_registers(cfg, scale, bias)
    G = fixed.gain_register(cfg, g)
    s8, b8 = np.zeros(8, np.int64), np.zeros(8, np.int32)
    s8[:6], b8[:6] = S, b
    launch_by_8(ctx, queue, "ptm_gain.cl", "gain", gain_options(cfg), n, bufs["coef"], bufs["quot"], bufs["valid"], s8.view(cl.cltypes.long8)[0],
      b8.view(cl.cltypes.int8)[0], np.int64(G), bufs["out"], bufs["sat"], np.int32(n))


def _read_gain(queue, bufs: dict, n: int) -> tuple[np.ndarray, int]:
    cl = _cl()
    out, sat = np.empty((6, n), np.int64), np.empty(n, np.uint8)
    cl.enqueue_copy(queue, out, bufs["out"])
    cl.enqueue_copy(queue, sat, bufs["sat"])
    queue.finish()
    return out.T.copy(), int(sat.sum(dtype=np.int64))


def _buffers(ctx, n: int, **host) -> dict:
    cl = _cl()
    mf = cl.mem_flags
    bufs = {k: cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=np.ascontiguousarray(v)) for k, v in host.items()}
    bufs["out"] = cl.Buffer(ctx, mf.WRITE_ONLY, 8 * 6 * n)
    bufs["sat"] = cl.Buffer(ctx, mf.READ_WRITE, n)  # saturated words per texel
    return bufs


def gain_kernel(cfg: fixed.GainConfig, coeffs: np.ndarray, quot: np.ndarray, valid: np.ndarray, scale, bias, g,
                context=None) -> fixed.GainResult:
    """The gain kernel alone on given inputs (k, 6) bytes, (k, 2) quotients, (k,) valid (golden sets,
    tests): the same as `rtl_model.gain.run_gain` untraced."""
    cl = _cl()
    fixed.gain_registers(cfg, scale, bias)
    fixed.gain_register(cfg, g)  # refused before anything is uploaded
    ctx = context or get_context()
    queue = cl.CommandQueue(ctx)
    c = np.asarray(coeffs, np.uint8).reshape(-1, 6).T
    n = c.shape[1]
    ok = np.asarray(valid).reshape(-1).astype(np.uint8)
    bufs = _buffers(ctx, n, coef=c, quot=np.asarray(quot, np.int64).reshape(-1, 2).T.astype(np.int32), valid=ok)
    _enqueue_gain(ctx, queue, cfg, bufs, n, scale, bias, g)
    out, sat = _read_gain(queue, bufs, n)
    return fixed.GainResult(out, {}, {"out": sat, "invalid": int(np.count_nonzero(ok == 0))})


class GainSession:
    """An LRGB PTM resident on the device with its normals datapath's quotients and valid map, computed once
    (they do not depend on g); the gain stage per frame."""

    def __init__(self, p: ptm.Ptm, cfg: fixed.GainConfig, context=None):
        cl = _cl()
        nfixed.registers(cfg.normals, p.scale, p.bias)
        fixed.gain_registers(cfg, p.scale, p.bias)  # every refusal before anything is uploaded
        self.ptm, self.cfg = p, cfg
        self.ctx = context or get_context()
        self.queue = cl.CommandQueue(self.ctx)
        self.n = n = p.width * p.height
        self.bufs = _buffers(self.ctx, n, coef=p.coeffs.reshape(n, 6).T)
        self.bufs["quot"] = cl.Buffer(self.ctx, cl.mem_flags.READ_WRITE, 12 * n)  # u0, v0, z
        self.bufs["valid"] = cl.Buffer(self.ctx, cl.mem_flags.READ_WRITE, n)
        self.quot_saturations = launch_quotients(self.ctx, self.queue, cfg.normals, p, self.bufs["coef"],
                                                 self.bufs["quot"], self.bufs["valid"])

    def launch(self, g: float) -> None:
        _enqueue_gain(self.ctx, self.queue, self.cfg, self.bufs, self.n, self.ptm.scale, self.ptm.bias, g)

    def launch_copy(self) -> None:
        """The roofline probe: the stage's bytes moved (15 read, 49 written per texel), no arithmetic."""
        b = self.bufs
        k = _kernel(self.ctx, "ptm_copy.cl", "copy_gain", ())
        k(self.queue, (self.n,), None, b["coef"], b["quot"], b["valid"], b["out"], b["sat"], np.int32(self.n))

    def finish(self) -> None:
        self.queue.finish()

    def run(self, g: float) -> tuple[fixed.GainResult, np.ndarray]:
        """(the gain result, (H, W, 6) words; the normals datapath's valid map (H, W))."""
        cl = _cl()
        self.launch(g)
        out, sat = _read_gain(self.queue, self.bufs, self.n)
        valid = np.empty(self.n, np.uint8)
        cl.enqueue_copy(self.queue, valid, self.bufs["valid"])
        self.queue.finish()
        h, w = self.ptm.height, self.ptm.width
        v = valid.reshape(h, w).astype(bool)
        return fixed.GainResult(out.reshape(h, w, 6), {}, {"out": sat, "invalid": int(np.count_nonzero(~v))}), v


def run_gain(p: ptm.Ptm, cfg: fixed.GainConfig, g: float, context=None) -> tuple[fixed.GainResult, nfixed.NormalsResult]:
    """An LRGB PTM through the normals kernel and the gain kernel: (the gain result, the normals result with
    its valid map and quotient saturations)."""
    fixed.gain_register(cfg, g)
    s = GainSession(p, cfg, context)
    res, v = s.run(g)
    h, w = p.height, p.width
    return res, nfixed.NormalsResult(np.zeros((h, w, 3), np.uint8), v, {},
                                     {"quot": s.quot_saturations, "invalid": int(np.count_nonzero(~v))})
