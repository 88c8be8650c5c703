"""The specular unit: the seed's I = kd D + 255 ks (N.H)^n in fixed point, per texel after the normals
datapath and an evaluation datapath (docs/reflectance.md, "Fixed point: the specular unit"). Its own
config, stage model (`run_specular`), scalar oracle (`oracle_texel`) and wire table
(`specular_wires`); `SPECULAR.run_ptm` runs the whole chain on a PTM (the evaluation datapath's image as
the diffuse bytes, the normals datapath's N, this unit)."""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction

import numpy as np

import ptm as ptm_mod
from .._exact import dyadic, round_dyadic
from .._formats import HOST_BITS, ConfigError, Format, Overflow, Rounding, requantise
from .._wires import Wire, wire
from . import normals as nrm
from ._base import Stage, StageBench, StageConfig, StageResult, tie_residue
from ._oracle import round_fraction

__all__ = ["SpecularConfig", "SPECULAR_PRESETS", "SPECULAR", "SpecularStage", "SpecularFrame", "specular_wires",
           "specular_frame", "power_table", "half_vector", "run_specular", "oracle_texel", "chain_light", "POWERS"]

POWERS = ("table", "squaring")
#: The exponents squaring takes: integers 1..1024 (ten squarings at most).
MAX_SQUARING_N = 1024
#: The squaring form's exponent register: n's bits, the lowest first, each one a step of the chain.
N_BITS = MAX_SQUARING_N.bit_length()


@dataclasses.dataclass(frozen=True)
class SpecularConfig(StageConfig):
    """``normals`` (where N comes from), ``half_frac`` FH, ``dot_frac`` D and ``dot_round``, ``power``
    ("table": ``table_bits`` k; "squaring": integer n), ``pow_frac`` P and ``pow_round`` (squaring's
    products), ``coef_frac`` FK (the kd and ks registers)."""

    name: str = "specular"
    normals: nrm.NormalsConfig = nrm.NORMALS_PRESETS["normals"]
    half_frac: int = 12
    dot_frac: int = 12
    dot_round: Rounding = Rounding.RND
    power: str = "table"
    table_bits: int = 10
    pow_frac: int = 12
    pow_round: Rounding = Rounding.RND
    coef_frac: int = 8

    def __post_init__(self) -> None:
        self.need(isinstance(self.normals, nrm.NormalsConfig), "normals", "normals must be a NormalsConfig")
        self.need(self.normals.channels == 1, "normals",
                  "the specular unit takes an LRGB PTM's normals: an RGB PTM's (normals channels=3) is not built for this stage")
        self.need_int("half_frac", 4, 20)
        self.need_int("dot_frac", 2, 20)
        self.need_int("table_bits", 1, 16)
        self.need_int("pow_frac", 1, 20)
        self.need_int("coef_frac", 1, 16)
        self.need(self.power in POWERS, "power", f"power {self.power!r} is not one of {', '.join(POWERS)}")
        for f in ("dot_round", "pow_round"):
            self.need(isinstance(getattr(self, f), Rounding), f, f"{f} must be a rounding mode")
        widest = max(self.normals.quot_frac + self.half_frac + 5, 2 * self.pow_frac + 2,
                     17 + self.coef_frac + self.pow_frac)
        self.need(widest <= HOST_BITS, "pow_frac", f"a wire needs {widest} bits, beyond the model's {HOST_BITS}")


SPECULAR_PRESETS = {"specular": SpecularConfig(),
                    "specular-squaring": SpecularConfig(name="specular-squaring", power="squaring")}


def _U(bits: int, frac: int) -> Format:
    return Format(bits, frac, False)


def _S(bits: int, frac: int) -> Format:
    return Format(bits, frac, True)


