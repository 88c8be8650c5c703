"""The stage-by-stage numpy model of every datapath in docs/datapath.md.

Each stage's integer array is recorded under the document's name when a
trace is asked for; overflow events are counted per stage always.
"""

from __future__ import annotations

import dataclasses

import numpy as np

import ptm as ptm_mod
from . import _simd as simd
from ._config import DatapathConfig
from ._formats import ConfigError, Format, Overflow, Rounding, requantise

__all__ = ["FrameConstants", "Evaluation", "frame_constants", "run", "evaluate", "light_terms_f64", "quantise_light",
           "scale_register"]

S16 = Format.s(16)
S32 = Format.s(32)
U8 = Format.u(8)
U16 = Format.u(16)


def light_terms_f64(lu: float, lv: float) -> list[float]:
    """m = (lu^2, lv^2, lu*lv, lu, lv, 1), in float64 exactly as the scalar oracle forms them."""
    return [lu * lu, lv * lv, lu * lv, lu, lv, 1.0]


@dataclasses.dataclass(frozen=True)
class FrameConstants:
    """Per-frame values of a frame-light datapath (docs/datapath.md, "Frame constants").

    ``shift`` F, ``weights`` W_i (raw, fraction F), ``bias_constant`` K (with
    any folded rounding offset), ``weight_saturations`` the weights clamped,
    ``round_offset`` mmx16's rounding constant added before PSRAW (0 elsewhere).
    """

    shift: int
    weights: tuple[int, ...]
    bias_constant: int
    weight_saturations: int
    weight_format: Format
    round_offset: int = 0


def _mmx16_round_offset(cfg: DatapathConfig, f: int) -> int:
    """2^(F-10): half of PSRAW's F-9 dropped bits, with lum_round=RND (none at F = 9)."""
    return (1 << (f - 10)) if (cfg.lum_round is Rounding.RND and f >= 10) else 0


def _round_half_up(x: float) -> int:
    return int(np.floor(x + 0.5))


def _largest_shift(w_real: list[float], limit: float, lo: int, hi: int) -> int | None:
    """Largest F in lo..hi with every |w| * 2^F <= limit (None if not even lo fits)."""
    peak = max(abs(w) for w in w_real)
    for f in range(hi, lo - 1, -1):
        if peak * 2.0**f <= limit:
            return f
    return None


def frame_constants(cfg: DatapathConfig, scale, bias, lu: float, lv: float) -> FrameConstants:
    """Weights, shift and folded bias constant for one frame."""
    if cfg.texel_light:
        raise ConfigError(f"{cfg.name} takes its light per texel; it has no frame constants")
    m = light_terms_f64(float(lu), float(lv))
    w_real = [float(scale[i]) * m[i] for i in range(6)]
    bias = [int(b) for b in bias]
    wb = cfg.weight_bits
    wmax = (1 << (wb - 1)) - 1
    if cfg.arch == "mmx16":
        if any(not 0 <= b <= 255 for b in bias):
            raise ConfigError(f"mmx16 subtracts the bias in 16-bit lanes and needs biases in 0..255, got {bias}")
        span = [max(b, 255 - b) for b in bias]
        shift = cfg.weight_shift
        if shift is None:
            shift = None
            for f in range(24, 8, -1):
                w = [_round_half_up(x * 2.0**f) for x in w_real]
                half = _mmx16_round_offset(cfg, f)
                if all(abs(v) <= wmax for v in w) and sum(s * abs(v) for s, v in zip(span, w)) / 512 + half <= 32767:
                    shift = f
                    break
            if shift is None:
                raise ConfigError(f"mmx16 cannot hold this frame's weights ({max(map(abs, w_real)):.4g}) with a "
                                  "shift of at least 9")
    else:
        shift = cfg.weight_shift
        if shift is None:
            lo, hi = (0, 30) if cfg.arch == "mmx" else (0, 40)
            shift = _largest_shift(w_real, wmax + 0.5, lo, hi)
            if shift is None:
                raise ConfigError(f"{cfg.name}: a weight of {max(map(abs, w_real)):.4g} exceeds s{wb} even with "
                                  "no fraction bits")
    raw = [_round_half_up(x * 2.0**shift) for x in w_real]
    weights = [min(max(v, -wmax - 1), wmax) for v in raw]
    sats = sum(1 for a, b in zip(raw, weights) if a != b)
    k = sum(b * w for b, w in zip(bias, weights))
    if cfg.arch == "mmx":
        if cfg.lum_round is Rounding.RND and shift > 0:
            k -= 1 << (shift - 1)  # folds RND into PSUBD: (acc - K + 2^(F-1)) >> F
        if not -(2**31) <= k < 2**31:
            raise ConfigError(f"mmx: the bias constant {k} does not fit PSUBD's 32 bits (biases {bias})")
    elif cfg.arch == "mmx16":
        k = 0  # mmx16 subtracts the bias per texel
    else:
        drop = wb + 8 - cfg.product_width
        if drop:  # vlsi: K in the units of the narrowed products, RND(K / 2^drop)
            k_src = Format(wb + 11, shift, True)
            k = int(requantise(np.array(k), k_src, Format(wb + 11 - drop, shift - drop, True), Rounding.RND,
                               Overflow.SAT)[0])
    offset = _mmx16_round_offset(cfg, shift) if cfg.arch == "mmx16" else 0
    return FrameConstants(shift, tuple(weights), k, sats, Format(wb, shift, True), offset)


