"""The specular unit's OpenCL kernel (ptm_specular.cl); bit-exact with rtl_model.specular.run_specular."""

from __future__ import annotations

import numpy as np

import ptm
from rtl_model import StageResult
from rtl_model import specular as fixed

from ._host import Session
from ._normals import NormalsSession
from ._session import DeviceSession, cl
from rtl_model.arch._base import ROUND_CODE

__all__ = ["specular_options", "run_specular", "SpecularSession", "run_specular_ptm"]


def specular_options(cfg: fixed.SpecularConfig, fr: fixed.SpecularFrame) -> tuple[str, ...]:
    """Build options for a config and a frame: squaring builds one kernel per integer exponent (NEXP)."""
    d = dict(QF=cfg.normals.quot_frac, HALF_FRAC=cfg.half_frac, DOT_FRAC=cfg.dot_frac, TABLE_BITS=cfg.table_bits,
             POW_FRAC=cfg.pow_frac, COEF_FRAC=cfg.coef_frac, DOT_ROUND=ROUND_CODE[cfg.dot_round.name],
             POW_ROUND=ROUND_CODE[cfg.pow_round.name], POWER_TABLE=int(cfg.power == "table"),
             NEXP=int(fr.n) if cfg.power == "squaring" else 0)
    return tuple(f"-D{k}={v}" for k, v in sorted(d.items()))


def _events(ev: np.ndarray, valid: np.ndarray) -> dict:
    """The unit's counts from its per-texel event bytes (bit 0: N.H saturated; bits 1-2: output bytes)."""
    return {"ndoth": int(np.count_nonzero(ev & 1)), "out": int((ev >> 1).sum(dtype=np.int64)),
            "invalid": int(np.count_nonzero(~valid))}


class _SpecularUnit(DeviceSession):
    """The unit's buffers on a session: the normals' planes (u0, v0, z) and valid bytes, the diffuse
    planes in; three output planes and an event byte per texel out; each frame's power table."""

    def _unit_buffers(self) -> None:
        self.quot_buf = self.buffer(12 * self.n)
        self.valid_buf = self.buffer(self.n)
        self.spec_buf = self.buffer(3 * self.n, "w")
        self.ev_buf = self.buffer(self.n)  # an event byte per texel
        self._tables: dict = {}

    def launch_unit(self, cfg: fixed.SpecularConfig, fr: fixed.SpecularFrame, diffuse_buf) -> None:
        key = fr.n if fr.table is not None else None
        if key not in self._tables:
            self._tables[key] = self.upload((fr.table if fr.table is not None else np.zeros(1)).astype(np.int64))
        h = np.zeros(4, np.int64)
        h[:3] = fr.half
        kern = self.kernel("ptm_specular.cl", "specular", specular_options(cfg, fr))
        kern(self.queue, (self.n,), None, self.quot_buf, self.valid_buf, diffuse_buf, h.view(cl().cltypes.long4)[0],
             np.int64(fr.kd), np.int64(fr.ks), self._tables[key], self.spec_buf, self.ev_buf, np.int32(self.n))

    def read_unit(self, fr: fixed.SpecularFrame, valid: np.ndarray) -> StageResult:
        out = self.read_image(self.spec_buf)
        events = self.read(self.ev_buf, self.n, np.uint8)
        return StageResult(out.reshape(valid.shape + (3,)), _events(events, valid.reshape(-1)), {}, {"frame": fr})


def run_specular(cfg: fixed.SpecularConfig, quot, z, valid, diffuse, light, kd: float, ks: float, n: float,
                 context=None) -> StageResult:
    """The unit on given inputs (the normals' raw quot (..., 2), z (...), valid (...), diffuse bytes (..., 3)),
    one frame: as `rtl_model.specular.run_specular` untraced."""
    fr = fixed.specular_frame(cfg, light, kd, ks, n)  # refused as the model refuses
    ok = np.asarray(valid).astype(bool)
    q = np.asarray(quot).reshape(-1, 2)
    s = _SpecularUnit(None, context, n=q.shape[0])
    s._unit_buffers()
    s.write(s.quot_buf, np.stack([q[:, 0], q[:, 1], np.asarray(z).reshape(-1)]).astype(np.int32))
    s.write(s.valid_buf, ok.reshape(-1).astype(np.uint8))
    s.launch_unit(cfg, fr, s.upload(np.asarray(diffuse).reshape(-1, 3).T.astype(np.uint8)))
    return s.read_unit(fr, ok)


class SpecularSession(_SpecularUnit):
    """An LRGB PTM resident on the device for the specular chain: an evaluation `Session` (the diffuse bytes
    stay in its output buffer), the normals datapath's u0, v0, z and valid map (computed once: they do not
    depend on the light), and the unit per frame, all on one queue."""

    def __init__(self, p: ptm.Ptm, cfg: fixed.SpecularConfig, datapath, context=None):
        super().__init__(p, context)
        self.cfg, self.datapath = cfg, datapath
        self.session = Session(p, share=self)
        self.normals = NormalsSession(p, share=self, coef_buf=self.session.coef_buf)
        self._unit_buffers()
        self.quot_saturations = self.normals.launch_quotients(cfg.normals, self.quot_buf, self.valid_buf)
        self.valid = self.read(self.valid_buf, self.shape, np.uint8).astype(bool)

    def launch(self, light, kd: float, ks: float, n: float, unit_only: bool = False) -> None:
        """Enqueue one frame: the evaluation datapath's image, then the unit on it; with ``unit_only``
        the unit alone, on the image an earlier frame left (`bench --explain specular` times it so)."""
        fr = fixed.specular_frame(self.cfg, light, kd, ks, n)
        if not unit_only:
            self.session.launch(light, self.datapath, count_events=False)
        self.launch_unit(self.cfg, fr, self.session.out_buf)

    def launch_copy(self, unit_only: bool = False) -> None:
        """The roofline probe of a frame: the evaluation datapath's bytes and then the unit's (16 read, 4
        written per texel) moved, no arithmetic; with ``unit_only`` the unit's alone."""
        if not unit_only:
            self.session.launch_copy()
        k = self.kernel("ptm_copy.cl", "copy_specular")
        k(self.queue, (self.n,), None, self.quot_buf, self.valid_buf, self.session.out_buf, self.spec_buf, self.ev_buf,
          np.int32(self.n))

    def run(self, light, kd: float, ks: float, n: float) -> StageResult:
        """As `rtl_model.specular.SPECULAR.run_ptm`: the image, ``valid`` the normals' map, ``carry["diffuse"]``
        the evaluation datapath's image."""
        self.launch(light, kd, ks, n)
        r = self.read_unit(fixed.specular_frame(self.cfg, light, kd, ks, n), self.valid)
        return StageResult(r.out, r.events, {}, r.registers, self.valid, {"diffuse": self.session.read_image()})


def run_specular_ptm(cfg: fixed.SpecularConfig, p: ptm.Ptm, light, kd: float, ks: float, n: float, datapath,
                     context=None) -> StageResult:
    """The chain on an LRGB PTM under one light (`SPECULAR.run_ptm`'s refusals first)."""
    lu, lv = fixed.chain_light(cfg, p, light, kd, ks, n)
    return SpecularSession(p, cfg, datapath, context).run((lu, lv), kd, ks, n)
