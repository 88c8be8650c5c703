"""The seed's third evaluation path, "Programmable Hardware: PTM coefficients stored in 2 textures;
calculate using dot products / multiplies / adds; single pass", as a fragment shader computes it in any
floating-point format (docs/shader.md). Every wire is a float format (`rtl_model._float`); every
operation rounds once into its output format.

Per frame (the vertex stage and the uniforms): the light (lu, lv) rounded into the vertex format, the
terms lu^2, lv^2, lu lv computed there, the five light terms passed to the fragment stage as varyings
(rounded into the fragment format), and the uniforms sigma_k = scale_k and beta_k = bias_k / 255 in the
fragment format. Per texel: the six coefficient bytes read as UNORM (c / 255, rounded once), centred
(t - beta), scaled (x sigma), two three-term dot products (fused multiply-adds where the config says
the compiler contracts), their sum L, the colour multiply L x R' (R' the colour byte read as UNORM),
and the 8-bit UNORM write round(clamp(x, 0, 1) x 255).

A `Stage` and not an `Architecture`: an architecture is a fixed-point evaluator on `DatapathConfig`'s
integer wires; the stage protocol takes any config dataclass and gives the golden set, the kernel
session and the registry's checks to a datapath whose wires are float formats (docs/extending.md).
"""

from __future__ import annotations

import dataclasses
from fractions import Fraction

import numpy as np

from .._errors import ConfigError
from .._float import FLOAT_FORMATS, FloatFormat, FloatRounding, add, fused_multiply_add, multiply, quantise
from .._float import format_spec, quantise_fraction
from .._formats import Format, Rounding
from .._wires import Wire, wire
from ._base import Stage, StageConfig, StageResult
from ._oracle import round_float, round_fraction, zero_product, zero_sum

__all__ = ["ShaderConfig", "SHADER_PRESETS", "SHADER", "ShaderStage", "shader_wires", "shader_registers",
           "run_shader", "oracle_texel", "unorm_table", "TEXEL_WIRES", "ShaderBound", "shader_bound", "unit_roundoff",
           "fits_fp32", "check_texels", "frame_light"]

F32 = FLOAT_FORMATS["fp32"]
U8 = Format.u(8)
RNE = FloatRounding.RNE
_CHUNK = 1 << 16  # texels per chunk of the model


def fits_fp32(fmt: FloatFormat) -> bool:
    """Every value of ``fmt`` is a float32 value, and a product of two of them is exact in float64 (the
    kernel carries every wire as a double; docs/shader.md)."""
    return (fmt.man_bits <= 23 and fmt.max_exponent <= 127 and fmt.min_exponent - fmt.man_bits >= -149
            and fmt.min_exponent <= 0 <= fmt.max_exponent)


@dataclasses.dataclass(frozen=True)
class ShaderConfig(StageConfig):
    """``vertex_fmt``: the light uniform and the light terms the vertex stage computes; ``fragment_fmt``:
    the varyings, the uniforms sigma and beta, the texture reads and every fragment operation;
    ``rounding``: every operation's and conversion's rounding direction; ``contract``: 1 where the
    compiler fuses each dot product's multiply-adds (one rounding each), 0 where every product and sum
    rounds; ``output_round``: the 8-bit UNORM write's rounding of clamp(x, 0, 1) x 255 to an integer
    (RND_CONV ties to even, Direct3D's rule; RND ties up)."""

    name: str = "shader-fp32"
    vertex_fmt: FloatFormat = F32
    fragment_fmt: FloatFormat = F32
    rounding: FloatRounding = RNE
    contract: int = 1
    output_round: Rounding = Rounding.RND_CONV

    def __post_init__(self) -> None:
        for f in ("vertex_fmt", "fragment_fmt"):
            fmt = getattr(self, f)
            self.need(isinstance(fmt, FloatFormat), f, f"{f} must be a float format (fp32, fp16, bf16, e5m2, e4m3 or "
                                                       f"e<E>m<M>), got {fmt!r}")
            self.need(fits_fp32(fmt), f, f"{f} {fmt.name} (e{fmt.exp_bits}m{fmt.man_bits}, bias {fmt.bias}) must lie "
                                         "inside float32 (at most 23 mantissa bits, exponents within float32's) and "
                                         "hold 1.0")
        self.need(isinstance(self.rounding, FloatRounding), "rounding", f"rounding {self.rounding!r} is not a float "
                                                                        "rounding direction (RNE, RNA, RTZ, RUP, RDN)")
        self.need(self.contract in (0, 1) and not isinstance(self.contract, bool), "contract",
                  f"contract {self.contract!r} must be 0 or 1")
        self.need(self.output_round in (Rounding.RND_CONV, Rounding.RND), "output_round",
                  f"output_round {getattr(self.output_round, 'name', self.output_round)}: the UNORM write rounds to "
                  "nearest, ties to even (RND_CONV) or up (RND)")


