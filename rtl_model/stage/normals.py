"""The normals datapath: a PTM texel's surface normal in fixed point (docs/reflectance.md,
"Fixed point: the normals datapath"). Not an evaluation architecture (it takes no light): its
own config, stage model, scalar oracle (`oracle_texel`) and wire table.

Per texel: centred coefficients c_i - b_i (s9; an RGB PTM's, with ``channels`` 3: the three
channels' bytes summed, less 3 b_i, s11), times the per-PTM scale register (exact),
the determinant and the two numerators (exact products), the concavity test, two signed
divisions with ``quot_frac`` fraction bits (rounded, saturated), the inside-the-disk test
on the quotients, ``z = sqrt(1 - lu^2 - lv^2)`` (exact digit recurrence or a table), and
the normal-map bytes. Texels whose maximum is not an interior stationary point are flagged
(``valid = 0``): the rim maximum is out of the hardware's scope and left to software.
"""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction

import numpy as np

from .._errors import ConfigError
from .._formats import Format, Rounding, round_up
from .._wires import Wire, wire
from ._base import Stage, StageBench, StageConfig, StageResult, scale_bias_registers
from ._oracle import round_fraction

__all__ = ["NormalsConfig", "NORMALS_PRESETS", "NORMALS", "NormalsStage", "run_normals", "oracle_texel",
           "normals_wires", "registers", "sqrt_table", "centred_bits", "coef_bits", "numerator_bits", "det_bits",
           "check_input"]

SQRT_MODES = ("exact", "table")
#: The largest root table (2^20 + 1 entries): beyond it the table is no cheaper than the recurrence.
MAX_TABLE_BITS = 20


@dataclasses.dataclass(frozen=True)
class NormalsConfig(StageConfig):
    """``scale_fmt``: the unsigned scale registers; ``quot_frac``: the quotients' fraction bits F
    (wires s2.F), rounded with ``div_round``; ``sqrt``: "exact" (a digit recurrence: floor or,
    with ``sqrt_round`` RND, nearest) or "table" (2^``sqrt_table_bits`` + 1 entries over
    1 - lu^2 - lv^2, each the nearest z); z is u1.F. ``channels``: 1, an LRGB PTM's luminance
    coefficients; 3, an RGB PTM's three channels summed per coefficient (the mean polynomial's
    maximum, two more bits on every wire from the centred coefficients on)."""

    name: str = "normals"
    scale_fmt: Format = Format.u(4, 12)
    quot_frac: int = 12
    div_round: Rounding = Rounding.RND
    sqrt: str = "exact"
    sqrt_round: Rounding = Rounding.RND
    sqrt_table_bits: int = 8
    channels: int = 1

    def __post_init__(self) -> None:
        sf, f = self.scale_fmt, self.quot_frac
        self.need(self.channels in (1, 3), "channels",
                  f"channels {self.channels!r}: 1 (an LRGB PTM's luminance) or 3 (an RGB PTM's channels summed)")
        self.need(not sf.signed and 1 <= sf.bits <= 20, "scale_fmt",
                  f"scale_fmt {sf} must be unsigned, 1..20 bits (the numerators' products must fit the host's 62 bits)")
        self.need_int("quot_frac", 1, 20)
        self.need(numerator_bits(self) + f <= 63, "quot_frac",
                  f"a numerator ({numerator_bits(self)} bits) shifted by quot_frac {f} exceeds the host's 63 bits; "
                  "narrow scale_fmt or quot_frac")
        self.need(self.sqrt in SQRT_MODES, "sqrt", f"sqrt {self.sqrt!r} is not one of {', '.join(SQRT_MODES)}")
        self.need(self.sqrt_round in (Rounding.TRN, Rounding.RND), "sqrt_round",
                  f"sqrt_round {getattr(self.sqrt_round, 'name', self.sqrt_round)}: the recurrence floors (TRN) or "
                  "rounds to nearest (RND; a tie cannot occur)")
        k_max = min(2 * f, MAX_TABLE_BITS) if self.sqrt == "table" else MAX_TABLE_BITS  # unused by the exact root
        self.need(isinstance(self.sqrt_table_bits, int) and 1 <= self.sqrt_table_bits <= k_max, "sqrt_table_bits",
                  f"sqrt_table_bits {self.sqrt_table_bits!r} is outside 1..{k_max} (at most 2 quot_frac, and a ROM "
                  f"of 2^{MAX_TABLE_BITS} + 1 entries at most)")


