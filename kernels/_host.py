"""Host side: device choice, program cache, resident PTMs, launches."""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

import ptm
import rtl_model
from rtl_model import ConfigError, DatapathConfig

from ._build import STUDY_BLOCK, STUDY_NSTAT, WG_SIZE, build_options, event_names, event_slots, frame_params

__all__ = ["KernelError", "RESIDENT_LIGHT", "get_context", "Session", "compare", "evaluate", "KERNEL_DIR"]

KERNEL_DIR = Path(__file__).resolve().parent
_INSTALL_HINT = ("install PoCL's CPU driver with the project's dependency: pip install 'pyopencl[pocl]' "
                 "(make test does this)")


class KernelError(ptm.PtmError):
    """No usable OpenCL device, or a build failure; the message says what to do."""


#: Pass as the light to launch vlsi-texel on the light maps `Session.upload_light` made resident.
RESIDENT_LIGHT = object()
_CONTEXT = None
_PROGRAMS: dict = {}


def _cl():
    try:
        import pyopencl as cl
    except ImportError as e:
        raise KernelError(f"pyopencl is not installed ({e}); {_INSTALL_HINT}") from None
    return cl


def get_context():
    """The OpenCL context: ``PYOPENCL_CTX`` if set, else the first PoCL CPU device."""
    global _CONTEXT
    if _CONTEXT is not None:
        return _CONTEXT
    cl = _cl()
    try:
        platforms = cl.get_platforms()
    except cl.Error as e:
        raise KernelError(f"no OpenCL platform found ({e}); {_INSTALL_HINT}") from None
    if os.environ.get("PYOPENCL_CTX"):
        _CONTEXT = cl.create_some_context(interactive=False)
        return _CONTEXT
    for p in platforms:
        if "Portable Computing Language" in p.name or "pocl" in p.name.lower():
            cpus = [d for d in p.get_devices() if d.type & cl.device_type.CPU]
            if cpus:
                _CONTEXT = cl.Context([cpus[0]])
                return _CONTEXT
    names = ", ".join(p.name for p in platforms) or "none"
    raise KernelError(f"no PoCL CPU device among the OpenCL platforms ({names}); {_INSTALL_HINT}, or choose a "
                      "device with PYOPENCL_CTX")


def _program(ctx, source: str, options: tuple[str, ...]):
    key = (ctx.int_ptr, source, options)
    prog = _PROGRAMS.get(key)
    if prog is None:
        cl = _cl()
        text = (KERNEL_DIR / source).read_text()
        try:
            prog = cl.Program(ctx, text).build(options=list(options) + [f"-I{KERNEL_DIR}"])
        except cl.RuntimeError as e:
            raise KernelError(f"building {source} with {' '.join(options)} failed: {e}") from None
        _PROGRAMS[key] = prog
    return prog


def _kernel(ctx, source: str, name: str, options: tuple[str, ...]):
    prog = _program(ctx, source, options)
    cache = prog.__dict__.setdefault("_ptmsim_kernels", {})
    if name not in cache:
        cache[name] = getattr(prog, name)
    return cache[name]