@dataclasses.dataclass
class Evaluation:
    """What one evaluation produced: the image, every stage (with ``trace``), the
    frame constants, stage formats and overflow events per stage."""

    image: np.ndarray
    stages: dict[str, np.ndarray]
    formats: dict[str, Format]
    events: dict[str, int]
    frame: FrameConstants | None = None

    def record(self, name: str, value: np.ndarray, fmt: Format, events: int = 0, keep: bool = True) -> None:
        self.events[name] = self.events.get(name, 0) + int(events)
        self.formats[name] = fmt
        if keep:
            self.stages[name] = value


def _count_changed(before: np.ndarray, after: np.ndarray) -> int:
    return int(np.count_nonzero(before != after))


# ---------------------------------------------------------------------------
# mmx
# ---------------------------------------------------------------------------
def _mmx_luminance(c: np.ndarray, fc: FrameConstants, ev: Evaluation, keep: bool) -> np.ndarray:
    """c: (..., 6) coefficient bytes -> lum8 (...,) u8 values."""
    reg = np.concatenate([c, np.zeros(c.shape[:-1] + (2,), dtype=np.int64)], axis=-1)  # movq: 8 bytes
    zero = np.zeros_like(reg)
    lo = simd.words_from_bytes(simd.punpcklbw(reg, zero))  # c0..c3
    hi = simd.words_from_bytes(simd.punpckhbw(reg, zero))  # c4, c5, 0, 0
    ev.record("coeff_words", np.concatenate([lo, hi[..., :2]], axis=-1), U16, keep=keep)
    w = fc.weights
    pairs_lo = simd.pmaddwd(lo, np.array(w[0:4]))
    pairs_hi = simd.pmaddwd(hi, np.array([w[4], w[5], 0, 0]))
    ev.record("madd_pairs", np.concatenate([pairs_lo, pairs_hi[..., :1]], axis=-1), S32, keep=keep)
    acc = simd.paddd(simd.paddd(pairs_lo[..., 0], pairs_lo[..., 1]), pairs_hi[..., 0])
    ev.record("acc", acc, S32, keep=keep)
    lum_acc = simd.psubd(acc, fc.bias_constant)
    ev.record("lum_acc", lum_acc, S32, keep=keep)
    lum32 = simd.psrad(lum_acc, fc.shift)
    ev.record("lum32", lum32, S32, keep=keep)
    lum16 = simd.sat_s16(lum32)  # PACKSSDW, lane by lane
    ev.record("lum16", lum16, S16, _count_changed(lum32, lum16), keep=keep)
    lum8 = simd.sat_u8(lum16)  # PACKUSWB
    ev.record("lum8", lum8, U8, _count_changed(lum16, lum8), keep=keep)
    return lum8