def specular_wires(cfg: SpecularConfig) -> list[Wire]:
    """Every register and wire of docs/reflectance.md's table, in order."""
    f, fh, d, k, p, fk = (cfg.normals.quot_frac, cfg.half_frac, cfg.dot_frac, cfg.table_bits, cfg.pow_frac,
                          cfg.coef_frac)
    table = cfg.power == "table"
    out = [
        wire("half", "frame", _S(fh + 2, fh), rounding="RND of the float64 H (exact)", lanes=3),
        wire("kd", "frame", _U(7 + fk, fk), rounding="RND of the float64 kd (exact)", note="(0..100)"),
        wire("ks", "frame", _U(7 + fk, fk), rounding="RND of the float64 ks (exact)", note="(0..100)"),
        *([] if table else [wire("n", "frame", _U(N_BITS, 0), note=f"the exponent (1..{MAX_SQUARING_N})")]),
        wire("in_quot", "texel", _S(f + 2, f), note="u0, v0 from the normals datapath", lanes=2),
        wire("in_z", "texel", _U(f + 1, f), note="z from the normals datapath"),
        wire("in_valid", "texel", Format.u(1), note="the normals datapath's valid"),
        wire("in_diffuse", "texel", Format.u(8), note="the evaluation datapath's output bytes", lanes=3),
        wire("dot", "texel", _S(f + fh + 5, f + fh), rounding="exact", note="u0 hx + v0 hy + z hz"),
        wire("ndoth", "texel", _U(d + 1, d), rounding=cfg.dot_round.name,
             overflow="below 0: 0 (by definition); above 1: SAT (counted)"),
    ]
    if table:
        out.append(wire("index", "texel", _U(k + 1, 0), rounding="TRN (ndoth to k fraction bits)",
                        note=f"(0..2^{k})"))
    out += [
        wire("pow", "texel", _U(p + 1, p), rounding="table entry" if table else f"{cfg.pow_round.name} per product"),
        wire("spec", "texel", _U(17 + fk + p, fk + p), rounding="exact", note="255 KS pow"),
        wire("mix", "texel", _U(17 + fk + p, fk + p), rounding="exact", note="KD D 2^P + spec", lanes=3),
        wire("out", "texel", Format.u(8), rounding="RND (half up)", overflow="SAT (counted)", lanes=3),
    ]
    return out


@dataclasses.dataclass(frozen=True)
class SpecularFrame:
    """The frame's registers: ``half`` (h_x, h_y, h_z) raw, ``kd``, ``ks`` raw, the exponent ``n``, the
    power ``table`` (int64, 2^k + 1 entries) or None for squaring."""

    half: tuple[int, int, int]
    kd: int
    ks: int
    n: float
    table: np.ndarray | None


def _coef_register(cfg: SpecularConfig, name: str, x: float) -> int:
    x = float(x)
    if not (math.isfinite(x) and 0.0 <= x <= 100.0):
        raise ConfigError(f"{name} must lie in 0..100, got {x:g}", field="specular")
    return round_dyadic(dyadic(x), cfg.coef_frac, Rounding.RND)


def half_vector(lu: float, lv: float) -> np.ndarray:
    """H = normalize(L + V), V = (0, 0, 1), L = `ptm.light_vector` (float64, the host's uniform)."""
    return ptm_mod.half_vector(float(lu), float(lv))


def power_table(cfg: SpecularConfig, n: float) -> np.ndarray:
    """Entry i = RND((i / 2^k)^n 2^P), the power in float64 and its rounding exact, i = 0..2^k."""
    k, p = cfg.table_bits, cfg.pow_frac
    out = np.empty((1 << k) + 1, np.int64)
    for i in range(out.size):
        out[i] = round_dyadic(dyadic(float((i / (1 << k)) ** n)), p, Rounding.RND)
    return out