SHADER_PRESETS: dict[str, ShaderConfig] = {
    "shader-fp32": ShaderConfig(),
    # GLSL ES mediump everywhere, as a phone's fragment shader runs it: IEEE binary16 (the format every mediump
    # implementation with 16-bit ALUs uses; the spec's minimum is range 2^+-14, relative 2^-10)
    "shader-mediump": ShaderConfig("shader-mediump", FLOAT_FORMATS["fp16"], FLOAT_FORMATS["fp16"]),
    "shader-bf16": ShaderConfig("shader-bf16", FLOAT_FORMATS["bf16"], FLOAT_FORMATS["bf16"]),
}


def _fw(stage: str, when: str, fmt: FloatFormat, rounding: str, lanes: int = 1, **kw) -> Wire:
    return Wire(stage, when, fmt.bits, False, 0, rounding=rounding, overflow=_overflow_text(fmt), lanes=lanes,
                float_format=format_spec(fmt), **kw)


def _overflow_text(fmt: FloatFormat) -> str:
    if fmt.overflow == "saturate":
        return "largest finite (counted)"
    return "infinity (counted)" if fmt.infinities else "NaN (counted)"


#: The per-texel wires whose events are counted, in the kernel's event-mask order (bit i: wire i); ``out``
#: counts the bytes the UNORM write clamped (or read as NaN).
TEXEL_WIRES = ("centred", "coef", "products", "dot0_first", "dot0_mid", "dot0", "dot1_first", "dot1_mid", "dot1",
               "lum", "colour", "out")


def shader_wires(cfg: ShaderConfig) -> list[Wire]:
    """Every register and wire (docs/shader.md's table): float wires carry their bit patterns."""
    v, f, r = cfg.vertex_fmt, cfg.fragment_fmt, cfg.rounding.name
    fused = cfg.contract == 1
    first = ("a0 m0", "a3 m3") if fused else ("a0 m0 + a1 m1", "a3 m3 + a4 m4")
    rows = [
        _fw("light", "frame", v, f"{r} from float64 (lu, lv)", 2),
        _fw("terms", "frame", v, f"{r} (lu^2, lv^2, lu lv)", 3),
        _fw("varyings", "frame", f, f"{r} (m0..m4 into the fragment format; m5 = 1)", 5),
        _fw("sigma", "frame", f, f"{r} from float64 scale", 6),
        _fw("beta", "frame", f, f"{r} from bias / 255 exactly", 6),
        wire("in_coef", "texel", U8, rounding="the PTM's bytes (tex0.rgb = c0 c1 c2, tex1.rgb = c3 c4 c5)", lanes=6),
        wire("in_rgb", "texel", U8, rounding="the colour bytes (tex2.rgb)", lanes=3, lrgb_only=True),
        _fw("tex", "texel", f, f"{r} from c / 255 exactly (UNORM)", 6),
        _fw("centred", "texel", f, f"{r} (t - beta)", 6),
        _fw("coef", "texel", f, f"{r} (d x sigma)", 6),
    ]
    if fused:
        rows += [_fw("dot0_first", "texel", f, f"{r} (a0 m0)"), _fw("dot0_mid", "texel", f, f"{r} (fma a1 m1 + first)"),
                 _fw("dot0", "texel", f, f"{r} (fma a2 m2 + mid)"), _fw("dot1_first", "texel", f, f"{r} (a3 m3)"),
                 _fw("dot1_mid", "texel", f, f"{r} (fma a4 m4 + first)"), _fw("dot1", "texel", f, f"{r} (fma a5 1 + mid)")]
    else:
        rows += [_fw("products", "texel", f, f"{r} (a_k m_k)", 6),
                 _fw("dot0_mid", "texel", f, f"{r} ({first[0]})"), _fw("dot0", "texel", f, f"{r} (mid + a2 m2)"),
                 _fw("dot1_mid", "texel", f, f"{r} ({first[1]})"), _fw("dot1", "texel", f, f"{r} (mid + a5 m5)")]
    rows += [
        _fw("lum", "texel", f, f"{r} (dot0 + dot1)"),
        _fw("rgb_unorm", "texel", f, f"{r} from R / 255 exactly (UNORM)", 3, lrgb_only=True),
        _fw("colour", "texel", f, f"{r} (L x R')", 3, lrgb_only=True),
        wire("out", "texel", U8, rounding=f"{cfg.output_round.name} of clamp(x, 0, 1) x 255 (NaN: 0)",
             overflow="clamped to 0..255 (counted)", lanes=3),
    ]
    return rows


