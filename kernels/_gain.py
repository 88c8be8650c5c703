"""The diffuse-gain stage's OpenCL kernel (ptm_gain.cl), after the normals kernel's quotients
(ptm_normals.cl built with QUOT_OUT); bit-exact with rtl_model.gain.run_gain."""

from __future__ import annotations

import numpy as np

import ptm
from rtl_model import gain as fixed
from rtl_model import normals as nfixed
from rtl_model.arch._base import ROUND_CODE

from ._host import _cl, _kernel, get_context
from ._normals import normals_options

__all__ = ["gain_options", "gain_kernel", "run_gain"]


def gain_options(cfg: fixed.GainConfig) -> tuple[str, ...]:
    d = dict(SF=cfg.normals.scale_fmt.frac_bits, QF=cfg.normals.quot_frac, FG=cfg.gain_frac, FT=cfg.term_frac,
             FO=cfg.out_frac, OUT_BITS=cfg.out_bits, TERM_ROUND=ROUND_CODE[cfg.term_round.name],
             OUT_ROUND=ROUND_CODE[cfg.out_round.name])
    return tuple(f"-D{k}={v}" for k, v in sorted(d.items()))


def _launch_gain(ctx, queue, cfg, coef_buf, quot_buf, valid_buf, n, scale, bias, g):
    cl = _cl()
    S, b = fixed.gain_registers(cfg, scale, bias)
    G = fixed.gain_register(cfg, g)
    s8, b8 = np.zeros(8, np.int64), np.zeros(8, np.int32)
    s8[:6], b8[:6] = S, b
    out_buf = cl.Buffer(ctx, cl.mem_flags.WRITE_ONLY, 8 * 6 * n)
    sat = np.zeros(1, np.int32)
    sat_buf = cl.Buffer(ctx, cl.mem_flags.READ_WRITE | cl.mem_flags.COPY_HOST_PTR, hostbuf=sat)
    k = _kernel(ctx, "ptm_gain.cl", "gain", gain_options(cfg))
    k(queue, (n,), None, coef_buf, quot_buf, valid_buf, s8.view(cl.cltypes.long8)[0], b8.view(cl.cltypes.int8)[0],
      np.int64(G), out_buf, sat_buf, np.int32(n))
    out = np.empty((6, n), np.int64)
    cl.enqueue_copy(queue, out, out_buf)
    cl.enqueue_copy(queue, sat, sat_buf)
    queue.finish()
    return out.T.copy(), int(sat[0])


def gain_kernel(cfg: fixed.GainConfig, coeffs: np.ndarray, quot: np.ndarray, valid: np.ndarray, scale, bias, g,
                context=None) -> fixed.GainResult:
    """The gain kernel alone on given inputs (k, 6) bytes, (k, 2) quotients, (k,) valid (golden sets,
    tests): the same as `rtl_model.gain.run_gain` untraced."""
    cl = _cl()
    ctx = context or get_context()
    queue = cl.CommandQueue(ctx)
    c = np.ascontiguousarray(np.asarray(coeffs, np.uint8).reshape(-1, 6).T)
    n = c.shape[1]
    mf = cl.mem_flags

    def up(a):
        return cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=np.ascontiguousarray(a))

    qt = np.asarray(quot, np.int64).reshape(-1, 2)
    ok = np.asarray(valid).reshape(-1).astype(np.uint8)
    out, sat = _launch_gain(ctx, queue, cfg, up(c), up(qt.T.astype(np.int32)), up(ok), n, scale, bias, g)
    return fixed.GainResult(out, {}, {"out": sat, "invalid": int(np.count_nonzero(ok == 0))})


def run_gain(p: ptm.Ptm, cfg: fixed.GainConfig, g: float, context=None) -> tuple[fixed.GainResult, nfixed.NormalsResult]:
    """An LRGB PTM through the normals kernel (its quotients kept on the device) and the gain kernel:
    (the gain result, (H, W, 6) words; the normals result with its valid map)."""
    cl = _cl()
    nfixed.registers(cfg.normals, p.scale, p.bias)
    fixed.gain_registers(cfg, p.scale, p.bias)
    fixed.gain_register(cfg, g)  # every refusal before anything is uploaded
    ctx = context or get_context()
    queue = cl.CommandQueue(ctx)
    n = p.width * p.height
    mf = cl.mem_flags
    coef_buf = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=np.ascontiguousarray(p.coeffs.reshape(n, 6).T))
    quot_buf = cl.Buffer(ctx, mf.READ_WRITE, 12 * n)  # u0, v0, z (the gain kernel reads the first two)
    valid_buf = cl.Buffer(ctx, mf.READ_WRITE, n)
    out_n = cl.Buffer(ctx, mf.WRITE_ONLY, 3 * n)
    nsat = np.zeros(1, np.int32)
    nsat_buf = cl.Buffer(ctx, mf.READ_WRITE | mf.COPY_HOST_PTR, hostbuf=nsat)
    ncfg = cfg.normals
    S, b = nfixed.registers(ncfg, p.scale, p.bias)
    table = nfixed.sqrt_table(ncfg).astype(np.int64) if ncfg.sqrt == "table" else np.zeros(1, np.int64)
    table_buf = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=table)
    s8, b8 = np.zeros(8, np.int64), np.zeros(8, np.int32)
    s8[:5], b8[:5] = S, b
    k = _kernel(ctx, "ptm_normals.cl", "normals", normals_options(ncfg) + ("-DQUOT_OUT=1",))
    k(queue, (n,), None, coef_buf, s8.view(cl.cltypes.long8)[0], b8.view(cl.cltypes.int8)[0], table_buf, out_n,
      valid_buf, nsat_buf, np.int32(n), quot_buf)
    out, sat = _launch_gain(ctx, queue, cfg, coef_buf, quot_buf, valid_buf, n, p.scale, p.bias, g)
    valid = np.empty(n, np.uint8)
    cl.enqueue_copy(queue, valid, valid_buf)
    cl.enqueue_copy(queue, nsat, nsat_buf)
    queue.finish()
    h, w = p.height, p.width
    v = valid.reshape(h, w).astype(bool)
    res = fixed.GainResult(out.reshape(h, w, 6), {}, {"out": sat, "invalid": int(np.count_nonzero(~v))})
    return res, nfixed.NormalsResult(np.zeros((h, w, 3), np.uint8), v, {},
                                     {"quot": int(nsat[0]), "invalid": int(np.count_nonzero(~v))})