def specular_frame(cfg: SpecularConfig, light, kd: float, ks: float, n: float) -> SpecularFrame:
    """The registers for one frame; refusals (kd, ks, n, the light) raised here."""
    lu, lv = (float(v) for v in light)
    if not (math.isfinite(lu) and math.isfinite(lv)):
        raise ConfigError("the light must be finite", field="light")
    n = float(n)
    if not (math.isfinite(n) and 0.0 < n <= 10000.0):
        raise ConfigError(f"the specular exponent must lie in 0 < n <= 10000, got {n:g}", field="specular")
    if cfg.power == "squaring" and not (n == int(n) and 1 <= n <= MAX_SQUARING_N):
        raise ConfigError(f"{cfg.name} raises to an integer power by squaring: n must be an integer 1..{MAX_SQUARING_N}, "
                          f"got {n:g} (the table takes any n)", field="specular")
    hv = half_vector(lu, lv)
    half = tuple(round_dyadic(dyadic(float(x)), cfg.half_frac, Rounding.RND) for x in hv)
    table = power_table(cfg, n) if cfg.power == "table" else None
    return SpecularFrame(half, _coef_register(cfg, "kd", kd), _coef_register(cfg, "ks", ks), n, table)


def _stages(cfg: SpecularConfig, fr: SpecularFrame, quot, z, valid, diffuse) -> tuple[dict, dict]:
    f, fh, d, k, p, fk = (cfg.normals.quot_frac, cfg.half_frac, cfg.dot_frac, cfg.table_bits, cfg.pow_frac,
                          cfg.coef_frac)
    fmt = {w.stage: w.format() for w in specular_wires(cfg)}
    hx, hy, hz = fr.half
    dot = quot[:, 0] * hx + quot[:, 1] * hy + z * hz
    nd = requantise(dot, fmt["dot"], _S(f + fh + 5 - (f + fh - d), d), cfg.dot_round, Overflow.SAT)[0]
    over = nd > (1 << d)
    ndoth = np.clip(nd, 0, 1 << d)  # N.H < 0 counts as 0; above 1 (rounding) saturates
    st = {"in_quot": quot, "in_z": z, "in_valid": valid.astype(np.int64), "in_diffuse": diffuse, "dot": dot,
          "ndoth": ndoth}
    if cfg.power == "table":
        index = ndoth >> (d - k) if d >= k else ndoth << (k - d)
        st["index"] = index
        pw = fr.table[index]
    else:
        x = requantise(ndoth, fmt["ndoth"], fmt["pow"], cfg.pow_round, Overflow.SAT)[0]
        sq = _U(2 * p + 2, 2 * p)
        r = np.full(x.shape, 1 << p, np.int64)
        m = int(fr.n)
        while m:
            if m & 1:
                r = requantise(r * x, sq, fmt["pow"], cfg.pow_round, Overflow.SAT)[0]
            m >>= 1
            if m:
                x = requantise(x * x, sq, fmt["pow"], cfg.pow_round, Overflow.SAT)[0]
        pw = r
    spec = 255 * fr.ks * pw
    mix = fr.kd * diffuse * (1 << p) + spec[:, None]
    half = 1 << (fk + p - 1)
    q = (mix + half) >> (fk + p)
    diffuse_only = (fr.kd * diffuse * (1 << p) + half) >> (fk + p)
    q = np.where(valid[:, None], q, diffuse_only)  # no normal: the diffuse term alone
    out = np.minimum(q, 255)
    st.update(pow=pw, spec=spec, mix=mix, out=out)
    events = {"ndoth": int(np.count_nonzero(over & valid)), "out": int(np.count_nonzero(q > 255)),
              "invalid": int(np.count_nonzero(~valid))}
    return st, events


