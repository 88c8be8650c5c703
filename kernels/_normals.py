"""The normals datapath's OpenCL kernel (ptm_normals.cl): build options from a NormalsConfig, launch,
read back; bit-exact with rtl_model.normals.run_normals."""

from __future__ import annotations

import numpy as np

import ptm
from rtl_model import StageResult
from rtl_model import normals as fixed
from rtl_model.arch._base import ROUND_CODE

from ._session import DeviceSession, cl

__all__ = ["normals_options", "NormalsSession", "run_normals", "run_normals_ptm"]


def normals_options(cfg: fixed.NormalsConfig) -> tuple[str, ...]:
    d = dict(QUOT_FRAC=cfg.quot_frac, DIV_ROUND=ROUND_CODE[cfg.div_round.name], CHANNELS=cfg.channels,
             SQRT_TABLE=int(cfg.sqrt == "table"),
             SQRT_RND=int(cfg.sqrt_round.name == "RND"), SQRT_TABLE_BITS=cfg.sqrt_table_bits)
    return tuple(f"-D{k}={v}" for k, v in sorted(d.items()))


class NormalsSession(DeviceSession):
    """A PTM's coefficient planes resident on the device (its own, or ``coef_buf`` of the session it
    shares), its normals computed by any config of its kind (channels 1 for LRGB, 3 for RGB)."""

    def __init__(self, p: ptm.Ptm, context=None, share: DeviceSession | None = None, coef_buf=None):
        super().__init__(p, context, share=share)
        self.coef_buf = (self.coefficient_planes(1 if p.kind == "LRGB" else 3) if coef_buf is None else coef_buf)
        self.out_buf = self.buffer(3 * self.n, "w")
        self.valid_buf = self.buffer(self.n)
        self.sat_buf = self.buffer(self.n)  # a flag per texel: quotient saturated
        self._tables: dict = {}

    def _launch(self, cfg: fixed.NormalsConfig, options: tuple[str, ...] = (), *quot_buf) -> None:
        S, b = fixed.registers(cfg, self.ptm.scale, self.ptm.bias)  # refused as the model refuses them
        fixed.check_input(cfg, self.ptm.coeffs, self.ptm.kind)
        b = tuple(cfg.channels * v for v in b)  # channels 3: the bias3 registers
        key = (cfg.quot_frac, cfg.sqrt, cfg.sqrt_table_bits)
        if key not in self._tables:
            self._tables[key] = self.upload(fixed.sqrt_table(cfg).astype(np.int64) if cfg.sqrt == "table"
                                            else np.zeros(1, np.int64))
        s8, b8 = np.zeros(8, np.int64), np.zeros(8, np.int32)
        s8[:5], b8[:5] = S, b
        types = cl().cltypes
        self.launch_by_8("ptm_normals.cl", "normals", normals_options(cfg) + options, self.coef_buf,
                         s8.view(types.long8)[0], b8.view(types.int8)[0], self._tables[key], self.out_buf,
                         self.valid_buf, self.sat_buf, np.int32(self.n), *quot_buf)

    def launch(self, cfg: fixed.NormalsConfig) -> None:
        """Enqueue the kernel (the registers refused as the model refuses them)."""
        self._launch(cfg)

    def launch_quotients(self, cfg: fixed.NormalsConfig, quot_buf, valid_buf=None) -> int:
        """The kernel built with QUOT_OUT: u0, v0 and z into ``quot_buf`` (three int planes), the valid map
        into this session's ``valid_buf`` (and copied to ``valid_buf`` when given); waits, and returns the
        quotient saturations (the diffuse-gain stage's and the specular unit's inputs stay on the device)."""
        self._launch(cfg, ("-DQUOT_OUT=1",), quot_buf)
        if valid_buf is not None:
            cl().enqueue_copy(self.queue, valid_buf, self.valid_buf)
        return int(np.count_nonzero(self.read(self.sat_buf, self.n, np.uint8)))

    def launch_copy(self) -> None:
        """The roofline probe: the kernel's bytes moved (five planes read, five written), no arithmetic."""
        k = self.kernel("ptm_copy.cl", "copy_normals")
        k(self.queue, (self.n,), None, self.coef_buf, self.out_buf, self.valid_buf, self.sat_buf, np.int32(self.n))

    def run(self, cfg: fixed.NormalsConfig, carry: bool = False) -> StageResult:
        """As `rtl_model.normals.run_normals` untraced: out (H, W, 3) uint8, valid (H, W) bool, events
        {"quot", "invalid"}; with ``carry`` the quotients (H, W, 2) and z (H, W) raw."""
        if carry:
            quot_buf = self.buffer(12 * self.n)
            sat = self.launch_quotients(cfg, quot_buf)
        else:
            self.launch(cfg)
        out = self.read_image(self.out_buf)
        v = self.read(self.valid_buf, self.shape, np.uint8).astype(bool)
        if not carry:
            sat = int(np.count_nonzero(self.read(self.sat_buf, self.n, np.uint8)))
        kept = {}
        if carry:
            planes = self.read(quot_buf, (3, self.n), np.int32).astype(np.int64)
            kept = {"quot": planes[:2].T.reshape(self.shape + (2,)), "z": planes[2].reshape(self.shape)}
        return StageResult(out, {"quot": sat, "invalid": int(np.count_nonzero(~v))}, {},
                           {"scale": fixed.registers(cfg, self.ptm.scale, self.ptm.bias)[0]}, v, kept)


def run_normals_ptm(cfg: fixed.NormalsConfig, p: ptm.Ptm, carry: bool = False, context=None) -> StageResult:
    """One PTM, one config: `NormalsSession(p).run(cfg)` (every refusal before anything is uploaded)."""
    fixed.check_input(cfg, p.coeffs, p.kind)
    fixed.registers(cfg, p.scale, p.bias)
    return NormalsSession(p, context).run(cfg, carry)


def run_normals(cfg: fixed.NormalsConfig, coeffs, scale, bias, carry: bool = False, context=None) -> StageResult:
    """The kernel on given inputs, as `rtl_model.normals.run_normals` untraced: coefficient bytes (..., 6)
    (channels 3: (..., 3, 6)) with one scale and bias."""
    c = np.asarray(coeffs, np.uint8)
    fixed.check_input(cfg, c)
    tail = 2 if cfg.channels == 3 else 1
    shape = c.shape[:-tail]
    flat = c.reshape((1, -1) + c.shape[-tail:])
    k = flat.shape[1]
    # the five coefficients' registers; the sixth (unused by the datapath) is any valid value
    p = ptm.Ptm(flat, np.zeros((1, k, 3), np.uint8) if cfg.channels == 1 else None,
                np.array([float(x) for x in list(scale)[:5]] + [1.0]),
                np.array([int(x) for x in list(bias)[:5]] + [0]))
    r = run_normals_ptm(cfg, p, carry, context)

    def back(a):
        return a.reshape(shape + a.shape[2:])

    return StageResult(back(r.out), r.events, {}, r.registers, back(r.valid), {k_: back(v) for k_, v in r.carry.items()})
