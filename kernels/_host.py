"""The evaluation datapaths' host side: a PTM resident on the device, evaluated under any light and
config (`Session`), and the comparison with the model."""

from __future__ import annotations

import time

import numpy as np

import ptm
import rtl_model
from rtl_model import ConfigError, DatapathConfig

from ._build import (STATS_WG, STUDY_BLOCK, STUDY_NSTAT, WG_SIZE, build_options, event_names, event_slots, frame_args,
                     frame_params)
from ._session import DeviceSession, cl, enqueue

__all__ = ["RESIDENT_LIGHT", "Session", "compare", "evaluate"]

#: Pass as the light to launch vlsi-texel on the light maps `Session.upload_light` made resident.
RESIDENT_LIGHT = object()


class Session(DeviceSession):
    """A PTM resident on the device, evaluated under any light and config.

    Coefficients are uploaded once as planes (NPOLY x 6 planes of H*W bytes),
    colour as three planes, as a texture stays resident in a viewer;
    ``upload_seconds`` records what that took. The output is planar on the
    device too (measured: interleaved RGB stores ran at a third of the
    speed); it is interleaved into an (H, W, 3) image only when read back.
    """

    def __init__(self, p: ptm.Ptm, context=None, extra_options: tuple[str, ...] = (), share: DeviceSession | None = None):
        super().__init__(p, context, share=share)
        # e.g. ("-cl-opt-disable",) for Oclgrind, whose interpreter lacks some LLVM intrinsics
        self.extra_options = tuple(extra_options)
        start = time.perf_counter()
        self.coef_buf = self.coefficient_planes(3 if p.kind == "RGB" else 1)
        self.rgb_buf = self.upload(np.zeros((3, self.n), np.uint8) if p.rgb is None else p.rgb.reshape(self.n, 3).T)
        self.out_buf = self.buffer(3 * self.n)  # read and write: the specular unit reads it as its diffuse input
        self.ev_buf = None  # event counters, sized per architecture at launch
        self.light_buf = None
        self._resident_light = None  # (light_fmt, saturations) of the maps in light_buf
        self.global_size = -(-self.n // WG_SIZE) * WG_SIZE
        self.queue.finish()
        self.upload_seconds = time.perf_counter() - start

    # -- integer datapaths ------------------------------------------------------
    def launch(self, light, cfg: DatapathConfig, count_events: bool = True, debug=None) -> dict:
        """Enqueue one evaluation (without reading back); return the host-side events.

        ``count_events`` builds the variant that counts overflow events per stage
        (read back by `run`); without it the kernel computes the image only.
        ``debug``: a device buffer of int64 (one per texel and polynomial) that
        receives the luminance wire, for mismatch reports."""
        p = self.ptm
        lu, lv, per_texel = (None, None, True) if light is RESIDENT_LIGHT else ptm.parse_light(p, light)
        host_events = {}
        if light is RESIDENT_LIGHT:
            if not cfg.texel_light:
                raise ConfigError(f"{cfg.name} is a frame-light datapath: resident light maps are for vlsi-texel")
            if self._resident_light is None or self._resident_light[0] != cfg.light_fmt:
                raise ConfigError("no light maps resident for this light_fmt: call upload_light first")
            # The per-PTM registers (biases, scale register): the light maps are already on the device.
            consts = rtl_model.architecture(cfg).prepare(cfg, p.scale, p.bias, 0.0, 0.0, False, (1, 1))
            host_events["light"] = self._resident_light[1]
        else:
            consts = rtl_model.prepare(cfg, p, (lu, lv))
            if cfg.texel_light:
                host_events["light"] = self._upload_light_maps(cfg, consts)
            else:
                host_events["weights"] = consts.weight_saturations
        self._enqueue_eval(cfg, consts, count_events, debug)
        return host_events

    def _eval_build(self, cfg: DatapathConfig, all_consts, count_events: bool = False, debug=None) -> tuple:
        """eval_ptm's build for frames whose constants are ``all_consts``: (kernel, texels per work-item)."""
        # Several texels per work-item where the header evaluates them as vectors (image-only LRGB builds).
        vt = rtl_model.architecture(cfg).image_vector_texels
        vt = vt if not count_events and debug is None and self.ptm.kind != "RGB" else 1
        options = build_options(cfg, self.ptm.kind == "RGB", all_consts) + (("-DCOUNT_EVENTS=1",) if count_events else ()) \
            + (("-DDEBUG_LUM=1",) if debug is not None else ()) + ((f"-DVECTOR_TEXELS={vt}",) if vt > 1 else ())
        return self.kernel("ptm_eval.cl", "eval_ptm", options + self.extra_options), vt

    def _enqueue_eval(self, cfg: DatapathConfig, consts, count_events: bool = False, debug=None, build=None) -> None:
        """eval_ptm under frame constants already made (`launch`, `study`), into ``out_buf``; ``build``: an
        `_eval_build` made for several frames at once."""
        p = self.ptm
        kern, vt = build or self._eval_build(cfg, [consts], count_events, debug)
        fp = frame_params(cfg, p, consts)
        if cfg.texel_light:
            args = (self.coef_buf, self.rgb_buf, self.light_buf, self.out_buf)
        else:
            args = (self.coef_buf, self.rgb_buf, self.out_buf)
        fargs = frame_args(fp)
        n_ev = self._event_buffer(cfg)
        if count_events:  # the image-only build never touches the counters
            # Zeroed by a copy, not clEnqueueFillBuffer, which Oclgrind does not count as initialising.
            self.write(self.ev_buf, np.zeros(n_ev, np.int32))
        grid = ((self.global_size,), (WG_SIZE,)) if count_events else ((-(-self.n // vt),), None)
        kern(self.queue, *grid, *args, *fargs, np.int32(self.n), self.ev_buf,
             *(() if debug is None else (debug,)))

    def _event_buffer(self, cfg: DatapathConfig) -> int:
        """The event counters' buffer, large enough for ``cfg``'s slots (made or grown here); its slots."""
        n_ev = event_slots(cfg)
        if self.ev_buf is None or self.ev_buf.size < 4 * n_ev:
            self.ev_buf = self.buffer(4 * n_ev)
        return n_ev

    def upload_light(self, cfg: DatapathConfig, light) -> int:
        """Quantise per-texel light maps to ``cfg.light_fmt`` and make them resident, so frames can
        launch with `RESIDENT_LIGHT` without sending them again; returns the saturated values."""
        return self._upload_light_maps(cfg, rtl_model.prepare(cfg, self.ptm, light))

    def _upload_light_maps(self, cfg: DatapathConfig, regs: rtl_model.TexelRegisters) -> int:
        planes = np.stack([regs.lu.reshape(-1), regs.lv.reshape(-1)]).astype(np.int32)
        if self.light_buf is None:
            self.light_buf = self.buffer(planes.nbytes, "r")
        self.write(self.light_buf, planes)
        self._resident_light = (cfg.light_fmt, regs.light_saturations)
        return regs.light_saturations

    def run(self, light, cfg: DatapathConfig) -> tuple[np.ndarray, dict]:
        """The uint8 (H, W, 3) image and the overflow events per stage."""
        events = self.launch(light, cfg)
        dev_events = self.read(self.ev_buf, event_slots(cfg), np.int32)
        out = self.read_image()
        events.update({name: int(v) for name, v in zip(event_names(cfg), dev_events) if v})
        return out, events

    def read_image(self, buf=None) -> np.ndarray:
        """The last evaluation's planar output (or ``buf``'s) as an (H, W, 3) image."""
        return super().read_image(self.out_buf if buf is None else buf)

    def evaluate(self, light, cfg: DatapathConfig, count_events: bool = True) -> np.ndarray:
        """The uint8 (H, W, 3) image, from the counting build or (``count_events=False``) from
        the image-only build that the benchmark times: two programs, both checked against
        rtl_model in the tests."""
        if count_events:
            return self.run(light, cfg)[0]
        self.launch(light, cfg, count_events=False)
        return self.read_image()

    def luminance(self, light, cfg: DatapathConfig) -> np.ndarray:
        """The kernel's luminance wire: (H, W) for LRGB, (H, W, 3) for RGB PTMs (debug build)."""
        polys = 3 if self.ptm.kind == "RGB" else 1
        dbg = self.buffer(8 * self.n * polys, "w")
        self.launch(light, cfg, count_events=False, debug=dbg)
        lum = self.read(dbg, self.n * polys, np.int64)
        shape = (self.ptm.height, self.ptm.width) + ((3,) if polys == 3 else ())
        return lum.reshape(shape)

    # -- float32 shader path and roofline probe --------------------------------------
    def launch_float(self, light) -> None:
        """The float32 shader path. The frame's uniforms are set up as a viewer sets them on the
        CPU: the light terms in float64 from the float32 light, w_k = scale_k * m_k and
        k = sum bias_k w_k, each rounded once to float32."""
        lu, lv, per_texel = ptm.parse_light(self.ptm, light)
        if per_texel:
            raise ConfigError("the float32 kernel takes a frame light")
        lu64, lv64 = float(np.float32(lu)), float(np.float32(lv))
        terms = np.array([lu64 * lu64, lv64 * lv64, lu64 * lv64, lu64, lv64, 1.0])
        weights = self.ptm.scale * terms
        uniforms = np.zeros(8, np.float32)
        uniforms[:6] = weights
        uniforms[6] = float(np.dot(self.ptm.bias.astype(np.float64), weights))
        kern = self.kernel("ptm_float.cl", "eval_float", (f"-DPTM_RGB={int(self.ptm.kind == 'RGB')}",) + self.extra_options)
        kern(self.queue, (self.n,), None, self.coef_buf, self.rgb_buf, self.out_buf,
             uniforms.view(cl().cltypes.float8)[0], np.int32(self.n))

    def evaluate_float(self, light) -> np.ndarray:
        self.launch_float(light)
        return self.read_image()

    def launch_copy(self, with_light: bool = False) -> None:
        """The roofline probe: the bytes of one frame (and of the light maps) moved, no arithmetic.
        For an RGB PTM the frame is its 18 coefficient planes read and 3 written."""
        if self.ptm.kind == "RGB" and not with_light:
            kern = self.kernel("ptm_copy.cl", "copy_frame_rgb", self.extra_options)
            kern(self.queue, (self.n,), None, self.coef_buf, self.out_buf, np.int32(self.n))
            return
        if not with_light:
            kern = self.kernel("ptm_copy.cl", "copy_frame", self.extra_options)
            kern(self.queue, (self.n,), None, self.coef_buf, self.rgb_buf, self.out_buf, np.int32(self.n))
            return
        if self.light_buf is None:
            self.light_buf = self.upload(np.zeros(2 * self.n, np.int32))
        kern = self.kernel("ptm_copy.cl", "copy_frame_texel", self.extra_options)
        kern(self.queue, (self.n,), None, self.coef_buf, self.rgb_buf, self.light_buf, self.out_buf, np.int32(self.n))

    # -- fused study kernel ----------------------------------------------------------
    def study(self, cfg: DatapathConfig, lights) -> list[rtl_model.ErrorStats]:
        """Error statistics of ``cfg`` against the canonical reference, one per frame light, no image
        read back: a frame-light datapath by `_study_by_image`, vlsi-texel (its light quantised per texel)
        by the fused kernel ptm_study.cl, all lights in one launch."""
        p = self.ptm
        lights = [tuple(float(v) for v in light) for light in lights]
        all_consts = []
        for lu, lv in lights:
            ptm.parse_light(p, (lu, lv))
            all_consts.append(rtl_model.architecture(cfg).prepare(cfg, p.scale, p.bias, lu, lv, False, (1, 1)))
        if not cfg.texel_light:
            return self._study_by_image(cfg, lights, all_consts)
        frames = np.zeros((len(lights), 24), np.int64)
        for j, consts in enumerate(all_consts):
            frames[j] = frame_params(cfg, p, consts)
            frames[j, 0], frames[j, 1] = int(consts.lu[0, 0]), int(consts.lv[0, 0])  # the light, in fa.s0, fa.s1
        sb = np.concatenate([p.scale, p.bias.astype(np.float64)])
        bufs = [self.upload(a) for a in (frames, np.array(lights, np.float64), sb)]
        nblocks = -(-self.n // STUDY_BLOCK)
        shape = (len(lights), nblocks, STUDY_NSTAT)
        part_buf = self.buffer(8 * int(np.prod(shape)), "w")
        options = build_options(cfg, p.kind == "RGB", all_consts) + self.extra_options
        kern = self.kernel("ptm_study.cl", "study", options)
        kern(self.queue, (nblocks, len(lights)), None, self.coef_buf, self.rgb_buf, *bufs, np.int32(self.n), part_buf)
        partial = self.read(part_buf, shape, np.int64)
        return [_stats(3 * self.n, partial[j]) for j in range(len(lights))]

    def _study_by_image(self, cfg: DatapathConfig, lights, all_consts) -> list[rtl_model.ErrorStats]:
        """`study` for a frame-light datapath: per light, eval_ptm's image (the fast, vectorised build) and
        then the statistics kernel (ptm_stats.cl, 8 texels per work-item) against the float64 reference, on
        one queue; the fused kernel ran scalar (docs/kernels.md)."""
        p = self.ptm
        groups = -(-self.n // (8 * STATS_WG))
        partial_buf = self.buffer(8 * len(lights) * groups * STUDY_NSTAT, "w")
        double8 = cl().cltypes.double8
        sc, bi = (np.concatenate([np.asarray(v, np.float64), np.zeros(2)]).view(double8)[0] for v in (p.scale, p.bias))
        stats = self.kernel("ptm_stats.cl", "study_stats", (f"-DHIST_HALF={rtl_model.HIST_HALF}", f"-DWG={STATS_WG}",
                                                            f"-DPTM_RGB={int(p.kind == 'RGB')}") + self.extra_options)
        # One program valid for every light (as the fused kernel's), its arguments set once; per light only
        # the frame constants and the light change (set_arg and a bare `enqueue`: pyopencl's call sets every
        # argument again, which was most of a sweep task's host time).
        evaluate, vt = self._eval_build(cfg, all_consts)
        self._event_buffer(cfg)
        evaluate.set_args(self.coef_buf, self.rgb_buf, self.out_buf, *frame_args(np.zeros(24, np.int64)),
                          np.int32(self.n), self.ev_buf)
        stats.set_args(self.coef_buf, self.rgb_buf, self.out_buf, np.float64(0), np.float64(0), sc, bi,
                       np.int32(self.n), np.int32(0), partial_buf)
        for j, ((lu, lv), consts) in enumerate(zip(lights, all_consts)):
            for k, arg in enumerate(frame_args(frame_params(cfg, p, consts))):
                evaluate.set_arg(3 + k, arg)
            enqueue(self.queue, evaluate, (-(-self.n // vt),), None)
            stats.set_arg(3, np.float64(lu))
            stats.set_arg(4, np.float64(lv))
            stats.set_arg(8, np.int32(j))
            enqueue(self.queue, stats, (groups * STATS_WG,), (STATS_WG,))
        partial = self.read(partial_buf, (len(lights), groups, STUDY_NSTAT), np.int64)
        return [_stats(3 * self.n, partial[j]) for j in range(len(lights))]


def _stats(values: int, t: np.ndarray) -> rtl_model.ErrorStats:
    """A light's statistics from its groups' partial sums (rows of max, sum, sum of squares, exact, bins)."""
    return rtl_model.ErrorStats(values, int(t[:, 0].max()), int(t[:, 1].sum()), int(t[:, 2].sum()), int(t[:, 3].sum()),
                                tuple(int(v) for v in t[:, 4:].sum(axis=0)))


def compare(session: Session, light, cfg: DatapathConfig) -> str | None:
    """None if the kernel equals rtl_model bit for bit (image and events), else a report
    naming the first differing texel and the first stage at which it differs."""
    p = session.ptm
    img, events = session.run(light, cfg)
    _, ev = rtl_model.evaluate(p, light, cfg, trace=True)
    model_events = {k: v for k, v in ev.events.items() if v}
    kernel_events = {k: v for k, v in events.items() if v}
    if np.array_equal(img, ev.image):
        if kernel_events != model_events:
            return f"{cfg.name}: images equal but overflow events differ: kernel {kernel_events}, model {model_events}"
        return None
    y, x = (int(v) for v in np.argwhere(np.any(img != ev.image, axis=-1))[0])
    lum_name = rtl_model.architecture(cfg).lum_stage
    k_lum = session.luminance(light, cfg)[y, x]
    m_lum = ev.stages[lum_name][y, x]
    if not np.array_equal(k_lum, m_lum):
        return (f"{cfg.name}: first mismatch at texel (row {y}, column {x}), stage {lum_name}: kernel "
                f"{np.asarray(k_lum).tolist()}, model {np.asarray(m_lum).tolist()}")
    return (f"{cfg.name}: first mismatch at texel (row {y}, column {x}), stage out: kernel {img[y, x].tolist()}, "
            f"model {ev.image[y, x].tolist()} (luminance {np.asarray(m_lum).tolist()} agrees)")


def evaluate(p: ptm.Ptm, light, cfg: DatapathConfig) -> np.ndarray:
    """Mirror of `rtl_model.evaluate`: the same uint8 (H, W, 3) image, from the OpenCL kernel."""
    return Session(p).evaluate(light, cfg)