def unorm_table(fmt: FloatFormat, rounding: FloatRounding) -> tuple[np.ndarray, np.ndarray]:
    """(bits, values) of every byte c read as UNORM: c / 255 rounded once into ``fmt``."""
    return quantise_fraction([Fraction(c, 255) for c in range(256)], fmt, rounding)


def shader_registers(cfg: ShaderConfig, scale, bias, lu: float, lv: float) -> dict:
    """The frame's registers, each as (bits uint64, values float64): ``light`` (2,) and ``terms`` (3,) in the
    vertex format, ``varyings`` (5,) (m0..m4 in the fragment format), ``sigma`` and ``beta`` (6,); and
    ``events``: overflows by register."""
    v, f, r = cfg.vertex_fmt, cfg.fragment_fmt, cfg.rounding
    for name, x in (("lu", lu), ("lv", lv)):
        if not np.isfinite(x):
            raise ConfigError(f"{cfg.name}: light {name} = {x} is not finite", field="light")
    light = quantise(np.array([lu, lv], np.float64), v, r, overflow=True)
    lq = light[1]
    t = multiply(np.array([lq[0], lq[1], lq[0]]), np.array([lq[0], lq[1], lq[1]]), v, v, v, r, overflow=True)
    m = np.concatenate([t[1], lq])
    vary = quantise(m, f, r, overflow=True)
    sigma = quantise(np.asarray(scale, np.float64), f, r, overflow=True)
    beta = quantise_fraction([Fraction(int(b), 255) for b in bias], f, r)
    events = {"light": int(light[2].sum()), "terms": int(t[2].sum()), "varyings": int(vary[2].sum()),
              "sigma": int(sigma[2].sum()), "beta": int(np.count_nonzero(~np.isfinite(beta[1])))}
    return {"light": light[:2], "terms": t[:2], "varyings": vary[:2], "sigma": sigma[:2], "beta": beta, "events": events}


def check_texels(cfg: ShaderConfig, coeffs, rgb, bias) -> tuple[np.ndarray, bool]:
    """The texels every engine takes: ``coeffs`` uint8 (k, 6) with ``rgb`` uint8 (k, 3), or (k, 3, 6) for an
    RGB PTM (``rgb`` unused); integer biases. Returns (coeffs, whether it is an RGB PTM's)."""
    c = np.asarray(coeffs)
    if c.dtype != np.uint8 or c.shape[-1] != 6 or c.ndim not in (2, 3) or (c.ndim == 3 and c.shape[1] != 3):
        raise ConfigError(f"coeffs must be uint8 (k, 6) or (k, 3, 6), got {c.dtype} {c.shape}", field="coeffs")
    rgb_ptm = c.ndim == 3
    if not rgb_ptm:
        r = None if rgb is None else np.asarray(rgb)
        if r is None or r.dtype != np.uint8 or r.shape != (c.shape[0], 3):
            got = "none" if r is None else f"{r.dtype} {r.shape}"
            raise ConfigError(f"an LRGB shader run needs rgb uint8 ({c.shape[0]}, 3) beside coeffs ({c.shape[0]}, 6), "
                              f"got {got}", field="rgb")
    _check_bias(cfg, bias)
    return c, rgb_ptm