def _mmx16_luminance(c: np.ndarray, fc: FrameConstants, bias, cfg: DatapathConfig, ev: Evaluation,
                     keep: bool) -> np.ndarray:
    words = c  # PUNPCKLBW / PUNPCKHBW with zero: the byte values as words
    ev.record("coeff_words", words, U16, keep=keep)
    centred = simd.psubw(words, np.array(bias, dtype=np.int64))
    ev.record("coeff_centred", centred, S16, keep=keep)
    shifted = simd.psllw(centred, 7)
    ev.record("coeff_shifted", shifted, S16, keep=keep)
    terms = simd.pmulhw(shifted, np.array(fc.weights))
    ev.record("terms", terms, S16, keep=keep)
    # Register order of the horizontal sum: [t0+t4, t1+t5, t2, t3], then pairs, then lanes.
    a = simd.paddsw(terms[..., 0:2], terms[..., 4:6])
    sat = _count_changed(terms[..., 0:2] + terms[..., 4:6], a)
    a = np.concatenate([a, terms[..., 2:4]], axis=-1)
    b = simd.paddsw(a[..., 0:2], a[..., 2:4])
    sat += _count_changed(a[..., 0:2] + a[..., 2:4], b)
    s = simd.paddsw(b[..., 0], b[..., 1])
    sat += _count_changed(b[..., 0] + b[..., 1], s)
    f, half = fc.shift, fc.round_offset
    acc = simd.paddsw(s, half)
    sat += _count_changed(s + half, acc)
    ev.record("acc", acc, S16, sat, keep=keep)
    lum16 = simd.psraw(acc, f - 9)
    ev.record("lum16", lum16, S16, keep=keep)
    lum8 = simd.sat_u8(lum16)  # PACKUSWB
    ev.record("lum8", lum8, U8, _count_changed(lum16, lum8), keep=keep)
    return lum8


def _mmx_colour(rgb: np.ndarray, lum8: np.ndarray, ev: Evaluation, keep: bool) -> np.ndarray:
    prod = simd.pmullw(rgb, lum8[..., None])  # PUNPCKLBW both to words, then PMULLW
    ev.record("color_product", simd.u16(prod), U16, keep=keep)
    shifted = simd.psrlw(prod, 8)
    ev.record("color_shifted", shifted, U16, keep=keep)
    out = simd.sat_u8(shifted)  # PACKUSWB
    ev.record("out", out, U8, _count_changed(shifted, out), keep=keep)
    return out


# ---------------------------------------------------------------------------
# vlsi, vlsi-texel: generic wires
# ---------------------------------------------------------------------------
def _divide_255(p: np.ndarray, frac: int, rounding: Rounding) -> np.ndarray:
    """round(p / (255 * 2^frac)) for p >= 0, exactly, with ``rounding``."""
    d = 255 << frac
    q, r = np.divmod(p, d)
    if rounding in (Rounding.TRN, Rounding.TRN_ZERO):
        return q
    if rounding is Rounding.RND:
        return q + (2 * r >= d)
    return q + ((2 * r > d) | ((2 * r == d) & (q % 2 == 1)))


def _output_stage(cfg: DatapathConfig, lum: np.ndarray, rgb: np.ndarray | None, ev: Evaluation,
                  keep: bool) -> np.ndarray:
    lf = cfg.lum_fmt
    if rgb is None:  # RGB PTM: each channel's luminance is its output
        out, n = requantise(lum, lf, U8, cfg.color_round, Overflow.SAT)
        ev.record("out", out, U8, n, keep=keep)
        return out
    prod = rgb * lum[..., None]
    pf = cfg.color_product_fmt
    ev.record("color_product", prod, pf, keep=keep)
    if cfg.color_norm == "shift8":
        out, n = requantise(prod, Format(pf.bits, pf.frac_bits + 8, False), U8, cfg.color_round, Overflow.SAT)
    else:
        q = _divide_255(prod, lf.frac_bits, cfg.color_round)
        out = np.minimum(q, 255)
        n = _count_changed(q, out)
    ev.record("out", out, U8, n, keep=keep)
    return out


