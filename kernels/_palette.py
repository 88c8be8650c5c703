"""The palette lookup datapaths' OpenCL kernels (ptm_palette.cl): the K entries evaluated by the base
datapath's own header, then one lookup per texel; bit-exact with rtl_model.lookup.run_lookup."""

from __future__ import annotations

import numpy as np

import ptm
import rtl_model
from rtl_model import StageResult
from rtl_model import lookup

from ._build import WG_SIZE, build_options, event_names, event_slots, frame_args, frame_params
from ._session import DeviceSession

__all__ = ["PaletteSession", "run_lookup"]


class PaletteSession(DeviceSession):
    """A palettised PTM resident on the device: its table (6 planes of K bytes, and 3 of colour for
    C_LUT; an RGB PTM's: 6 planes of its polynomials), its index plane (an RGB LUT's: 3 planes) and
    (LRGB LUT) its colour planes; any lookup config, any frame light."""

    def __init__(self, p: ptm.Ptm, context=None):
        if p.palette is None:
            raise ptm.PtmError("the lookup kernels evaluate a palettised PTM; this PTM has no palette", field="palette")
        super().__init__(p, context)
        pal = p.palette
        self.rgb_ptm = pal.kind == "RGB"
        self.k = pal.polynomials.shape[0]  # work-items of the entries kernel: one per table polynomial
        self.in_table = pal.colour_in_table
        self.table_buf = self.upload(pal.polynomials.T)
        self.colour_buf = self.upload(pal.colour.T if pal.colour is not None else np.zeros((3, self.k), np.uint8))
        self.index_buf = self.upload(pal.index.reshape(self.n, -1).T)
        self.rgb_buf = None if self.in_table or self.rgb_ptm else self.upload(p.rgb.reshape(self.n, 3).T)
        self.lum_buf = self.buffer(8 * self.k)
        self.out_table_buf = self.buffer(4 * self.k)
        self.out_buf = self.buffer(3 * self.n, "w")
        self.entry_ev_buf = self.texel_ev_buf = None
        self.global_size = -(-self.n // WG_SIZE) * WG_SIZE
        self._slots = 0

    def launch(self, light, cfg: lookup.LookupConfig, count_events: bool = True) -> rtl_model.FrameConstants:
        """Enqueue one frame: the entries kernel, then the texel kernel (the image-only build without
        ``count_events``). Returns the frame constants (refused as the model refuses them)."""
        p, base = self.ptm, cfg.base
        lu, lv, per_texel = ptm.parse_light(p, light)
        if per_texel:
            raise rtl_model.ConfigError(f"{cfg.name} is a frame-light datapath: give one (lu, lv)", field="light")
        fc = rtl_model.frame_constants(base, p.scale, p.bias, lu, lv)
        lum = {w.stage: w for w in rtl_model.architecture(base).wires(base)}[rtl_model.architecture(base).lum_stage]
        table_t = "int" if lum.bits <= 31 else "long"  # an int table lets PoCL gather 16 lanes, not 4
        options = build_options(base, self.rgb_ptm, [fc]) + (f"-DPALETTE_COLOUR={int(self.in_table)}",
                                                              f"-DPALETTE_RGB={int(self.rgb_ptm)}",
                                                              f"-DLUM_TABLE_T={table_t}")
        slots = event_slots(base)
        if self._slots < slots:
            self.entry_ev_buf, self.texel_ev_buf = self.buffer(4 * slots), self.buffer(4 * slots)
            self._slots = slots
        if count_events:  # the image-only build counts nothing: no counters to clear
            zeros = np.zeros(slots, np.int32)
            self.write(self.entry_ev_buf, zeros)
            if self.counts_texels:
                self.write(self.texel_ev_buf, zeros)
        fp = frame_params(base, p, fc)
        fargs = frame_args(fp)
        counting = ("-DCOUNT_EVENTS=1",) if count_events else ()
        entries = self.kernel("ptm_palette.cl", "palette_entries", options + counting)
        entries(self.queue, (self.k,), None, self.table_buf, self.colour_buf, self.lum_buf, self.out_table_buf,
                *fargs, np.int32(self.k), self.entry_ev_buf)
        if self.rgb_ptm:
            texels = self.kernel("ptm_palette.cl", "palette_texels_rgb", options)
            texels(self.queue, (self.n,), None, self.index_buf, self.out_table_buf, self.out_buf, np.int32(self.n))
            return fc
        if self.in_table:
            texels = self.kernel("ptm_palette.cl", "palette_texels_c", options)
            texels(self.queue, (self.n,), None, self.index_buf, self.out_table_buf, self.out_buf, np.int32(self.n))
            return fc
        texels = self.kernel("ptm_palette.cl", "palette_texels", options + counting)
        grid = ((self.global_size,), (WG_SIZE,)) if count_events else ((self.n,), None)
        texels(self.queue, *grid, self.index_buf, self.rgb_buf, self.lum_buf, self.out_buf, np.int32(self.n),
               self.texel_ev_buf)
        return fc

    def run(self, light, cfg: lookup.LookupConfig) -> StageResult:
        """As `rtl_model.lookup.run_lookup` untraced: the uint8 (H, W, 3) image and the events (only non-zero
        counts; `lookup.split_events` tells the per-entry ones from the per-texel ones), ``registers``
        {"frame": the frame constants}."""
        fc = self.launch(light, cfg)
        names = event_names(cfg.base)
        ent = self.read(self.entry_ev_buf, self._slots, np.int32)
        # C_LUT and RGB PTMs' palettes have no per-texel stage to count
        tex = self.read(self.texel_ev_buf, self._slots, np.int32) if self.counts_texels else np.zeros(self._slots, np.int32)
        image = self.read_image()
        rename = "out" if self.counts_texels else "entry_out"  # the entries' out, where the texels have their own
        entry_events = {(rename if s == "out" else s): int(v) for s, v in zip(names, ent) if v}
        if fc.weight_saturations:
            entry_events["weights"] = fc.weight_saturations
        texel_events = {s: int(v) for s, v in zip(names, tex) if v}
        return StageResult(image, {**entry_events, **texel_events}, {}, {"frame": fc})

    @property
    def counts_texels(self) -> bool:
        """Whether the texel kernel runs a stage (an LRGB LUT's colour stage) and so counts events."""
        return not (self.in_table or self.rgb_ptm)

    def read_image(self, buf=None) -> np.ndarray:
        return super().read_image(self.out_buf if buf is None else buf)

    def launch_copy(self) -> None:
        """The roofline probe of the texel kernel: the same bytes moved, no lookup."""
        if self.rgb_ptm and not self.in_table:  # three index planes read, as palette_texels_rgb reads them
            k = self.kernel("ptm_copy.cl", "copy_palette")
            k(self.queue, (self.n,), None, self.index_buf, self.index_buf, self.out_buf, np.int32(self.n))
        elif self.in_table:
            k = self.kernel("ptm_copy.cl", "copy_palette_c")
            k(self.queue, (self.n,), None, self.index_buf, self.out_buf, np.int32(self.n))
        else:
            k = self.kernel("ptm_copy.cl", "copy_palette")
            k(self.queue, (self.n,), None, self.index_buf, self.rgb_buf, self.out_buf, np.int32(self.n))


def run_lookup(cfg: lookup.LookupConfig, p: ptm.Ptm, light, context=None) -> StageResult:
    """One PTM, one frame: `PaletteSession(p).run(light, cfg)`."""
    return PaletteSession(p, context).run(light, cfg)