def centred_bits(cfg: NormalsConfig) -> int:
    """c - b is s9 (-255..255); an RGB PTM's c_r + c_g + c_b - 3 b is s11 (-765..765)."""
    return 9 if cfg.channels == 1 else 11


def coef_bits(cfg: NormalsConfig) -> int:
    """(c - b) x S exactly: s9 (s11) times u(sb) is s(9 + sb) (s(11 + sb))."""
    return centred_bits(cfg) + cfg.scale_fmt.bits


def numerator_bits(cfg: NormalsConfig) -> int:
    """a2 a4 - 2 a1 a3 and a2 a3 - 2 a0 a4: |a_i| < 2^(cb-1), so each product is below 2^(2 cb - 2)
    and the numerator below 3 x 2^(2 cb - 2): s(2 cb + 1)."""
    return 2 * coef_bits(cfg) + 1


def det_bits(cfg: NormalsConfig) -> int:
    """4 a0 a1 - a2^2, below 5 x 2^(2 cb - 2) in magnitude: s(2 cb + 2)."""
    return 2 * coef_bits(cfg) + 2


NORMALS_PRESETS = {
    "normals": NormalsConfig(),
    "normals-table": NormalsConfig(name="normals-table", quot_frac=10, sqrt="table", sqrt_table_bits=8),
    # u4.10 scales: with the channel sum's two more bits a numerator (2 x 25 + 1 bits) shifted by F = 12
    # still fits the host's 63 (u4.12 would need 67)
    "normals-rgb": NormalsConfig(name="normals-rgb", scale_fmt=Format.u(4, 10), channels=3),
}


def normals_wires(cfg: NormalsConfig) -> list[Wire]:
    """Every wire: width, signedness, fraction bits, rounding, overflow."""
    sf, f = cfg.scale_fmt, cfg.quot_frac
    cb, nb, db = coef_bits(cfg), numerator_bits(cfg), det_bits(cfg)
    q = Format(f + 2, f, True)
    if cfg.channels == 1:
        front = [wire("centred", "texel", Format.s(9), rounding="exact", note="c - b (-255..255)", lanes=5)]
    else:
        front = [wire("bias3", "ptm", Format.u(10), rounding="exact", note="3 b (0..765)", lanes=5),
                 wire("sum", "texel", Format.u(10), rounding="exact", note="c_r + c_g + c_b (0..765)", lanes=5),
                 wire("centred", "texel", Format.s(11), rounding="exact", note="sum - 3 b (-765..765)", lanes=5)]
    return [
        wire("scale", "ptm", sf, rounding="RND (exact)", overflow="refused if it does not fit", lanes=5),
        wire("bias", "ptm", Format.u(8), rounding="exact", overflow="refused outside 0..255", lanes=5),
        *front,
        wire("coeffs", "texel", Format(cb, sf.frac_bits, True), rounding="exact", note="centred x S", lanes=5),
        wire("det", "texel", Format(db, 2 * sf.frac_bits, True), rounding="exact", note="4 a0 a1 - a2^2"),
        wire("num", "texel", Format(nb, 2 * sf.frac_bits, True), rounding="exact",
             note="a2 a4 - 2 a1 a3, a2 a3 - 2 a0 a4", lanes=2),
        wire("concave", "texel", Format.u(1), note="det > 0 and a0 < 0"),
        wire("quot", "texel", q, rounding=f"{cfg.div_round.name} (exact division)",
             overflow="SAT (counted; the texel is then not valid)", lanes=2),
        wire("r2", "texel", Format(2 * f + 4, 2 * f, False), rounding="exact", note="lu^2 + lv^2"),
        wire("valid", "texel", Format.u(1), note="concave, no quotient saturated, lu^2 + lv^2 <= 1"),
        wire("z", "texel", Format(f + 1, f, False),
             rounding=(f"{cfg.sqrt_round.name} (exact digit recurrence)" if cfg.sqrt == "exact"
                       else f"table of 2^{cfg.sqrt_table_bits} + 1 entries (each RND), index floor"),
             note="sqrt(1 - lu^2 - lv^2)"),
        wire("out", "texel", Format.u(8), rounding="RND: 255 (x + 1) / 2", overflow="SAT (cannot: |x| <= 1)",
             lanes=3),
    ]