def run_specular(cfg: SpecularConfig, quot, z, valid, diffuse, light, kd: float, ks: float, n: float,
                 trace: bool = False) -> StageResult:
    """The unit on normals (quot (..., 2), z (...), valid (...), the normals datapath's raw values) and
    diffuse bytes (..., 3), for one frame: ``out`` uint8 (..., 3); ``events`` {"ndoth", "out", "invalid"};
    ``registers`` {"frame": the `SpecularFrame`}."""
    fr = specular_frame(cfg, light, kd, ks, n)
    qt = np.asarray(quot).reshape(-1, 2).astype(np.int64)
    shape = np.asarray(valid).shape
    zz = np.asarray(z).reshape(-1).astype(np.int64)
    ok = np.asarray(valid).reshape(-1).astype(bool)
    dif = np.asarray(diffuse).reshape(-1, 3).astype(np.int64)
    if not trace:  # in chunks on every core: the same operations
        from .._fast import map_chunks

        out = np.empty((qt.shape[0], 3), np.uint8)

        def chunk(s0, s1):
            st, ev = _stages(cfg, fr, qt[s0:s1], zz[s0:s1], ok[s0:s1], dif[s0:s1])
            out[s0:s1] = st["out"]
            return ev

        events = map_chunks(qt.shape[0], chunk, 1 << 15)
        events = {k: events.get(k, 0) for k in ("ndoth", "out", "invalid")}
        return StageResult(out.reshape(shape + (3,)), events, {}, {"frame": fr})
    st, events = _stages(cfg, fr, qt, zz, ok, dif)
    SPECULAR.check_wires(cfg, st)
    stages = {name: np.asarray(v).reshape(shape + np.asarray(v).shape[1:]) for name, v in st.items()}
    return StageResult(st["out"].astype(np.uint8).reshape(shape + (3,)), events, stages, {"frame": fr})


# ---------------------------------------------------------------------------
# the scalar oracle: one texel, Python integers and Fractions, from the document
# ---------------------------------------------------------------------------
def oracle_texel(cfg: SpecularConfig, u0: int, v0: int, z: int, valid: bool, diffuse, light, kd, ks, n) -> list[int]:
    """One texel's output bytes, read from docs/reflectance.md with exact rationals (the half vector and the
    table's powers from float64 as the document says)."""
    rnd = round_fraction
    f, fh, d, k, p, fk = (cfg.normals.quot_frac, cfg.half_frac, cfg.dot_frac, cfg.table_bits, cfg.pow_frac,
                          cfg.coef_frac)
    hv = half_vector(*light)
    h = [rnd(Fraction(float(x)) * 2 ** fh, Rounding.RND) for x in hv]
    KD, KS = (rnd(Fraction(float(x)) * 2 ** fk, Rounding.RND) for x in (kd, ks))
    dot = Fraction(u0 * h[0] + v0 * h[1] + z * h[2], 2 ** (f + fh))
    nd = min(max(rnd(dot * 2 ** d, cfg.dot_round), 0), 2 ** d)
    if cfg.power == "table":
        i = math.floor(Fraction(nd, 2 ** d) * 2 ** k)
        pw = Fraction(rnd(Fraction(float((i / 2 ** k) ** float(n))) * 2 ** p, Rounding.RND), 2 ** p)
    else:
        x = Fraction(rnd(Fraction(nd, 2 ** d) * 2 ** p, cfg.pow_round), 2 ** p)
        r, m = Fraction(1), int(n)
        while m:
            if m & 1:
                r = Fraction(rnd(r * x * 2 ** p, cfg.pow_round), 2 ** p)
            m >>= 1
            if m:
                x = Fraction(rnd(x * x * 2 ** p, cfg.pow_round), 2 ** p)
        pw = r
    kdv, ksv = Fraction(KD, 2 ** fk), Fraction(KS, 2 ** fk)
    spec = 255 * ksv * pw if valid else 0
    return [min(255, math.floor(kdv * int(dc) + spec + Fraction(1, 2))) for dc in diffuse]