def _check_bias(cfg: ShaderConfig, bias) -> None:
    bad = [i for i, b in enumerate(bias) if int(b) != b]
    if bad:
        raise ConfigError(f"{cfg.name}: bias[{bad[0]}] = {bias[bad[0]]} is not an integer", field="bias")


def _unorm8(x: np.ndarray, rounding: Rounding) -> tuple[np.ndarray, np.ndarray]:
    """The 8-bit UNORM write: NaN gives 0, clamp to [0, 1], x 255 exactly (x has at most 24 significant bits:
    x 255 is exact in float64), rounded to an integer; (bytes, clamped mask)."""
    nan = np.isnan(x)
    y = np.clip(np.where(nan, 0.0, x), 0.0, 1.0) * 255.0
    fl = np.floor(y)
    rem = y - fl
    up = (rem > 0.5) | ((rem == 0.5) & ((fl % 2 == 1) if rounding is Rounding.RND_CONV else True))
    return (fl + up).astype(np.int64), nan | (x < 0) | (x > 1)


def run_shader(cfg: ShaderConfig, coeffs, rgb, scale, bias, lu: float, lv: float, trace: bool = False,
               registers: dict | None = None) -> StageResult:
    """The shader on texels: ``coeffs`` uint8 (k, 6) (an RGB PTM's (k, 3, 6): one luminance per channel and no
    colour stage), ``rgb`` uint8 (k, 3) or None, the PTM's ``scale`` and ``bias`` (6,), the light (lu, lv).
    ``out`` (k, 3) the bytes; ``events`` by wire: the texels where it overflowed in some lane (``out``: where
    the write clamped a value outside [0, 1] or NaN), and each frame register's overflowed lanes;
    ``stages`` every texel wire's bit patterns when traced; ``registers`` the frame's (bits)."""
    c, rgb_ptm = check_texels(cfg, coeffs, rgb, bias)
    regs = registers if registers is not None else shader_registers(cfg, scale, bias, lu, lv)
    f, r = cfg.fragment_fmt, cfg.rounding
    tex_bits, tex_vals = unorm_table(f, r)
    events = dict.fromkeys(TEXEL_WIRES, 0)
    events.update(regs["events"])
    stages: dict = {}
    outs = []
    for s in range(0, max(1, c.shape[0]), _CHUNK):
        chunk_rgb = None if rgb_ptm else np.asarray(rgb)[s:s + _CHUNK]
        out, st = _texels(cfg, c[s:s + _CHUNK], chunk_rgb, regs, tex_bits, tex_vals, events, trace)
        outs.append(out)
        for k, val in st.items():
            stages.setdefault(k, []).append(val)
    out = np.concatenate(outs) if outs else np.zeros((0, 3), np.int64)
    stages = {k: np.concatenate(v) for k, v in stages.items()}
    if trace:
        stages["in_coef"] = c.astype(np.int64)
        if not rgb_ptm:
            stages["in_rgb"] = np.asarray(rgb).astype(np.int64)
    reg_bits = {k: regs[k][0].astype(np.int64) for k in ("light", "terms", "varyings", "sigma", "beta")}
    return StageResult(out, events, stages, reg_bits)