def registers(cfg: NormalsConfig, scale, bias) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """The per-PTM registers (scale S_0..S_4 raw, biases b_0..b_4); ConfigError where the datapath
    cannot take this PTM (any engine refuses alike)."""
    return scale_bias_registers(cfg.name, cfg.scale_fmt, scale, bias, 5)


def _round_div(n: np.ndarray, d: np.ndarray, mode: Rounding) -> np.ndarray:
    """n / d for d > 0, rounded by ``mode`` exactly (int64)."""
    q = np.floor_divide(n, d)
    r = n - q * d  # 0 <= r < d
    return q + np.asarray(round_up(mode, n < 0, q, 2 * r, d)).astype(np.int64)


def _isqrt(t: np.ndarray) -> np.ndarray:
    """floor(sqrt(t)) exactly for 0 <= t < 2^52: float64's sqrt, then corrected by one either way."""
    s = np.floor(np.sqrt(t.astype(np.float64))).astype(np.int64)
    s -= (s * s > t).astype(np.int64)
    s += ((s + 1) * (s + 1) <= t).astype(np.int64)
    return s


def _sqrt_stage(cfg: NormalsConfig, t: np.ndarray) -> np.ndarray:
    """z raw (u1.F) from t = 2^(2F) - r2 >= 0 (2F fraction bits)."""
    f = cfg.quot_frac
    if cfg.sqrt == "exact":
        if cfg.sqrt_round is Rounding.TRN:
            return _isqrt(t)
        return (_isqrt(4 * t) + 1) >> 1  # nearest: sqrt(4t) is never an odd integer's half (4t is even)
    k = cfg.sqrt_table_bits
    s = 2 * f - k
    table = sqrt_table(cfg)
    return table[t >> s]


def sqrt_table(cfg: NormalsConfig) -> np.ndarray:
    """Entry i: the nearest u1.F to sqrt(i 2^s / 2^(2F)), s = 2F - k, for i = 0..2^k."""
    k, f = cfg.sqrt_table_bits, cfg.quot_frac
    s = 2 * f - k
    i = np.arange((1 << k) + 1, dtype=np.int64)
    return (_isqrt(4 * (i << s)) + 1) >> 1


def _out_bytes(x: np.ndarray, f: int) -> np.ndarray:
    """RND(255 (x + 2^F) / 2^(F+1)) saturated to 0..255: the normal-map byte of x (F fraction bits)."""
    v = (255 * (x + (1 << f)) + (1 << f)) >> (f + 1)
    return np.clip(v, 0, 255)