def _vlsi_luminance(c, fc: FrameConstants, cfg: DatapathConfig, ev: Evaluation, keep: bool):
    f, wb = fc.shift, cfg.weight_bits
    drop = wb + 8 - cfg.product_width
    full_fmt = Format(wb + 8, f, True)
    prod_fmt = Format(cfg.product_width, f - drop, True)
    products, _ = requantise(c * np.array(fc.weights), full_fmt, prod_fmt, cfg.product_round, Overflow.SAT)
    ev.record("products", products, prod_fmt, keep=keep)
    acc_full = products.sum(axis=-1) - fc.bias_constant
    acc_fmt = Format(cfg.acc_width, f - drop, True)
    acc, n = requantise(acc_full, Format(cfg.product_width + 4, f - drop, True), acc_fmt, Rounding.TRN,
                        cfg.acc_overflow)
    ev.record("acc", acc, acc_fmt, n, keep=keep)
    lum, n = requantise(acc, acc_fmt, cfg.lum_fmt, cfg.lum_round, cfg.lum_overflow)
    ev.record("lum", lum, cfg.lum_fmt, n, keep=keep)
    return lum


def quantise_light(cfg: DatapathConfig, lu, lv, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, int]:
    """vlsi-texel's light at the datapath's edge: (lu_q, lv_q) raw in ``light_fmt``
    (RND, SAT) over ``shape``, and how many values saturated."""
    lu_a = np.broadcast_to(np.asarray(lu, dtype=np.float64), shape)
    lv_a = np.broadcast_to(np.asarray(lv, dtype=np.float64), shape)
    lu_q, n1 = _quantise_real(lu_a, cfg.light_fmt)
    lv_q, n2 = _quantise_real(lv_a, cfg.light_fmt)
    return lu_q, lv_q, n1 + n2


def _quantise_real(x: np.ndarray, fmt: Format) -> tuple[np.ndarray, int]:
    """A real value at the datapath's edge: RND to ``fmt``, saturated (counted)."""
    raw = np.floor(np.asarray(x, dtype=np.float64) * 2.0**fmt.frac_bits + 0.5)
    clipped = np.clip(raw, fmt.min_raw, fmt.max_raw)
    return clipped.astype(np.int64), int(np.count_nonzero(raw != clipped))


def scale_register(cfg: DatapathConfig, scale) -> np.ndarray:
    """vlsi-texel's per-PTM scale register: RND(scale * 2^frac), refused if it does not fit."""
    sf = cfg.scale_fmt
    raw = np.floor(np.asarray(scale, dtype=np.float64) * 2.0**sf.frac_bits + 0.5).astype(np.int64)
    bad = [i for i in range(6) if not sf.min_raw <= raw[i] <= sf.max_raw]
    if bad:
        i = bad[0]
        raise ConfigError(f"scale[{i}] = {float(scale[i]):g} does not fit scale_fmt {sf} "
                          f"({sf.real(sf.min_raw):g}..{sf.real(sf.max_raw):g})")
    return raw


def _texel_luminance(c, lu_q, lv_q, bias, scale_q, cfg: DatapathConfig, ev: Evaluation, keep: bool):
    lf, tf = cfg.light_fmt, cfg.term_fmt
    sq_fmt = Format(2 * lf.bits, 2 * lf.frac_bits, True)
    t0, n0 = requantise(lu_q * lu_q, sq_fmt, tf, cfg.term_round, Overflow.SAT)
    t1, n1 = requantise(lv_q * lv_q, sq_fmt, tf, cfg.term_round, Overflow.SAT)
    t2, n2 = requantise(lu_q * lv_q, sq_fmt, tf, cfg.term_round, Overflow.SAT)
    t3, n3 = requantise(lu_q, lf, tf, cfg.term_round, Overflow.SAT)
    t4, n4 = requantise(lv_q, lf, tf, cfg.term_round, Overflow.SAT)
    one = np.full_like(t0, 1 << tf.frac_bits)
    terms = np.stack([t0, t1, t2, t3, t4, one], axis=-1)
    ev.record("terms", terms, tf, n0 + n1 + n2 + n3 + n4, keep=keep)
    centred = c - np.array(bias, dtype=np.int64)
    ev.record("coeff_centred", centred, Format.s(10), keep=keep)
    sf, cf = cfg.scale_fmt, cfg.coef_fmt
    coeffs, n = requantise(centred * scale_q, Format(10 + sf.bits, sf.frac_bits, True), cf, cfg.coef_round,
                           Overflow.SAT)
    ev.record("coeffs", coeffs, cf, n, keep=keep)
    if terms.ndim < coeffs.ndim:  # RGB PTMs: the same terms for all three channels
        terms = terms[..., None, :]
    pf = cfg.product_fmt
    products, n = requantise(coeffs * terms, Format(cf.bits + tf.bits, cf.frac_bits + tf.frac_bits, True), pf,
                             cfg.product_round, Overflow.SAT)
    ev.record("products", products, pf, n, keep=keep)
    acc_fmt = Format(cfg.acc_width, pf.frac_bits, True)
    acc, n = requantise(products.sum(axis=-1), Format(pf.bits + 3, pf.frac_bits, True), acc_fmt, Rounding.TRN,
                        cfg.acc_overflow)
    ev.record("acc", acc, acc_fmt, n, keep=keep)
    lum, n = requantise(acc, acc_fmt, cfg.lum_fmt, cfg.lum_round, cfg.lum_overflow)
    ev.record("lum", lum, cfg.lum_fmt, n, keep=keep)
    return lum