def _texels(cfg, c, rgb, regs, tex_bits, tex_vals, events, trace):
    f, r = cfg.fragment_fmt, cfg.rounding
    st = {}

    def rec(name, res):
        bits, vals, over = res
        events[name] += int(np.count_nonzero(over.reshape(over.shape[0], -1).any(axis=1)))
        if trace:
            st[name] = bits.astype(np.int64)
        return vals

    ci = c.astype(np.intp)
    t = tex_vals[ci]
    if trace:
        st["tex"] = tex_bits[ci].astype(np.int64)
    d = rec("centred", add(t, -regs["beta"][1], f, r, overflow=True))
    a = rec("coef", multiply(d, regs["sigma"][1], f, f, f, r, overflow=True))
    m = np.append(regs["varyings"][1], 1.0)
    if cfg.contract:
        p0 = rec("dot0_first", multiply(a[..., 0], m[0], f, f, f, r, overflow=True))
        s1 = rec("dot0_mid", fused_multiply_add(a[..., 1], m[1], p0, f, f, f, r, overflow=True))
        d0 = rec("dot0", fused_multiply_add(a[..., 2], m[2], s1, f, f, f, r, overflow=True))
        p3 = rec("dot1_first", multiply(a[..., 3], m[3], f, f, f, r, overflow=True))
        s4 = rec("dot1_mid", fused_multiply_add(a[..., 4], m[4], p3, f, f, f, r, overflow=True))
        d1 = rec("dot1", fused_multiply_add(a[..., 5], m[5], s4, f, f, f, r, overflow=True))
    else:
        p = rec("products", multiply(a, m, f, f, f, r, overflow=True))
        s1 = rec("dot0_mid", add(p[..., 0], p[..., 1], f, r, overflow=True))
        d0 = rec("dot0", add(s1, p[..., 2], f, r, overflow=True))
        s4 = rec("dot1_mid", add(p[..., 3], p[..., 4], f, r, overflow=True))
        d1 = rec("dot1", add(s4, p[..., 5], f, r, overflow=True))
    lum = rec("lum", add(d0, d1, f, r, overflow=True))
    if rgb is None:  # an RGB PTM: each channel's own luminance is its output
        x = lum
    else:
        ri = np.asarray(rgb).astype(np.intp)
        if trace:
            st["rgb_unorm"] = tex_bits[ri].astype(np.int64)
        x = rec("colour", multiply(lum[:, None], tex_vals[ri], f, f, f, r, overflow=True))
    out, clamped = _unorm8(x, cfg.output_round)
    events["out"] += int(np.count_nonzero(clamped.reshape(clamped.shape[0], -1).any(axis=1)))
    if trace:
        st["out"] = out
    return out, st


def oracle_texel(cfg: ShaderConfig, c: list[int], rgb: list[int] | None, scale, bias, lu: float, lv: float,
                 wires: dict | None = None) -> list[int]:
    """One texel's output bytes from the document, every operation an exact `Fraction` rounded the slow way
    (`round_float`: comparisons on rationals); shares nothing with `run_shader`. An RGB texel: ``c`` three
    lists of six and ``rgb`` None. ``wires``: a dict to fill with every texel wire's values (float64; an RGB
    texel's per channel), by the wire table's names."""
    v, f, r = cfg.vertex_fmt, cfg.fragment_fmt, cfg.rounding
    seen = wires if wires is not None else {}

    def q(x, fmt, zero=0.0):
        return round_float(x, fmt, r, zero)

    def finite(*xs):
        return all(np.isfinite(x) for x in xs)

    def put(name, x):
        seen.setdefault(name, []).append(x)
        return x

    # Where an operand is infinite or NaN (an overflow upstream), IEEE 754's float arithmetic says what the
    # result is (inf - inf and inf x 0 are NaN), and rounding it into the format maps the special value.
    def fadd(x, y):
        return q(Fraction(x) + Fraction(y), f, zero_sum(x, y, r)) if finite(x, y) else q(x + y, f)

    def fmul(x, y, fmt=f):
        return q(Fraction(x) * Fraction(y), fmt, zero_product(x, y)) if finite(x, y) else q(x * y, fmt)

    def ffma(x, y, z):
        if finite(x, y, z):
            return q(Fraction(x) * Fraction(y) + Fraction(z), f, zero_sum(zero_product(x, y), z, r))
        return q(x * y + z, f)

    lq = [q(Fraction(lu), v, float(lu)), q(Fraction(lv), v, float(lv))]  # a zero keeps its sign
    terms = [fmul(lq[0], lq[0], v), fmul(lq[1], lq[1], v), fmul(lq[0], lq[1], v), lq[0], lq[1]]
    m = [q(x if not np.isfinite(x) else Fraction(x), f, x) for x in terms] + [1.0]
    sigma = [q(Fraction(float(s)), f) for s in scale]
    beta = [q(Fraction(int(b), 255), f) for b in bias]

    def luminance(cs):
        t = [put("tex", q(Fraction(int(x), 255), f)) for x in cs]
        a = [put("coef", fmul(put("centred", fadd(t[k], -beta[k])), sigma[k])) for k in range(6)]
        if cfg.contract:
            mid0 = put("dot0_mid", ffma(a[1], m[1], put("dot0_first", fmul(a[0], m[0]))))
            d0 = put("dot0", ffma(a[2], m[2], mid0))
            mid1 = put("dot1_mid", ffma(a[4], m[4], put("dot1_first", fmul(a[3], m[3]))))
            d1 = put("dot1", ffma(a[5], m[5], mid1))
        else:
            p = [put("products", fmul(a[k], m[k])) for k in range(6)]
            d0 = put("dot0", fadd(put("dot0_mid", fadd(p[0], p[1])), p[2]))
            d1 = put("dot1", fadd(put("dot1_mid", fadd(p[3], p[4])), p[5]))
        return put("lum", fadd(d0, d1))

    if rgb is None:
        xs = [luminance(cs) for cs in c]
    else:
        lum = luminance(c)
        xs = [put("colour", fmul(lum, put("rgb_unorm", q(Fraction(int(x), 255), f)))) for x in rgb]
    out = []
    for x in xs:
        if x != x:  # NaN
            out.append(0)
            continue
        y = min(max(Fraction(x) if np.isfinite(x) else Fraction(1 if x > 0 else 0), Fraction(0)), Fraction(1)) * 255
        out.append(round_fraction(y, cfg.output_round))
    return out


