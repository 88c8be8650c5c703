"""The interface every architecture module implements, and what frame-light ones share.

An architecture is one object holding everything about one datapath structure:
which config fields it fixes, its wire table, its per-frame (or per-PTM)
registers with their rules and refusals, its stages, an optional fast path,
its error bound, and what the kernel and golden rooms need from it (``-D``
values, device-counted events, rounding and saturation thresholds). The
generic entry points (`rtl_model.run`, `error_bound`, the kernels' build and
the golden generator) dispatch to it; adding a datapath is adding a module.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import TYPE_CHECKING, Callable

import numpy as np

from .._errors import ConfigError
from .._evaluation import Evaluation, FrameConstants
from .._exact import Dyadic, dyadic, light_terms, product, round_dyadic
from .._formats import Format, Rounding
from .._wires import Wire

if TYPE_CHECKING:
    from .._config import DatapathConfig

__all__ = ["Architecture", "FrameArchitecture", "OutputError", "need", "step", "span", "weight_targets",
           "weight_errors", "unsaturated_shift"]

#: The kernels' codes for the modes (kernels/ptm_wires.h defines the same names).
ROUND_CODE = {"TRN": 0, "TRN_ZERO": 1, "RND": 2, "RND_CONV": 3, "RND_ZERO": 4, "RND_INF": 5, "RND_MIN_INF": 6}
OVERFLOW_CODE = {"WRAP": 0, "SAT": 1, "SAT_SYM": 2}


def need(cond: bool, msg: str) -> None:
    if not cond:
        raise ConfigError(msg)


def step(rounding: Rounding) -> float:
    """Largest error of one rounding, in units of the destination LSB."""
    return 0.5 if rounding.nearest else 1.0


def span(b: int) -> int:
    """Largest |c - b| over coefficient bytes c in 0..255."""
    return max(abs(b), abs(255 - b))


def weight_targets(scale, lu: float, lv: float) -> list[Dyadic]:
    """The exact real weights scale_i * m_i (before the shift), as dyadic rationals."""
    m = light_terms(lu, lv)
    return [product(dyadic(float(scale[i])), m[i]) for i in range(6)]


def weight_errors(targets: list[Dyadic], weights, shift: int) -> tuple[float, ...]:
    """``W_i 2^-F - scale_i m_i`` computed exactly, then rounded to float64 once (an error beyond
    float64's range, from a scale or light near it, becomes an infinity)."""
    out = []
    for (n, e), w in zip(targets, weights):
        low = min(-shift, e)  # err = num 2^low, num an integer: exact
        num = (int(w) << (-shift - low)) - (n << (e - low))
        if num == 0:
            out.append(0.0)
            continue
        top = num.bit_length() + low  # |err| < 2^top
        if -1021 + 53 <= top <= 1023:  # float(num) rounds once; the power of two then scales it exactly
            out.append(math.ldexp(float(num), low) if abs(num) < 1 << 1000 else float(Fraction(num) * Fraction(2) ** low))
            continue
        err = Fraction(num) * (Fraction(2) ** low)  # near or beyond float64's ends: Fraction rounds once
        try:
            out.append(float(err))
        except OverflowError:
            out.append(math.inf if err > 0 else -math.inf)
    return tuple(out)


def unsaturated_shift(targets: list[Dyadic], bits: int, rounding: Rounding, limit: int) -> int:
    """The largest shift F <= ``limit`` at which every round(t_i 2^F) fits s``bits`` (``limit`` when
    every target is 0; below any real range when one never fits). Each target's own largest F is found
    from its magnitude and then checked exactly, a step at a time."""
    lo, hi = -(1 << (bits - 1)), (1 << (bits - 1)) - 1
    top = limit
    for n, e in targets:
        if n == 0:
            continue
        f = min(top, bits - abs(n).bit_length() - e + 1)  # one above where |t| 2^F reaches 2^(bits - 1)
        while not lo <= round_dyadic((n, e), f, rounding) <= hi:
            f -= 1
        top = f
    return top


class OutputError:
    """How the colour stage turns a luminance error into output LSBs (docs/datapath.md, "Error bound").

    ``lum_max``: the largest L the luminance wire holds (the bound's domain);
    ``norm``: the normalisation's own bias in output LSBs; ``quant``: the output
    rounding in LSBs; ``wraps``: the luminance wire wraps instead of clamping."""

    def __init__(self, lum_max: float, norm: float, quant: float, wraps: bool = False):
        self.lum_max, self.norm, self.quant, self.wraps = lum_max, norm, quant, wraps


class Architecture:
    """One datapath structure. Subclasses set the class attributes and implement the methods."""

    name: str = ""
    description: str = ""
    #: Per-texel light (the light is a per-texel input, not a frame register).
    texel_light: bool = False
    #: Config fields the structure fixes, with their values (the rest keep DatapathConfig's defaults).
    fixed: dict = {}
    #: Config fields a user may change.
    free: frozenset = frozenset()
    #: The OpenCL header in kernels/ implementing it.
    kernel_header: str = ""
    #: Texels one work-item of the image-only LRGB kernel evaluates (the header's VECTOR_TEXELS):
    #: 1 where PoCL vectorises the per-texel code across work-items itself.
    image_vector_texels: int = 1
    #: Stages whose overflow events the kernel counts, in the order of its counters.
    event_stages: tuple[str, ...] = ()
    #: The stage holding the luminance wire (mismatch reports, the debug kernel).
    lum_stage: str = "lum"
    #: Events that take a whole frame out of the error bound's domain (an overflow before the luminance).
    pre_luminance: tuple[str, ...] = ()

    # -- config ------------------------------------------------------------------
    def validate(self, cfg: "DatapathConfig") -> None:
        """Raise ConfigError naming the field and its allowed range."""

    def wires(self, cfg: "DatapathConfig") -> list[Wire]:
        raise NotImplementedError

    def formats(self, cfg: "DatapathConfig", shift: int | None) -> dict[str, Format]:
        return {w.stage: w.format(shift) for w in self.wires(cfg) if shift is not None or not w.shifted}

    def rgb_out_wire(self, cfg: "DatapathConfig") -> Wire:
        """An RGB PTM's ``out`` wire, one lane per polynomial: each channel's luminance as its byte
        (docs/datapath.md); the `wires` table's ``out`` is the LRGB colour stage's."""
        raise NotImplementedError

    # -- evaluation --------------------------------------------------------------
    def prepare(self, cfg: "DatapathConfig", scale, bias, lu, lv, per_texel: bool, shape: tuple[int, int]):
        """The frame constants or registers for this PTM and light; refusals are raised here."""
        raise NotImplementedError

    def stages(self, cfg: "DatapathConfig", c: np.ndarray, rgb: np.ndarray | None, consts, ev: Evaluation,
               keep: bool) -> np.ndarray:
        """c: int64 (..., 6) coefficient bytes (RGB PTMs: (..., 3, 6)); rgb: int64 (..., 3) or None.
        Returns the output bytes (..., 3)."""
        raise NotImplementedError

    def colour_stages(self, cfg: "DatapathConfig", lum: np.ndarray, rgb: np.ndarray, consts, ev: Evaluation,
                      keep: bool) -> np.ndarray:
        """The LRGB stages after the luminance wire (``lum``, raw, the `lum_stage` wire's values (...,)) to the
        output bytes (..., 3): `stages` is the luminance stages, then this. The palette lookup datapaths
        (rtl_model.lookup) look ``lum`` up per texel and run this."""
        raise NotImplementedError

    def fast_colour_stages(self, cfg: "DatapathConfig", lum: np.ndarray, rgb_chunk: np.ndarray,
                           out: np.ndarray) -> dict[str, int]:
        """`colour_stages` on a chunk by a faster route, events included: ``lum`` (k,) the luminance wire's
        raw values, ``rgb_chunk`` (k, 3) uint8, into ``out`` (k, 3) uint8; returns the events per stage."""
        raise NotImplementedError

    def fast(self, cfg: "DatapathConfig", coeffs: np.ndarray, rgb: np.ndarray | None, consts):
        """``(image uint8 (H, W, 3), events)`` by a faster route, or None where only `stages` is exact."""
        return None

    # -- bound -------------------------------------------------------------------
    def lum_error(self, cfg: "DatapathConfig", p, consts, lu, lv) -> dict[str, float]:
        """The luminance error E_L's parts, in luminance units."""
        raise NotImplementedError

    def output_error(self, cfg: "DatapathConfig", lrgb: bool, r_max: int) -> OutputError:
        raise NotImplementedError

    # -- other rooms -------------------------------------------------------------
    def kernel_defines(self, cfg: "DatapathConfig") -> dict[str, int]:
        """``-D`` values the kernel header needs, from the wire table."""
        return {}

    def kernel_frame_defines(self, cfg: "DatapathConfig", consts) -> dict[str, int]:
        """``-D`` values that depend on a frame's constants (a kernel launched over several frames
        takes, for each key, the least value any of them needs): the kernel's choice of lane
        width, never a value it computes with."""
        return {}

    def thresholds(self, cfg: "DatapathConfig", ev: Evaluation) -> dict[str, tuple[np.ndarray, list[int]]]:
        """For each rounding step and saturation threshold: a traced value and the points on and
        either side of the threshold (a golden set searches for texels there)."""
        return {}


class FrameArchitecture(Architecture):
    """A datapath whose light is constant over the frame: scale, bias and light fold into frame constants."""

    #: Allowed weight shifts, inclusive (a per-frame shift is chosen in this range).
    shift_range: tuple[int, int] = (0, 0)

    def validate_shift(self, cfg: "DatapathConfig") -> None:
        lo, hi = self.shift_range
        ws = cfg.weight_shift
        need(ws is None or (isinstance(ws, int) and not isinstance(ws, bool) and lo <= ws <= hi),
             f"weight_shift {ws!r} must be None (per frame) or {lo}..{hi}: the {self.name} shift count must stay "
             "below its lane width")

    def choose_shift(self, cfg: "DatapathConfig", qualifies: Callable[[int], bool],
                     targets: list[Dyadic] | None = None, bits: int = 16,
                     rounding: Rounding = Rounding.RND) -> tuple[int, bool]:
        """The configured shift, or the largest in range that ``qualifies`` (docs: "the per-frame
        shift"); if none does, the lowest, whose saturations are then counted. The flag says whether
        the shift taken meets the rule (a fixed shift too: whether it does for this frame).

        Every architecture's rule requires that no weight saturate, and a weight that saturates at
        shift F saturates at every larger one (round(t 2^F) is monotone in F whatever the rounding):
        given the exact weight ``targets`` and the weights' register (s``bits``, ``rounding``), the search
        starts at the largest shift that saturates none (`unsaturated_shift`), which takes the same shift
        as starting at the top of the range."""
        lo, hi = self.shift_range
        if cfg.weight_shift is not None:
            return cfg.weight_shift, qualifies(cfg.weight_shift)
        top = hi if targets is None else unsaturated_shift(targets, bits, rounding, hi)
        for f in range(top, lo - 1, -1):
            if qualifies(f):
                return f, True
        return lo, False

    def prepare(self, cfg, scale, bias, lu, lv, per_texel, shape) -> FrameConstants:
        if per_texel:
            raise ConfigError(f"{cfg.name} is a frame-light datapath: give one (lu, lv), or use vlsi-texel",
                              field="light")
        return self.frame_constants(cfg, scale, bias, float(lu), float(lv))

    def frame_constants(self, cfg: "DatapathConfig", scale, bias, lu: float, lv: float) -> FrameConstants:
        raise NotImplementedError
