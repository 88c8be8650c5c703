"""The diffuse-gain stage's OpenCL kernel (ptm_gain.cl), after the normals kernel's quotients
(ptm_normals.cl built with QUOT_OUT); bit-exact with rtl_model.gain.run_gain."""

from __future__ import annotations

import numpy as np

import ptm
from rtl_model import StageResult
from rtl_model import gain as fixed
from rtl_model import normals as nfixed
from rtl_model.arch._base import ROUND_CODE

from ._normals import NormalsSession
from ._session import DeviceSession, cl

__all__ = ["gain_options", "run_gain", "GainSession", "run_gain_ptm"]


def gain_options(cfg: fixed.GainConfig) -> tuple[str, ...]:
    d = dict(SF=cfg.normals.scale_fmt.frac_bits, QF=cfg.normals.quot_frac, FG=cfg.gain_frac, FT=cfg.term_frac,
             FO=cfg.out_frac, OUT_BITS=cfg.out_bits, TERM_ROUND=ROUND_CODE[cfg.term_round.name],
             OUT_ROUND=ROUND_CODE[cfg.out_round.name])
    return tuple(f"-D{k}={v}" for k, v in sorted(d.items()))


class _GainUnit(DeviceSession):
    """The gain kernel's buffers on a session: coefficient planes, quotients (three int planes: u0, v0,
    z), valid bytes in; words and a saturation count per texel out."""

    def _unit_buffers(self, coef_buf=None) -> None:
        self.coef_buf = self.coefficient_planes() if coef_buf is None else coef_buf
        self.quot_buf = self.buffer(12 * self.n)
        self.valid_buf = self.buffer(self.n)
        self.out_buf = self.buffer(8 * 6 * self.n, "w")
        self.sat_buf = self.buffer(self.n)  # saturated words per texel

    def launch_gain(self, cfg: fixed.GainConfig, scale, bias, g: float) -> None:
        S, b = fixed.gain_registers(cfg, scale, bias)
        G = fixed.gain_register(cfg, g)
        s8, b8 = np.zeros(8, np.int64), np.zeros(8, np.int32)
        s8[:6], b8[:6] = S, b
        types = cl().cltypes
        self.launch_by_8("ptm_gain.cl", "gain", gain_options(cfg), self.coef_buf, self.quot_buf, self.valid_buf,
                         s8.view(types.long8)[0], b8.view(types.int8)[0], np.int64(G), self.out_buf, self.sat_buf,
                         np.int32(self.n))

    def read_gain(self, cfg: fixed.GainConfig, scale, bias, g: float, valid: np.ndarray) -> StageResult:
        out = self.read(self.out_buf, (6, self.n), np.int64).T
        sat = int(self.read(self.sat_buf, self.n, np.uint8).sum(dtype=np.int64))
        S, b = fixed.gain_registers(cfg, scale, bias)
        return StageResult(out.reshape(valid.shape + (6,)).copy(), {"out": sat, "invalid": int(np.count_nonzero(~valid))},
                           {}, {"scale": S, "bias": b, "gain": fixed.gain_register(cfg, g)})


def run_gain(cfg: fixed.GainConfig, coeffs, quot, valid, scale, bias, g, context=None) -> StageResult:
    """The gain kernel alone on given inputs (k, 6) bytes, (k, 2) quotients, (k,) valid (golden sets,
    tests): as `rtl_model.gain.run_gain` untraced."""
    fixed.gain_registers(cfg, scale, bias)
    fixed.gain_register(cfg, g)  # refused before anything is uploaded
    c = np.asarray(coeffs, np.uint8).reshape(-1, 6)
    ok = np.asarray(valid).reshape(-1).astype(bool)
    s = _GainUnit(None, context, n=c.shape[0])
    s._unit_buffers(s.upload(c.T))
    q = np.asarray(quot, np.int64).reshape(-1, 2)
    s.write(s.quot_buf, np.concatenate([q.T, np.zeros((1, s.n), np.int64)]).astype(np.int32))
    s.write(s.valid_buf, ok.astype(np.uint8))
    s.launch_gain(cfg, scale, bias, g)
    return s.read_gain(cfg, scale, bias, g, ok)


class GainSession(_GainUnit):
    """An LRGB PTM resident on the device with its normals datapath's quotients and valid map, computed once
    (they do not depend on g); the gain stage per frame."""

    def __init__(self, p: ptm.Ptm, cfg: fixed.GainConfig, context=None):
        nfixed.registers(cfg.normals, p.scale, p.bias)
        fixed.gain_registers(cfg, p.scale, p.bias)  # every refusal before anything is uploaded
        super().__init__(p, context)
        self.cfg = cfg
        self.normals = NormalsSession(p, share=self)
        self._unit_buffers(self.normals.coef_buf)
        self.quot_saturations = self.normals.launch_quotients(cfg.normals, self.quot_buf, self.valid_buf)
        self.valid = self.read(self.valid_buf, self.shape, np.uint8).astype(bool)

    def launch(self, g: float) -> None:
        self.launch_gain(self.cfg, self.ptm.scale, self.ptm.bias, g)

    def launch_copy(self) -> None:
        """The roofline probe: the stage's bytes moved (15 read, 49 written per texel), no arithmetic."""
        k = self.kernel("ptm_copy.cl", "copy_gain")
        k(self.queue, (self.n,), None, self.coef_buf, self.quot_buf, self.valid_buf, self.out_buf, self.sat_buf,
          np.int32(self.n))

    def run(self, g: float) -> StageResult:
        """As `rtl_model.gain.GAIN.run_ptm`: the (H, W, 6) words, ``valid`` the normals datapath's map,
        events both stages' ("quot": the normals' saturated quotients)."""
        self.launch(g)
        r = self.read_gain(self.cfg, self.ptm.scale, self.ptm.bias, g, self.valid)
        return StageResult(r.out, dict(r.events, quot=self.quot_saturations), {}, r.registers, self.valid)


def run_gain_ptm(cfg: fixed.GainConfig, p: ptm.Ptm, g: float, context=None) -> StageResult:
    """An LRGB PTM through the normals kernel and the gain kernel (`GAIN.run_ptm`'s refusals first)."""
    if p.kind != "LRGB":
        raise ptm.PtmError("the gain stage transforms an LRGB PTM's luminance coefficients", field="kind")
    fixed.gain_register(cfg, g)
    return GainSession(p, cfg, context).run(g)