def _stages(cfg: NormalsConfig, c: np.ndarray, S, b) -> dict:
    """Every wire for coefficient bytes c (k, 5) int64 (an RGB config's: (k, 3, 5)): the document's
    stages in order."""
    f = cfg.quot_frac
    front = {}
    if cfg.channels == 3:
        bias3 = 3 * np.array(b, dtype=np.int64)
        total = c[:, 0] + c[:, 1] + c[:, 2]
        front = {"sum": total}
        centred = total - bias3
    else:
        centred = c - np.array(b, dtype=np.int64)
    a = centred * np.array(S, dtype=np.int64)
    a0, a1, a2, a3, a4 = (a[:, i] for i in range(5))
    det = 4 * a0 * a1 - a2 * a2
    nu = a2 * a4 - 2 * a1 * a3
    nv = a2 * a3 - 2 * a0 * a4
    concave = (det > 0) & (a0 < 0)
    d = np.where(concave, det, 1)  # the divider's result is ignored where not concave
    qmax, qmin = (1 << (f + 1)) - 1, -(1 << (f + 1))
    qu, qv = _round_div(nu << f, d, cfg.div_round), _round_div(nv << f, d, cfg.div_round)
    sat = concave & ((qu > qmax) | (qu < qmin) | (qv > qmax) | (qv < qmin))
    qu, qv = np.clip(qu, qmin, qmax), np.clip(qv, qmin, qmax)
    r2 = qu * qu + qv * qv
    one = 1 << (2 * f)
    valid = concave & ~sat & (r2 <= one)
    t = np.where(valid, one - r2, 0)
    z = _sqrt_stage(cfg, t)
    flat = np.array([128, 128, 255], dtype=np.int64)
    out = np.stack([_out_bytes(qu, f), _out_bytes(qv, f), _out_bytes(z, f)], axis=1)
    out = np.where(valid[:, None], out, flat)
    return {**front, "centred": centred, "coeffs": a, "det": det, "num": np.stack([nu, nv], axis=1),
            "concave": concave.astype(np.int64), "quot": np.stack([qu, qv], axis=1), "r2": r2,
            "valid": valid.astype(np.int64), "z": z, "out": out, "_saturated": sat}


#: Texels per chunk of the untraced model (its int64 temporaries stay in L2), on every core.
_CHUNK = 1 << 15


def check_input(cfg: NormalsConfig, coeffs, kind: str | None = None) -> None:
    """ConfigError unless ``coeffs`` is what the config takes: channels 1, an LRGB PTM's (..., 6);
    channels 3, an RGB PTM's (..., 3, 6). ``kind``: the PTM's ("LRGB" or "RGB") where the array comes
    from one; it decides (an LRGB PTM 3 texels wide is (H, 3, 6) too); without it a (..., 3, 6) array
    is taken as RGB texels for channels 3."""
    shape = np.shape(coeffs)
    rgb = (kind == "RGB") if kind is not None else (len(shape) >= 3 and shape[-2:] == (3, 6))
    if kind == "RGB" and not (len(shape) >= 3 and shape[-2:] == (3, 6)):
        raise ConfigError(f"an RGB PTM's coefficients are (..., 3, 6), got {shape}", field="format")
    if not shape or shape[-1] != 6:
        raise ConfigError(f"coefficients are (..., 6) bytes, got {shape}", field="format")
    if cfg.channels == 1 and (kind == "RGB" or (kind is None and len(shape) == 4 and rgb)):  # (H, W, 3, 6): RGB
        raise ConfigError(f"{cfg.name} takes an LRGB PTM's luminance coefficients (..., 6); an RGB PTM's three "
                          "channels need channels=3 (the normals-rgb preset)", field="format")
    if cfg.channels == 3 and not rgb:
        raise ConfigError(f"{cfg.name} sums an RGB PTM's three channels (..., 3, 6); an LRGB PTM needs "
                          "channels=1 (the normals or normals-table preset)", field="format")


