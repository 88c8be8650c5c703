"""The palette lookup datapaths' OpenCL kernels (ptm_palette.cl): the K entries evaluated by the base
datapath's own header, then one lookup per texel; bit-exact with rtl_model.palette.run_lookup."""

from __future__ import annotations

import numpy as np

import ptm
import rtl_model
from rtl_model import palette as lookup

from ._build import WG_SIZE, build_options, event_names, event_slots, frame_params
from ._host import _cl, _kernel, get_context

__all__ = ["PaletteSession", "run_lookup"]


class PaletteSession:
    """A palettised PTM resident on the device: its table (6 planes of K bytes, and 3 of colour for
    C_LUT), its index plane and (LUT) its colour planes; any lookup config, any frame light."""

    def __init__(self, p: ptm.Ptm, context=None):
        if p.palette is None:
            raise ptm.PtmError("the lookup kernels evaluate a palettised PTM; this PTM has no palette", field="palette")
        cl = _cl()
        self.ptm, self.ctx = p, context or get_context()
        pal = p.palette
        self.queue = cl.CommandQueue(self.ctx)
        self.n, self.k = p.height * p.width, pal.entries
        self.in_table = pal.colour_in_table
        mf = cl.mem_flags

        def upload(a):
            return cl.Buffer(self.ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=np.ascontiguousarray(a))

        self.table_buf = upload(pal.table.T)
        self.colour_buf = upload(pal.colour.T if self.in_table else np.zeros((3, self.k), np.uint8))
        self.index_buf = upload(pal.index.reshape(-1))
        self.rgb_buf = None if self.in_table else upload(p.rgb.reshape(self.n, 3).T)
        self.lum_buf = cl.Buffer(self.ctx, mf.READ_WRITE, 8 * self.k)
        self.out_table_buf = cl.Buffer(self.ctx, mf.READ_WRITE, 4 * self.k)
        self.out_buf = cl.Buffer(self.ctx, mf.WRITE_ONLY, 3 * self.n)
        self.entry_ev_buf = self.texel_ev_buf = None
        self.global_size = -(-self.n // WG_SIZE) * WG_SIZE
        self._slots = 0

    def launch(self, light, cfg: lookup.LookupConfig, count_events: bool = True) -> rtl_model.FrameConstants:
        """Enqueue one frame: the entries kernel, then the texel kernel (the image-only build without
        ``count_events``). Returns the frame constants (refused as the model refuses them)."""
        cl = _cl()
        p, base = self.ptm, cfg.base
        lu, lv, per_texel = ptm.parse_light(p, light)
        if per_texel:
            raise rtl_model.ConfigError(f"{cfg.name} is a frame-light datapath: give one (lu, lv)", field="light")
        fc = rtl_model.frame_constants(base, p.scale, p.bias, lu, lv)
        lum = {w.stage: w for w in rtl_model.architecture(base).wires(base)}[rtl_model.architecture(base).lum_stage]
        table_t = "int" if lum.bits <= 31 else "long"  # an int table lets PoCL gather 16 lanes, not 4
        options = build_options(base, False, [fc]) + (f"-DPALETTE_COLOUR={int(self.in_table)}",
                                                      f"-DLUM_TABLE_T={table_t}")
        slots = event_slots(base)
        if self._slots < slots:
            self.entry_ev_buf = cl.Buffer(self.ctx, cl.mem_flags.READ_WRITE, 4 * slots)
            self.texel_ev_buf = cl.Buffer(self.ctx, cl.mem_flags.READ_WRITE, 4 * slots)
            self._slots = slots
        if count_events:  # the image-only build counts nothing: no counters to clear
            zeros = np.zeros(slots, np.int32)
            cl.enqueue_copy(self.queue, self.entry_ev_buf, zeros)
            if not self.in_table:
                cl.enqueue_copy(self.queue, self.texel_ev_buf, zeros)
        fp = frame_params(base, p, fc)
        long8 = cl.cltypes.long8
        frame_args = tuple(np.ascontiguousarray(fp[k:k + 8]).view(long8)[0] for k in (0, 8, 16))
        counting = ("-DCOUNT_EVENTS=1",) if count_events else ()
        entries = _kernel(self.ctx, "ptm_palette.cl", "palette_entries", options + counting)
        entries(self.queue, (self.k,), None, self.table_buf, self.colour_buf, self.lum_buf, self.out_table_buf,
                *frame_args, np.int32(self.k), self.entry_ev_buf)
        if self.in_table:
            texels = _kernel(self.ctx, "ptm_palette.cl", "palette_texels_c", options)
            texels(self.queue, (self.n,), None, self.index_buf, self.out_table_buf, self.out_buf, np.int32(self.n))
            return fc
        texels = _kernel(self.ctx, "ptm_palette.cl", "palette_texels", options + counting)
        grid = ((self.global_size,), (WG_SIZE,)) if count_events else ((self.n,), None)
        texels(self.queue, *grid, self.index_buf, self.rgb_buf, self.lum_buf, self.out_buf, np.int32(self.n),
               self.texel_ev_buf)
        return fc

    def run(self, light, cfg: lookup.LookupConfig) -> tuple[np.ndarray, dict[str, int], dict[str, int]]:
        """The uint8 (H, W, 3) image, the per-entry events and the per-texel events (stages as
        `run_lookup` names them; only non-zero counts)."""
        cl = _cl()
        fc = self.launch(light, cfg)
        names = event_names(cfg.base)
        ent, tex = np.empty(self._slots, np.int32), np.zeros(self._slots, np.int32)
        cl.enqueue_copy(self.queue, ent, self.entry_ev_buf)
        if not self.in_table:  # C_LUT has no per-texel stage to count
            cl.enqueue_copy(self.queue, tex, self.texel_ev_buf)
        image = self.read_image()
        rename = "entry_out" if self.in_table else "out"
        entry_events = {(rename if s == "out" else s): int(v) for s, v in zip(names, ent) if v}
        if fc.weight_saturations:
            entry_events["weights"] = fc.weight_saturations
        return image, entry_events, {s: int(v) for s, v in zip(names, tex) if v}

    def read_image(self) -> np.ndarray:
        cl = _cl()
        planar = np.empty((3, self.ptm.height, self.ptm.width), np.uint8)
        cl.enqueue_copy(self.queue, planar, self.out_buf)
        self.queue.finish()
        return np.ascontiguousarray(planar.transpose(1, 2, 0))

    def launch_copy(self) -> None:
        """The roofline probe of the texel kernel: the same bytes moved, no lookup."""
        if self.in_table:
            k = _kernel(self.ctx, "ptm_copy.cl", "copy_palette_c", ())
            k(self.queue, (self.n,), None, self.index_buf, self.out_buf, np.int32(self.n))
        else:
            k = _kernel(self.ctx, "ptm_copy.cl", "copy_palette", ())
            k(self.queue, (self.n,), None, self.index_buf, self.rgb_buf, self.out_buf, np.int32(self.n))

    def finish(self) -> None:
        self.queue.finish()


def run_lookup(p: ptm.Ptm, light, cfg: lookup.LookupConfig, context=None):
    """One PTM, one frame: `PaletteSession(p).run(light, cfg)`."""
    return PaletteSession(p, context).run(light, cfg)
