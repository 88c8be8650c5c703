"""The normals datapath: a PTM texel's surface normal in fixed point (docs/reflectance.md,
"Fixed point: the normals datapath"). Not an evaluation architecture (it takes no light): its
own config, stage model, scalar oracle (`oracle_texel`) and wire table.

Per texel: centred coefficients c_i - b_i (s9), times the per-PTM scale register (exact),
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

from ._exact import dyadic, round_dyadic
from ._formats import ConfigError, Format, Rounding, round_up
from ._wires import Wire, wire

__all__ = ["NormalsConfig", "NORMALS_PRESETS", "normals_preset", "NormalsResult", "run_normals", "oracle_texel",
           "normals_wires", "scale_registers", "registers", "sqrt_table", "coef_bits", "numerator_bits", "normals_bits",
           "apply_normals_settings",
           "det_bits"]

SQRT_MODES = ("exact", "table")
#: The largest root table (2^20 + 1 entries): beyond it the table is no cheaper than the recurrence.
MAX_TABLE_BITS = 20


@dataclasses.dataclass(frozen=True)
class NormalsConfig:
    """``scale_fmt``: the unsigned scale registers; ``quot_frac``: the quotients' fraction bits F
    (wires s2.F), rounded with ``div_round``; ``sqrt``: "exact" (a digit recurrence: floor or,
    with ``sqrt_round`` RND, nearest) or "table" (2^``sqrt_table_bits`` + 1 entries over
    1 - lu^2 - lv^2, each the nearest z); z is u1.F."""

    name: str = "normals"
    scale_fmt: Format = Format.u(4, 12)
    quot_frac: int = 12
    div_round: Rounding = Rounding.RND
    sqrt: str = "exact"
    sqrt_round: Rounding = Rounding.RND
    sqrt_table_bits: int = 8

    def __post_init__(self) -> None:
        sf, f = self.scale_fmt, self.quot_frac
        if sf.signed or sf.bits < 1 or sf.bits > 20:
            raise ConfigError(f"{self.name}: scale_fmt {sf} must be unsigned, 1..20 bits (the numerators' "
                              "products must fit the host's 62 bits)", field="scale_fmt")
        if not (isinstance(f, int) and 1 <= f <= 20):
            raise ConfigError(f"{self.name}: quot_frac {f!r} is outside 1..20", field="quot_frac")
        if numerator_bits(self) + f > 63:
            raise ConfigError(f"{self.name}: a numerator ({numerator_bits(self)} bits) shifted by quot_frac {f} "
                              "exceeds the host's 63 bits; narrow scale_fmt or quot_frac", field="quot_frac")
        if self.sqrt not in SQRT_MODES:
            raise ConfigError(f"{self.name}: sqrt {self.sqrt!r} is not one of {', '.join(SQRT_MODES)}", field="sqrt")
        if self.sqrt_round not in (Rounding.TRN, Rounding.RND):
            raise ConfigError(f"{self.name}: sqrt_round {self.sqrt_round.name}: the recurrence floors (TRN) or "
                              "rounds to nearest (RND; a tie cannot occur)", field="sqrt_round")
        k_max = min(2 * f, MAX_TABLE_BITS)
        if not (isinstance(self.sqrt_table_bits, int) and 1 <= self.sqrt_table_bits <= k_max):
            raise ConfigError(f"{self.name}: sqrt_table_bits {self.sqrt_table_bits!r} is outside 1..{k_max} (at most "
                              f"2 quot_frac, and a ROM of 2^{MAX_TABLE_BITS} + 1 entries at most)",
                              field="sqrt_table_bits")

    def replace(self, **changes) -> "NormalsConfig":
        return dataclasses.replace(self, **changes)


def coef_bits(cfg: NormalsConfig) -> int:
    """(c - b) x S exactly: s9 times u(sb) is s(9 + sb)."""
    return 9 + cfg.scale_fmt.bits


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
}


def normals_preset(name: str) -> NormalsConfig:
    try:
        return NORMALS_PRESETS[name]
    except KeyError:
        raise ConfigError(f"unknown normals datapath {name!r}; choose one of {', '.join(NORMALS_PRESETS)}",
                          field="datapath") from None


def normals_wires(cfg: NormalsConfig) -> list[Wire]:
    """Every wire: width, signedness, fraction bits, rounding, overflow."""
    sf, f = cfg.scale_fmt, cfg.quot_frac
    cb, nb, db = coef_bits(cfg), numerator_bits(cfg), det_bits(cfg)
    q = Format(f + 2, f, True)
    return [
        wire("scale", "ptm", sf, rounding="RND (exact)", overflow="refused if it does not fit", lanes=5),
        wire("bias", "ptm", Format.u(8), rounding="exact", overflow="refused outside 0..255", lanes=5),
        wire("centred", "texel", Format.s(9), rounding="exact", note="c - b (-255..255)", lanes=5),
        wire("coeffs", "texel", Format(cb, sf.frac_bits, True), rounding="exact", note="(c - b) x S", lanes=5),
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


def scale_registers(cfg: NormalsConfig, scale) -> tuple[int, ...]:
    """RND(scale_i 2^frac) exactly for the five curvature and slope coefficients; refused if it does
    not fit or is 0 for a coefficient that matters (a zero scale makes the texel's polynomial lose it)."""
    sf = cfg.scale_fmt
    raw = []
    for i, s in enumerate(list(scale)[:5]):
        r = round_dyadic(dyadic(float(s)), sf.frac_bits, Rounding.RND)
        if not sf.min_raw <= r <= sf.max_raw:
            raise ConfigError(f"{cfg.name}: scale[{i}] = {float(s):g} does not fit scale_fmt {sf} "
                              f"({sf.real(sf.min_raw):g}..{sf.real(sf.max_raw):g})", field="scale")
        raw.append(r)
    return tuple(raw)


def registers(cfg: NormalsConfig, scale, bias) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """The per-PTM registers (scale S_0..S_4 raw, biases b_0..b_4); ConfigError where the datapath
    cannot take this PTM (any engine refuses alike)."""
    b = tuple(int(x) for x in list(bias)[:5])
    bad = [i for i, x in enumerate(b) if not 0 <= x <= 255]
    if bad:
        raise ConfigError(f"{cfg.name} centres c - b in s9 and needs every bias in 0..255; bias[{bad[0]}] = "
                          f"{b[bad[0]]}", field="bias")
    return scale_registers(cfg, scale), b


@dataclasses.dataclass(frozen=True, eq=False)
class NormalsResult:
    """``out`` uint8 (H, W, 3) normal-map bytes (valid texels; (128, 128, 255) elsewhere), ``valid``
    bool (H, W), ``stages`` every wire's raw values when traced, ``events`` saturations."""

    out: np.ndarray
    valid: np.ndarray
    stages: dict
    events: dict
    #: The quotients u0, v0 (H, W, 2) and z (H, W), int64 raw, when asked for (the diffuse-gain stage's and
    #: the specular unit's inputs).
    quot: np.ndarray | None = None
    z: np.ndarray | None = None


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
    """Every wire for coefficient bytes c (k, 5) int64: the document's stages in order."""
    f = cfg.quot_frac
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
    return {"centred": centred, "coeffs": a, "det": det, "num": np.stack([nu, nv], axis=1),
            "concave": concave.astype(np.int64), "quot": np.stack([qu, qv], axis=1), "r2": r2,
            "valid": valid.astype(np.int64), "z": z, "out": out, "_saturated": sat}


#: Texels per chunk of the untraced model (its int64 temporaries stay in L2), on every core.
_CHUNK = 1 << 15


def run_normals(cfg: NormalsConfig, coeffs: np.ndarray, scale, bias, trace: bool = False,
                quotients: bool = False) -> NormalsResult:
    """The datapath on coefficient bytes (H, W, 6) (an LRGB PTM's; five are used) with the PTM's
    scale and bias. Without ``trace`` it runs in chunks on every core (the same operations);
    ``quotients`` keeps the quot wire (``NormalsResult.quot``)."""
    from ._fast import map_chunks

    S, b = registers(cfg, scale, bias)
    h, w = coeffs.shape[:2]
    c = coeffs.reshape(-1, 6)[:, :5]
    if trace:
        st = _stages(cfg, c.astype(np.int64), S, b)
        sat = st.pop("_saturated")
        out, valid = st["out"].astype(np.uint8), st["valid"].astype(bool)
        return NormalsResult(out.reshape(h, w, 3), valid.reshape(h, w), st,
                             {"quot": int(np.count_nonzero(sat)), "invalid": int(np.count_nonzero(~valid))},
                             st["quot"].reshape(h, w, 2) if quotients else None,
                             st["z"].reshape(h, w) if quotients else None)
    n = h * w
    out, valid = np.empty((n, 3), np.uint8), np.empty(n, bool)
    quot = np.empty((n, 2), np.int64) if quotients else None
    zs = np.empty(n, np.int64) if quotients else None

    def chunk(s0, s1):
        st = _stages(cfg, c[s0:s1].astype(np.int64), S, b)
        out[s0:s1] = st["out"]
        valid[s0:s1] = st["valid"].astype(bool)
        if quot is not None:
            quot[s0:s1] = st["quot"]
            zs[s0:s1] = st["z"]
        return {"quot": int(np.count_nonzero(st["_saturated"]))}

    events = map_chunks(n, chunk, _CHUNK)
    return NormalsResult(out.reshape(h, w, 3), valid.reshape(h, w), {},
                         {"quot": events.get("quot", 0), "invalid": int(np.count_nonzero(~valid))},
                         None if quot is None else quot.reshape(h, w, 2), None if zs is None else zs.reshape(h, w))


# ---------------------------------------------------------------------------
# the scalar oracle: one texel, Python integers and Fractions, from the document
# ---------------------------------------------------------------------------
def _round_fraction(x: Fraction, mode: Rounding) -> int:
    """x rounded to an integer: floor, toward zero, or nearest with the mode's ties."""
    fl = math.floor(x)
    rem = x - fl  # in [0, 1)
    if mode is Rounding.TRN:
        return fl
    if mode is Rounding.TRN_ZERO:
        return fl + (1 if x < 0 and rem else 0)
    half = Fraction(1, 2)
    if rem != half:
        return fl + (1 if rem > half else 0)
    up = {Rounding.RND: True, Rounding.RND_ZERO: x < 0, Rounding.RND_INF: x > 0, Rounding.RND_MIN_INF: False,
          Rounding.RND_CONV: fl % 2 == 1}[mode]
    return fl + (1 if up else 0)


def oracle_texel(cfg: NormalsConfig, c: list[int], scale, bias) -> tuple[tuple[int, int, int], bool]:
    """One texel's (out bytes, valid), read from docs/reflectance.md with exact rationals."""
    sf, f = cfg.scale_fmt, cfg.quot_frac
    S = [_round_fraction(Fraction(float(s)) * 2 ** sf.frac_bits, Rounding.RND) for s in list(scale)[:5]]
    a = [Fraction((int(c[i]) - int(bias[i])) * S[i], 2 ** sf.frac_bits) for i in range(5)]
    det = 4 * a[0] * a[1] - a[2] ** 2
    if not (det > 0 and a[0] < 0):
        return (128, 128, 255), False
    lu = _round_fraction((a[2] * a[4] - 2 * a[1] * a[3]) / det * 2 ** f, cfg.div_round)
    lv = _round_fraction((a[2] * a[3] - 2 * a[0] * a[4]) / det * 2 ** f, cfg.div_round)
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
    byte = lambda x: min(255, max(0, _round_fraction(Fraction(255 * (x + 2 ** f), 2 ** (f + 1)), Rounding.RND)))
    return (byte(lu), byte(lv), byte(z)), True


def normals_bits(cfg: NormalsConfig) -> int:
    """Total width of the per-texel wires (bits x lanes): the cost a precision study trades against error."""
    return sum(w.bits * w.lanes for w in normals_wires(cfg) if w.when == "texel")


def apply_normals_settings(cfg: NormalsConfig, settings: list[str]) -> NormalsConfig:
    """``--set field=value`` strings applied to a normals config (validated as a whole)."""
    from ._config import setting_changes, setting_value

    fields = [f.name for f in dataclasses.fields(NormalsConfig) if f.name != "name"]
    changes = setting_changes(settings, fields, lambda k, v: setting_value(k, v, ("sqrt",)), "a normals datapath")
    if changes:
        changes["name"] = cfg.name + "+" + ",".join(settings)
    return dataclasses.replace(cfg, **changes)


def apply_settings_over_normals(cfg, settings: list[str], fields: list[str], what: str, text_fields=()):
    """``--set`` strings applied to a stage that runs after the normals datapath (its config holds one
    as ``normals``): ``field=value`` on the stage's ``fields``, ``normals.FIELD=value`` on its normals."""
    from ._config import setting_changes, setting_value

    own = [s for s in settings if not s.startswith("normals.")]
    theirs = [s[len("normals."):] for s in settings if s.startswith("normals.")]
    changes = setting_changes(own, fields, lambda k, v: setting_value(k, v, text_fields),
                              f"{what} (normals.FIELD sets its normals datapath)")
    if theirs:
        changes["normals"] = apply_normals_settings(cfg.normals, theirs)
    if changes:
        changes["name"] = cfg.name + "+" + ",".join(settings)
    return dataclasses.replace(cfg, **changes)