class SpecularStage(Stage):
    """After the normals datapath and an evaluation datapath: the seed's highlight added to the diffuse
    bytes, by a power table (a ROM per frame) or repeated squaring."""

    name, title, config_type, presets = "specular", "specular unit", SpecularConfig, SPECULAR_PRESETS
    doc = ("docs/reflectance.md", "Fixed point: the specular unit")
    kernel = "ptm_specular.cl"
    wires, run, oracle = staticmethod(specular_wires), staticmethod(run_specular), staticmethod(oracle_texel)

    def thresholds(self, cfg, st):
        # N.H's rounding to dot_frac bits and its clamp to [0, 1]; the output bytes' rounding of mix and their
        # saturation at 255. Sampled on every texel's wires: a no-normal texel's mix too, which the output
        # mux then drops for its diffuse term alone (the design observes no valid bit).
        fmt = self.formats(cfg)
        d, shift = cfg.dot_frac, fmt["dot"].frac_bits - cfg.dot_frac
        out = {}
        if shift > 0:
            out["ndoth rounding tie, LSBs from it"] = (tie_residue(st["dot"], shift), [-1, 0, 1])
        nd = requantise(np.asarray(st["dot"], np.int64), fmt["dot"], _S(fmt["dot"].bits, d), cfg.dot_round,
                        Overflow.SAT)[0]
        out["ndoth clamp at 0"] = (nd, [-1, 0, 1])
        out["ndoth saturation at 1"] = (nd, [(1 << d) - 1, 1 << d, (1 << d) + 1])
        drop = fmt["mix"].frac_bits  # mix's fraction bits: the byte keeps none
        mix = np.asarray(st["mix"], np.int64)
        out["out rounding tie, LSBs from it"] = (tie_residue(mix, drop), [-1, 0, 1])
        out["out saturation at 255"] = ((mix + (1 << (drop - 1))) >> drop, [254, 255, 256])
        return out

    def run_ptm(self, cfg: SpecularConfig, p, light, kd: float, ks: float, n: float, datapath) -> StageResult:
        """The chain on an LRGB PTM under one light: the evaluation ``datapath``'s image as the diffuse
        bytes (``carry["diffuse"]``, its events as ``carry["diffuse_events"]``), the normals datapath's
        N (``valid``: where it has one; elsewhere the diffuse term alone), this unit."""
        from .._run import run

        lu, lv = chain_light(cfg, p, light, kd, ks, n)
        ev = run(p, (lu, lv), datapath)
        nres = nrm.run_normals(cfg.normals, p.coeffs, p.scale, p.bias, carry=True)
        res = run_specular(cfg, nres.carry["quot"], nres.carry["z"], nres.valid, ev.image, (lu, lv), kd, ks, n)
        return dataclasses.replace(res, valid=nres.valid, carry={"diffuse": ev.image, "diffuse_events": ev.events})

    #: A frame reads the normal (two int32 quotients, z, valid) and three colour bytes, and writes three.
    bench_bytes = 18

    def bench(self, p, light, limit: int, cache: dict) -> StageBench:
        cfg = self.preset()

        def frame(i):  # the normals' quotients made at the first (warm-up) frame; any diffuse bytes will do
            nres = nrm.carried(cfg.normals, p, cache)
            return run_specular(cfg, nres.carry["quot"], nres.carry["z"], nres.valid, p.rgb, light(i), 1.0, 0.5, 20)

        return StageBench("specular unit", self.bench_bytes, frame)


def chain_light(cfg: SpecularConfig, p, light, kd, ks, n) -> tuple[float, float]:
    """The frame light of the chain on ``p``, every refusal raised before any work."""
    if p.kind != "LRGB":
        raise ConfigError("the specular unit takes an LRGB PTM (its normals datapath reads the luminance)", field="kind")
    lu, lv, per_texel = ptm_mod.parse_light(p, light)
    if per_texel:
        raise ConfigError("specular enhancement takes one light (lu, lv)", field="light")
    specular_frame(cfg, (lu, lv), kd, ks, n)
    return float(lu), float(lv)


SPECULAR = SpecularStage()