class Session:
    """A PTM resident on the device, evaluated under any light and config.

    Coefficients are uploaded once as planes (NPOLY x 6 planes of H*W bytes),
    colour as three planes, as a texture stays resident in a viewer;
    ``upload_seconds`` records what that took. The output is planar on the
    device too (measured: interleaved RGB stores ran at a third of the
    speed); it is interleaved into an (H, W, 3) image only when read back.
    """

    def __init__(self, p: ptm.Ptm, context=None, extra_options: tuple[str, ...] = ()):
        cl = _cl()
        self.ptm = p
        # e.g. ("-cl-opt-disable",) for Oclgrind, whose interpreter lacks some LLVM intrinsics
        self.extra_options = tuple(extra_options)
        self.ctx = context or get_context()
        self.queue = cl.CommandQueue(self.ctx)
        self.n = p.height * p.width
        mf = cl.mem_flags
        start = time.perf_counter()
        coef = p.coeffs.reshape(self.n, -1).T  # (NPOLY*6, n): RGB PTMs channel-major
        rgb = np.zeros((3, self.n), np.uint8) if p.rgb is None else p.rgb.reshape(self.n, 3).T
        self.coef_buf = cl.Buffer(self.ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=np.ascontiguousarray(coef))
        self.rgb_buf = cl.Buffer(self.ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=np.ascontiguousarray(rgb))
        self.out_buf = cl.Buffer(self.ctx, mf.WRITE_ONLY, 3 * self.n)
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
        cl = _cl()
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
        # Several texels per work-item where the header evaluates them as vectors (image-only LRGB builds).
        vt = rtl_model.architecture(cfg).image_vector_texels
        vt = vt if not count_events and debug is None and p.kind != "RGB" else 1
        options = build_options(cfg, p.kind == "RGB", [consts]) + (("-DCOUNT_EVENTS=1",) if count_events else ()) \
            + (("-DDEBUG_LUM=1",) if debug is not None else ()) + ((f"-DVECTOR_TEXELS={vt}",) if vt > 1 else ())
        kern = _kernel(self.ctx, "ptm_eval.cl", "eval_ptm", options + self.extra_options)
        fp = frame_params(cfg, p, consts)
        if cfg.texel_light:
            args = (self.coef_buf, self.rgb_buf, self.light_buf, self.out_buf)
        else:
            args = (self.coef_buf, self.rgb_buf, self.out_buf)
        long8 = cl.cltypes.long8
        frame_args = tuple(np.ascontiguousarray(fp[k:k + 8]).view(long8)[0] for k in (0, 8, 16))
        n_ev = event_slots(cfg)
        if self.ev_buf is None or self.ev_buf.size < 4 * n_ev:
            self.ev_buf = cl.Buffer(self.ctx, cl.mem_flags.READ_WRITE, 4 * n_ev)
        # Zeroed by a copy, not clEnqueueFillBuffer, which Oclgrind does not count as initialising.
        cl.enqueue_copy(self.queue, self.ev_buf, np.zeros(n_ev, np.int32))
        grid = ((self.global_size,), (WG_SIZE,)) if count_events else ((-(-self.n // vt),), None)
        kern(self.queue, *grid, *args, *frame_args, np.int32(self.n), self.ev_buf,
             *(() if debug is None else (debug,)))
        return host_events

    def upload_light(self, cfg: DatapathConfig, light) -> int:
        """Quantise per-texel light maps to ``cfg.light_fmt`` and make them resident, so frames can
        launch with `RESIDENT_LIGHT` without sending them again; returns the saturated values."""
        return self._upload_light_maps(cfg, rtl_model.prepare(cfg, self.ptm, light))

    def _upload_light_maps(self, cfg: DatapathConfig, regs: rtl_model.TexelRegisters) -> int:
        cl = _cl()
        planes = np.ascontiguousarray(np.stack([regs.lu.reshape(-1), regs.lv.reshape(-1)]).astype(np.int32))
        if self.light_buf is None:
            self.light_buf = cl.Buffer(self.ctx, cl.mem_flags.READ_ONLY, planes.nbytes)
        cl.enqueue_copy(self.queue, self.light_buf, planes)
        self._resident_light = (cfg.light_fmt, regs.light_saturations)
        return regs.light_saturations

    def run(self, light, cfg: DatapathConfig) -> tuple[np.ndarray, dict]:
        """The uint8 (H, W, 3) image and the overflow events per stage."""
        cl = _cl()
        events = self.launch(light, cfg)
        names = event_names(cfg)
        dev_events = np.empty(event_slots(cfg), np.int32)
        cl.enqueue_copy(self.queue, dev_events, self.ev_buf)
        out = self.read_image()
        events.update({name: int(v) for name, v in zip(names, dev_events) if v})
        return out, events

    def read_image(self) -> np.ndarray:
        """The last evaluation's planar output as an (H, W, 3) image."""
        cl = _cl()
        planar = np.empty((3, self.ptm.height, self.ptm.width), np.uint8)
        cl.enqueue_copy(self.queue, planar, self.out_buf)
        self.queue.finish()
        return np.ascontiguousarray(planar.transpose(1, 2, 0))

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
        cl = _cl()
        polys = 3 if self.ptm.kind == "RGB" else 1
        dbg = cl.Buffer(self.ctx, cl.mem_flags.WRITE_ONLY, 8 * self.n * polys)
        self.launch(light, cfg, count_events=False, debug=dbg)
        lum = np.empty(self.n * polys, np.int64)
        cl.enqueue_copy(self.queue, lum, dbg)
        self.queue.finish()
        shape = (self.ptm.height, self.ptm.width) + ((3,) if polys == 3 else ())
        return lum.reshape(shape)

    # -- float32 shader path and roofline probe --------------------------------------
    def launch_float(self, light) -> None:
        """The float32 shader path. The frame's uniforms are set up as a viewer sets them on the
        CPU: the light terms in float64 from the float32 light, w_k = scale_k * m_k and
        k = sum bias_k w_k, each rounded once to float32."""
        cl = _cl()
        lu, lv, per_texel = ptm.parse_light(self.ptm, light)
        if per_texel:
            raise ConfigError("the float32 kernel takes a frame light")
        lu64, lv64 = float(np.float32(lu)), float(np.float32(lv))
        terms = np.array([lu64 * lu64, lv64 * lv64, lu64 * lv64, lu64, lv64, 1.0])
        weights = self.ptm.scale * terms
        uniforms = np.zeros(8, np.float32)
        uniforms[:6] = weights
        uniforms[6] = float(np.dot(self.ptm.bias.astype(np.float64), weights))
        kern = _kernel(self.ctx, "ptm_float.cl", "eval_float",
                       (f"-DPTM_RGB={int(self.ptm.kind == 'RGB')}",) + self.extra_options)
        kern(self.queue, (self.n,), None, self.coef_buf, self.rgb_buf, self.out_buf,
             uniforms.view(cl.cltypes.float8)[0], np.int32(self.n))

    def evaluate_float(self, light) -> np.ndarray:
        self.launch_float(light)
        return self.read_image()

    def launch_copy(self, with_light: bool = False) -> None:
        """The roofline probe: the bytes of one frame (and of the light maps) moved, no arithmetic.
        For an RGB PTM the frame is its 18 coefficient planes read and 3 written."""
        cl = _cl()
        if self.ptm.kind == "RGB" and not with_light:
            kern = _kernel(self.ctx, "ptm_copy.cl", "copy_frame_rgb", self.extra_options)
            kern(self.queue, (self.n,), None, self.coef_buf, self.out_buf, np.int32(self.n))
            return
        if not with_light:
            kern = _kernel(self.ctx, "ptm_copy.cl", "copy_frame", self.extra_options)
            kern(self.queue, (self.n,), None, self.coef_buf, self.rgb_buf, self.out_buf, np.int32(self.n))
            return
        if self.light_buf is None:
            self.light_buf = cl.Buffer(self.ctx, cl.mem_flags.READ_ONLY | cl.mem_flags.COPY_HOST_PTR,
                                       hostbuf=np.zeros(2 * self.n, np.int32))
        kern = _kernel(self.ctx, "ptm_copy.cl", "copy_frame_texel", self.extra_options)
        kern(self.queue, (self.n,), None, self.coef_buf, self.rgb_buf, self.light_buf, self.out_buf, np.int32(self.n))

    # -- fused study kernel ----------------------------------------------------------
    def study(self, cfg: DatapathConfig, lights) -> list[rtl_model.ErrorStats]:
        """Error statistics of ``cfg`` against the canonical reference, one per frame light,
        all lights in one pass, no image written."""
        cl = _cl()
        p = self.ptm
        lights = [tuple(float(v) for v in light) for light in lights]
        frames = np.zeros((len(lights), 24), np.int64)
        all_consts = []
        for j, (lu, lv) in enumerate(lights):
            ptm.parse_light(p, (lu, lv))
            consts = rtl_model.architecture(cfg).prepare(cfg, p.scale, p.bias, lu, lv, False, (1, 1))
            all_consts.append(consts)
            frames[j] = frame_params(cfg, p, consts)
            if cfg.texel_light:  # the study kernel takes the quantised light in fa.s0, fa.s1
                frames[j, 0], frames[j, 1] = int(consts.lu[0, 0]), int(consts.lv[0, 0])
        sb = np.concatenate([p.scale, p.bias.astype(np.float64)])
        mf = cl.mem_flags
        bufs = [cl.Buffer(self.ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=np.ascontiguousarray(a))
                for a in (frames, np.array(lights, np.float64), sb)]
        nblocks = -(-self.n // STUDY_BLOCK)
        partial = np.empty((len(lights), nblocks, STUDY_NSTAT), np.int64)
        part_buf = cl.Buffer(self.ctx, mf.WRITE_ONLY, partial.nbytes)
        options = build_options(cfg, p.kind == "RGB", all_consts) + self.extra_options
        kern = _kernel(self.ctx, "ptm_study.cl", "study", options)
        kern(self.queue, (nblocks, len(lights)), None, self.coef_buf, self.rgb_buf, *bufs, np.int32(self.n), part_buf)
        cl.enqueue_copy(self.queue, partial, part_buf)
        self.queue.finish()
        out = []
        for j in range(len(lights)):
            t = partial[j]
            out.append(rtl_model.ErrorStats(3 * self.n, int(t[:, 0].max()), int(t[:, 1].sum()), int(t[:, 2].sum()),
                                            int(t[:, 3].sum()), tuple(int(v) for v in t[:, 4:].sum(axis=0))))
        return out

    def finish(self) -> None:
        self.queue.finish()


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