def unit_roundoff(fmt: FloatFormat, rounding: FloatRounding) -> tuple[float, float]:
    """(u, eta): one rounding into ``fmt`` of an exact z (no overflow) is off by at most u |z| + eta. Nearest:
    u = 2^-(M+1), eta = half the subnormals' spacing 2^(emin - M - 1); directed: twice each; flushing
    subnormals: eta = 2^emin (a flushed value is below the smallest normal)."""
    nearest = rounding in (FloatRounding.RNE, FloatRounding.RNA)
    u = 2.0 ** (-fmt.man_bits - (1 if nearest else 0))
    eta = 2.0 ** (fmt.min_exponent - fmt.man_bits - (1 if nearest else 0)) if fmt.subnormals else 2.0 ** fmt.min_exponent
    return u, eta


class _Err:
    """A value's bound: |exact| <= v, |computed - exact| <= e (float64 arithmetic on bounds, each step
    widened by a relative 2^-50 so that its own rounding cannot make it too small)."""

    W = 1.0 + 2.0 ** -50

    def __init__(self, v: float, e: float = 0.0):
        self.v, self.e = v, e

    def __add__(self, o: "_Err") -> "_Err":
        return _Err((self.v + o.v) * self.W, (self.e + o.e) * self.W)

    def __mul__(self, o: "_Err") -> "_Err":
        return _Err(self.v * o.v * self.W, (self.e * o.v + self.v * o.e + self.e * o.e) * self.W)

    def rounded(self, fmt: FloatFormat, rounding: FloatRounding) -> "_Err":
        u, eta = unit_roundoff(fmt, rounding)
        return _Err(self.v, (self.e + u * (self.v + self.e) + eta) * self.W)


@dataclasses.dataclass(frozen=True)
class ShaderBound:
    """``lsb``: the bound on |output - canonical reference| in output LSBs for every texel of a frame whose
    run counted no overflow (docs/shader.md, "Error bound"); ``lum_error``: the bound on |L - L*| in the
    normalised luminance (L* = the reference's L / 255); ``parts``: each stage's error bound."""

    lsb: int
    lum_error: float
    parts: dict

    def covers(self, events: dict) -> bool:
        """Whether a run with these events is in the bound's domain: nothing overflowed (a clamped write is
        allowed: clamping cannot widen a difference)."""
        return not any(v for k, v in events.items() if k != "out")