# ---------------------------------------------------------------------------
# entry points
# ---------------------------------------------------------------------------
def run(p: ptm_mod.Ptm, light, cfg: DatapathConfig, trace: bool = False, fast: bool = True) -> Evaluation:
    """Evaluate ``p`` under ``light`` on datapath ``cfg``; see `Evaluation`.

    Without ``trace``, frame-light datapaths take the table-driven fast path
    (`_fast`), bit-exact with the stage model; ``fast=False`` forces the stage
    model (for testing the two against each other)."""
    lu, lv, per_texel = ptm_mod.parse_light(p, light)
    ev = Evaluation(image=None, stages={}, formats={}, events={})
    keep = trace
    if not cfg.texel_light and not per_texel and fast and not trace:
        from ._fast import fast_run

        fc = frame_constants(cfg, p.scale, p.bias, lu, lv)
        result = fast_run(p.coeffs, p.rgb, p.bias, fc, cfg)
        if result is not None:
            ev.frame = fc
            ev.image, ev.events = result
            return ev
    c = p.coeffs.astype(np.int64)
    rgb = None if p.rgb is None else p.rgb.astype(np.int64)
    if cfg.texel_light:
        if any(not 0 <= int(b) <= 255 for b in p.bias):
            raise ConfigError(f"{cfg.name} decodes c - bias in s10 and needs biases in 0..255, got {p.bias.tolist()}")
        scale_q = scale_register(cfg, p.scale)
        lu_q, lv_q, n = quantise_light(cfg, lu, lv, (p.height, p.width))
        ev.record("light", np.stack([lu_q, lv_q], axis=-1), cfg.light_fmt, n, keep=keep)
        ev.stages["scale"] = scale_q  # a per-PTM register
        ev.formats["scale"] = cfg.scale_fmt
        lum = _texel_luminance(c, lu_q, lv_q, p.bias, scale_q, cfg, ev, keep)
        out = _output_stage(cfg, lum, rgb, ev, keep)
    else:
        if per_texel:
            raise ConfigError(f"{cfg.name} is a frame-light datapath: give one (lu, lv), or use vlsi-texel")
        fc = frame_constants(cfg, p.scale, p.bias, lu, lv)
        ev.frame = fc
        ev.events["weights"] = fc.weight_saturations
        if cfg.arch == "mmx":
            lum8 = _mmx_luminance(c, fc, ev, keep)
            out = lum8 if rgb is None else _mmx_colour(rgb, lum8, ev, keep)
        elif cfg.arch == "mmx16":
            lum8 = _mmx16_luminance(c, fc, p.bias, cfg, ev, keep)
            out = lum8 if rgb is None else _mmx_colour(rgb, lum8, ev, keep)
        else:
            lum = _vlsi_luminance(c, fc, cfg, ev, keep)
            out = _output_stage(cfg, lum, rgb, ev, keep)
        if rgb is None and cfg.arch in ("mmx", "mmx16"):
            ev.record("out", out, U8, keep=keep)
    ev.image = out.astype(np.uint8)
    return ev


def evaluate(p: ptm_mod.Ptm, light, cfg: DatapathConfig, trace: bool = False):
    """The uint8 (H, W, 3) image; with ``trace=True``, ``(image, Evaluation)``."""
    ev = run(p, light, cfg, trace)
    return (ev.image, ev) if trace else ev.image