def run_normals(cfg: NormalsConfig, coeffs: np.ndarray, scale, bias, trace: bool = False,
                carry: bool = False, kind: str | None = None) -> StageResult:
    """The datapath on coefficient bytes (..., 6) (an LRGB PTM's; five are used; channels 3: an RGB PTM's
    (..., 3, 6)) with the PTM's scale and
    bias: ``out`` uint8 (..., 3) normal-map bytes (valid texels; (128, 128, 255) elsewhere), ``valid``
    bool (...), ``carry`` the quot wire (..., 2) and z (...) raw int64 (the diffuse-gain stage's and the
    specular unit's inputs; kept untraced only with ``carry``), ``events`` {"quot": saturated quotients,
    "invalid": texels not valid}. Without ``trace`` it runs in chunks on every core (the same operations)."""
    from .._fast import map_chunks

    S, b = registers(cfg, scale, bias)
    check_input(cfg, coeffs, kind)
    shape = coeffs.shape[:-1] if cfg.channels == 1 else coeffs.shape[:-2]
    c = coeffs.reshape(-1, 6)[:, :5] if cfg.channels == 1 else coeffs.reshape(-1, 3, 6)[:, :, :5]
    regs = {"scale": S, "bias": b}
    if trace:
        st = _stages(cfg, c.astype(np.int64), S, b)
        sat = st.pop("_saturated")
        out, valid = st["out"].astype(np.uint8), st["valid"].astype(bool)
        return StageResult(out.reshape(shape + (3,)), {"quot": int(np.count_nonzero(sat)),
                                                       "invalid": int(np.count_nonzero(~valid))},
                           st, regs, valid.reshape(shape),
                           {"quot": st["quot"].reshape(shape + (2,)), "z": st["z"].reshape(shape)})
    n = c.shape[0]
    out, valid = np.empty((n, 3), np.uint8), np.empty(n, bool)
    quot = np.empty((n, 2), np.int64) if carry else None
    zs = np.empty(n, np.int64) if carry else None

    def chunk(s0, s1):
        st = _stages(cfg, c[s0:s1].astype(np.int64), S, b)
        out[s0:s1] = st["out"]
        valid[s0:s1] = st["valid"].astype(bool)
        if carry:
            quot[s0:s1] = st["quot"]
            zs[s0:s1] = st["z"]
        return {"quot": int(np.count_nonzero(st["_saturated"]))}

    events = map_chunks(n, chunk, _CHUNK)
    kept = {"quot": quot.reshape(shape + (2,)), "z": zs.reshape(shape)} if carry else {}
    return StageResult(out.reshape(shape + (3,)), {"quot": events.get("quot", 0),
                                                   "invalid": int(np.count_nonzero(~valid))},
                       {}, regs, valid.reshape(shape), kept)


# ---------------------------------------------------------------------------
# the scalar oracle: one texel, Python integers and Fractions, from the document
# ---------------------------------------------------------------------------
def oracle_texel(cfg: NormalsConfig, c: list, scale, bias) -> tuple[tuple[int, int, int], bool]:
    """One texel's (out bytes, valid), read from docs/reflectance.md with exact rationals; ``c`` its
    coefficient bytes (channels 3: three lists, red, green, blue)."""
    sf, f = cfg.scale_fmt, cfg.quot_frac
    S = [round_fraction(Fraction(float(s)) * 2 ** sf.frac_bits, Rounding.RND) for s in list(scale)[:5]]
    if cfg.channels == 3:
        centred = [sum(int(ch[i]) for ch in c) - 3 * int(bias[i]) for i in range(5)]
    else:
        centred = [int(c[i]) - int(bias[i]) for i in range(5)]
    a = [Fraction(centred[i] * S[i], 2 ** sf.frac_bits) for i in range(5)]
    det = 4 * a[0] * a[1] - a[2] ** 2
    if not (det > 0 and a[0] < 0):
        return (128, 128, 255), False
    lu = round_fraction((a[2] * a[4] - 2 * a[1] * a[3]) / det * 2 ** f, cfg.div_round)
    lv = round_fraction((a[2] * a[3] - 2 * a[0] * a[4]) / det * 2 ** f, cfg.div_round)
    lim = 2 ** (f + 1)
    if not (-lim <= lu < lim and -lim <= lv < lim) or lu * lu + lv * lv > 4 ** f:
        return (128, 128, 255), False
    t = 4 ** f - lu * lu - lv * lv  # (1 - lu^2 - lv^2) in units of 2^-2F
    if cfg.sqrt == "exact":
        s = math.isqrt(t)
        if cfg.sqrt_round is Rounding.RND and (2 * s + 1) ** 2 <= 4 * t:  # sqrt(t) >= s + 1/2
            s += 1
        z = s
    else:
        shift = 2 * f - cfg.sqrt_table_bits
        idx = t >> shift
        y = idx << shift
        s = math.isqrt(y)
        z = s + 1 if (2 * s + 1) ** 2 <= 4 * y else s
    byte = lambda x: min(255, max(0, round_fraction(Fraction(255 * (x + 2 ** f), 2 ** (f + 1)), Rounding.RND)))
    return (byte(lu), byte(lv), byte(z)), True