def shader_bound(cfg: ShaderConfig, scale, bias, lu: float, lv: float, r_max: int | None) -> ShaderBound:
    """The worst-case error of ``cfg`` for a frame, over every coefficient byte: each rounding costs u |z| +
    eta of its exact value z (`unit_roundoff`), propagated through the datapath's operations with the
    exact values' magnitudes bounded by the frame (|c - b| <= max(b, 255 - b), the light terms exactly).
    ``r_max``: the largest colour byte (None for an RGB PTM: no colour stage)."""
    v, f, r = cfg.vertex_fmt, cfg.fragment_fmt, cfg.rounding
    light = [_Err(abs(float(lu))).rounded(v, r), _Err(abs(float(lv))).rounded(v, r)]
    terms = [(light[0] * light[0]).rounded(v, r), (light[1] * light[1]).rounded(v, r),
             (light[0] * light[1]).rounded(v, r), light[0], light[1]]
    m = [t.rounded(f, r) for t in terms] + [_Err(1.0)]
    parts = {}
    products = []
    for k in range(6):
        b = int(bias[k])
        t = _Err(1.0).rounded(f, r)  # c / 255 <= 1
        beta = _Err(abs(b) / 255).rounded(f, r)
        d = _Err(max(abs(b), abs(255 - b)) / 255, t.e + beta.e).rounded(f, r)  # |c - b| / 255, both inputs' errors
        sigma = _Err(abs(float(scale[k]))).rounded(f, r)
        a = (d * sigma).rounded(f, r)
        products.append(a * m[k])
    if cfg.contract:
        d0 = (products[0].rounded(f, r) + products[1]).rounded(f, r)
        d0 = (d0 + products[2]).rounded(f, r)
        d1 = (products[3].rounded(f, r) + products[4]).rounded(f, r)
        d1 = (d1 + products[5]).rounded(f, r)
    else:
        p = [x.rounded(f, r) for x in products]
        d0 = ((p[0] + p[1]).rounded(f, r) + p[2]).rounded(f, r)
        d1 = ((p[3] + p[4]).rounded(f, r) + p[5]).rounded(f, r)
    lum = (d0 + d1).rounded(f, r)
    parts["lum"] = lum.e
    if r_max is None:
        out = lum
    else:
        out = (lum * _Err(r_max / 255).rounded(f, r)).rounded(f, r)
        parts["colour"] = out.e
    # Both the write and the reference round once (0.5 LSB each, ties apart); clamping cannot widen it.
    total = 255.0 * out.e + 1.0
    parts["total_lsb"] = total
    lsb = 255 if not np.isfinite(total) else min(255, int(np.floor(total * (1 + 2.0 ** -40))))
    return ShaderBound(lsb, lum.e, parts)


class ShaderStage(Stage):
    """A fragment shader's PTM evaluation in float formats (the seed's programmable-hardware path)."""

    name, title, config_type, presets = "shader", "shader datapath", ShaderConfig, SHADER_PRESETS
    doc = ("docs/shader.md", "The shader datapath")
    kernel = "ptm_shader.cl"
    no_rtl = ("no RTL yet: a float unit (alignment shifter, leading-zero count, normalise and round per operation) is not "
              "generated from the wire table yet; docs/shader.md says what one needs")
    takes = "LRGB"
    wires, oracle = staticmethod(shader_wires), staticmethod(oracle_texel)

    def preset(self, name: str | None = None):
        return super().preset(name or "shader-fp32")

    def run(self, cfg, coeffs, rgb, scale, bias, lu, lv, trace: bool = False) -> StageResult:
        return run_shader(cfg, coeffs, rgb, scale, bias, lu, lv, trace)

    def run_ptm(self, cfg, p, light, trace: bool = False) -> StageResult:
        """The shader on a whole PTM (LRGB or RGB) under a frame light (lu, lv): ``out`` (H, W, 3) uint8."""
        lu, lv = frame_light(cfg, light)
        h, w = p.height, p.width
        if p.kind == "LRGB":
            res = run_shader(cfg, p.coeffs.reshape(-1, 6), p.rgb.reshape(-1, 3), p.scale, p.bias, lu, lv, trace)
        else:
            res = run_shader(cfg, p.coeffs.reshape(-1, 3, 6), None, p.scale, p.bias, lu, lv, trace)
        return dataclasses.replace(res, out=res.out.reshape(h, w, 3).astype(np.uint8))

    #: A frame reads six coefficient bytes and three colour bytes, and writes three bytes and a 16-bit event mask.
    bench_bytes = 14


def frame_light(cfg: ShaderConfig, light) -> tuple[float, float]:
    """The frame's (lu, lv) as floats, or a refusal naming the light."""
    try:
        lu, lv = (float(x) for x in light)
    except (TypeError, ValueError):
        raise ConfigError(f"{cfg.name} takes one frame light (lu, lv), got {light!r}", field="light") from None
    return lu, lv


SHADER = ShaderStage()