class NormalsStage(Stage):
    """Not an evaluation architecture (it takes no light): a texel's surface normal from its luminance
    polynomial."""

    name, title, config_type, presets = "normals", "normals datapath", NormalsConfig, NORMALS_PRESETS
    doc = ("docs/reflectance.md", "Fixed point: the normals datapath")
    kernel, takes = "ptm_normals.cl", "config"  # channels 1: an LRGB PTM; 3: an RGB one (check_input)
    wires, run, oracle = staticmethod(normals_wires), staticmethod(run_normals), staticmethod(oracle_texel)

    def thresholds(self, cfg, st):
        # On the concave texels (the divider's result is used only there): the quotients' rounding, 2r - d
        # in half-LSBs of the quotient from the tie (r the remainder of num 2^F / det); their saturation
        # to s2.F; and r2 against 1 (the unit disk's edge, where a texel stops being valid).
        f = cfg.quot_frac
        concave = np.asarray(st["concave"]).reshape(-1).astype(bool)
        det = np.asarray(st["det"], np.int64).reshape(-1)[concave]
        num = np.asarray(st["num"], np.int64).reshape(-1, 2)[concave]
        n = num << f
        d = det[:, None]
        r = n - np.floor_divide(n, d) * d  # 0 <= r < d
        qmax, qmin = (1 << (f + 1)) - 1, -(1 << (f + 1))
        raw = np.stack([_round_div(n[:, i], det, cfg.div_round) for i in range(2)], axis=1)
        one = 1 << (2 * f)
        r2 = np.asarray(st["r2"], np.int64).reshape(-1)[concave]
        return {"quot rounding tie, half-LSBs from it": (2 * r - d, [-1, 0, 1]),
                "quot saturation": (raw, [qmin - 1, qmin, qmax, qmax + 1]),
                "r2 at 1 (the unit disk's edge)": (r2, [one - 1, one, one + 1])}

    def run_ptm(self, cfg: NormalsConfig, p, trace: bool = False, carry: bool = False) -> StageResult:
        return run_normals(cfg, p.coeffs, p.scale, p.bias, trace, carry, kind=p.kind)

    #: A frame reads five coefficient planes and writes three bytes and a valid flag.
    bench_bytes = 9

    def bench(self, p, light, limit: int, cache: dict) -> StageBench | None:
        cfg = self.preset()
        if p.width > limit:  # most texels of the random PTM take the slow path (measured 1.3-3.6 Mtexel/s)
            return None
        return StageBench("normals", self.bench_bytes, lambda i: run_normals(cfg, p.coeffs, p.scale, p.bias))


def carried(cfg: NormalsConfig, p, cache: dict) -> StageResult:
    """The normals of ``p`` with their quotients, once per config (the gain and specular benchmarks' inputs)."""
    if cfg not in cache:
        cache[cfg] = run_normals(cfg, p.coeffs, p.scale, p.bias, carry=True)
    return cache[cfg]


NORMALS = NormalsStage()
