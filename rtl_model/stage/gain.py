"""The diffuse-gain stage: the seed's coefficient transform in fixed point, per texel after the
normals datapath (docs/reflectance.md, "Fixed point: the diffuse-gain stage"). Not an evaluation
architecture (it outputs coefficients, not an image): its own config, stage model (`run_gain`),
scalar oracle (`oracle_texel`), wire table (`gain_wires`). `GAIN.run_ptm` runs it after the
normals datapath on a PTM; the engines room makes an 8-bit PTM of its words for any evaluation
datapath."""

from __future__ import annotations

import dataclasses
from fractions import Fraction

import numpy as np

import ptm as ptm_mod
from .._exact import dyadic, round_dyadic
from .._formats import HOST_BITS, SHIFT_BITS, ConfigError, Format, Overflow, Rounding, requantise, requantise_mask
from .._wires import Wire, wire
from . import normals as nrm
from ._base import Stage, StageBench, StageConfig, StageResult, scale_bias_registers, tie_residue
from ._oracle import round_fraction

__all__ = ["GainConfig", "GAIN_PRESETS", "GAIN", "GainStage", "gain_wires", "gain_registers", "gain_register",
           "run_gain", "oracle_texel", "MAX_GAIN"]

#: g in 0 < g <= 100 (ptm.MAX_DIFFUSE_GAIN): the gain register's 7 integer bits hold it.
MAX_GAIN = ptm_mod.MAX_DIFFUSE_GAIN
_HOST_BITS = HOST_BITS  # the model's int64 arithmetic: every wire within 60 bits
_CHUNK = 1 << 15  # texels per chunk of the untraced model


@dataclasses.dataclass(frozen=True)
class GainConfig(StageConfig):
    """``normals``: where the quotients come from; ``gain_frac`` FG; ``term_frac`` FT and ``term_round``
    (p3, p4, q before they meet 1 - g); ``out_bits``, ``out_frac`` FO, ``out_round`` (the output words)."""

    name: str = "gain"
    normals: nrm.NormalsConfig = nrm.NORMALS_PRESETS["normals"]
    gain_frac: int = 8
    term_frac: int = 16
    term_round: Rounding = Rounding.RND
    out_bits: int = 28
    out_frac: int = 8
    out_round: Rounding = Rounding.RND

    def __post_init__(self) -> None:
        self.need(isinstance(self.normals, nrm.NormalsConfig), "normals", "normals must be a NormalsConfig")
        self.need(self.normals.channels == 1, "normals",
                  "the gain stage transforms an LRGB PTM's normals: an RGB PTM's (normals channels=3) is not built for this stage")
        sfmt = self.normals.scale_fmt
        self.need(sfmt.frac_bits <= sfmt.bits, "normals",
                  f"the scale registers' fraction ({sfmt.frac_bits} bits) must not exceed their width ({sfmt.bits}): "
                  "the table's widths are bounds only then")
        self.need_int("gain_frac", 1, 16)
        self.need_int("term_frac", 0, 40)
        self.need_int("out_bits", 8, _HOST_BITS)
        self.need_int("out_frac", 0, 40)
        for f in ("term_round", "out_round"):
            self.need(isinstance(getattr(self, f), Rounding), f, f"{f} must be a rounding mode")
        sf = self.normals.scale_fmt.frac_bits
        self.need(self.term_frac + self.gain_frac >= sf, "term_frac",
                  f"term_frac + gain_frac = {self.term_frac + self.gain_frac} must be at least the scale registers' "
                  f"{sf} fraction bits (a3, a4, a5 are aligned to them by a left shift)")
        for stage, bits in _widths(self).items():
            field = "normals" if stage in ("p3", "p4", "q") else "out_bits" if stage == "out" else "term_frac"
            self.need(bits <= _HOST_BITS, field, f"wire {stage} needs {bits} bits, beyond the host's {_HOST_BITS} (the "
                      "model computes in int64); narrow the normals datapath's scale_fmt or quot_frac, term_frac or "
                      "gain_frac")
        # each source moves to out_frac by a left shift where out_frac is finer: the widest shifted one bounds it
        sources = [w for w in gain_wires(self) if w.stage in ("curv", "lin3", "lin4", "const5", "coeffs")]
        limit, stage, bits, frac = min((SHIFT_BITS - w.bits + w.frac, w.stage, w.bits, w.frac) for w in sources)
        self.need(self.out_frac <= limit, "out_frac",
                  f"out_frac {self.out_frac} moves wire {stage} (s{bits}.{frac}) left into "
                  f"{bits + self.out_frac - frac} bits, beyond the host's {SHIFT_BITS}; at most out_frac {limit} "
                  "with these widths")


def _dims(cfg: GainConfig) -> tuple[int, int, int, int, int, int]:
    sc = cfg.normals.scale_fmt
    return sc.bits, sc.frac_bits, cfg.normals.quot_frac, cfg.gain_frac, cfg.term_frac, cfg.out_frac


def _widths(cfg: GainConfig) -> dict[str, int]:
    """The widest wires' bits (the table's formulas), checked before any Format is made of them."""
    sb, sf, f, fg, ft, fo = _dims(cfg)
    return {"p3": 12 + sb + f, "q": 13 + sb + 2 * f, "qr": 14 + sb - sf + ft, "const5": 22 + sb - sf + ft + fg,
            "out": cfg.out_bits}


def _S(bits: int, frac: int) -> Format:
    """Signed, ``bits`` wide in all, ``frac`` of them fraction (the table's s(bits).frac)."""
    return Format(bits, frac, True)


def _U(bits: int, frac: int) -> Format:
    return Format(bits, frac, False)


def gain_wires(cfg: GainConfig) -> list[Wire]:
    """Every register and wire of docs/reflectance.md's table, in order."""
    sb, sf, f, fg, ft, fo = _dims(cfg)
    tr, orr = cfg.term_round.name, cfg.out_round.name
    acc = 20 + sb - sf + ft + fg
    return [
        wire("scale", "ptm", cfg.normals.scale_fmt, rounding="RND of the float64 scale (exact)", lanes=6),
        wire("bias", "ptm", Format.u(8), note="(0..255)", lanes=6),
        wire("gain", "frame", _U(7 + fg, fg), rounding="RND of the float64 g (exact)", note="(0 < g <= 100)"),
        wire("one_minus_g", "frame", _S(8 + fg, fg), rounding="exact: 2^FG - G"),
        wire("in_coef", "texel", Format.u(8), lanes=6),
        wire("in_quot", "texel", _S(f + 2, f), note="u0, v0 from the normals datapath", lanes=2),
        wire("in_valid", "texel", Format.u(1), note="the normals datapath's valid"),
        wire("centred", "texel", Format.s(9), rounding="exact", lanes=6),
        wire("coeffs", "texel", _S(9 + sb, sf), rounding="exact", lanes=6),
        wire("p3", "texel", _S(12 + sb + f, sf + f), rounding="exact", note="2 a0 u0 + a2 v0"),
        wire("p4", "texel", _S(12 + sb + f, sf + f), rounding="exact", note="2 a1 v0 + a2 u0"),
        wire("q", "texel", _S(13 + sb + 2 * f, sf + 2 * f), rounding="exact", note="a0 u0^2 + a1 v0^2 + a2 u0 v0"),
        wire("p3r", "texel", _S(13 + sb - sf + ft, ft), rounding=tr),
        wire("p4r", "texel", _S(13 + sb - sf + ft, ft), rounding=tr),
        wire("qr", "texel", _S(14 + sb - sf + ft, ft), rounding=tr),
        wire("curv", "texel", _S(16 + sb + fg, sf + fg), rounding="exact", note="G a0, G a1, G a2", lanes=3),
        wire("d3", "texel", _S(acc, ft + fg), rounding="exact", note="omg p3r"),
        wire("d4", "texel", _S(acc, ft + fg), rounding="exact", note="omg p4r"),
        wire("e5", "texel", _S(acc + 1, ft + fg), rounding="exact", note="omg qr"),
        wire("lin3", "texel", _S(acc + 1, ft + fg), rounding="exact", note="a3 2^(FT+FG-sf) + d3"),
        wire("lin4", "texel", _S(acc + 1, ft + fg), rounding="exact", note="a4 2^(FT+FG-sf) + d4"),
        wire("const5", "texel", _S(acc + 2, ft + fg), rounding="exact", note="a5 2^(FT+FG-sf) - e5"),
        wire("out", "texel", _S(cfg.out_bits, fo), rounding=orr, overflow="SAT (counted)",
             note="valid: a0'..a5'; else a0..a5", lanes=6),
    ]


GAIN_PRESETS = {"gain": GainConfig()}


def gain_registers(cfg: GainConfig, scale, bias) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """The per-PTM registers S_0..S_5 (the normals datapath's rule, six of them) and b_0..b_5."""
    return scale_bias_registers(cfg.name, cfg.normals.scale_fmt, scale, bias, 6)


def gain_register(cfg: GainConfig, g: float) -> int:
    """G = RND(g 2^FG) from the exact float64 g; g outside 0 < g <= 100, or rounding to 0, refused."""
    g = float(g)
    if not (np.isfinite(g) and 0.0 < g <= MAX_GAIN):
        raise ConfigError(f"diffuse gain must lie in 0 < g <= {MAX_GAIN:g}, got {g:g}", field="gain")
    G = round_dyadic(dyadic(g), cfg.gain_frac, Rounding.RND)
    if G == 0:
        raise ConfigError(f"{cfg.name}: g = {g:g} rounds to 0 in the gain register u{7 + cfg.gain_frac}.{cfg.gain_frac}"
                          " (raise gain_frac)", field="gain")
    return G


def _stages(cfg: GainConfig, c, quot, valid, S, b, G) -> tuple[dict, int]:
    sb, sf, f, fg, ft, fo = _dims(cfg)
    fmt = {w.stage: w.format() for w in gain_wires(cfg)}
    centred = c - np.array(b, np.int64)
    a = centred * np.array(S, np.int64)
    a0, a1, a2, a3, a4, a5 = (a[:, i] for i in range(6))
    u, v = quot[:, 0], quot[:, 1]
    p3 = 2 * a0 * u + a2 * v
    p4 = 2 * a1 * v + a2 * u
    q = a0 * (u * u) + a1 * (v * v) + a2 * (u * v)
    p3r = requantise(p3, fmt["p3"], fmt["p3r"], cfg.term_round, Overflow.SAT)[0]
    p4r = requantise(p4, fmt["p4"], fmt["p4r"], cfg.term_round, Overflow.SAT)[0]
    qr = requantise(q, fmt["q"], fmt["qr"], cfg.term_round, Overflow.SAT)[0]
    omg = (1 << fg) - G
    curv = G * a[:, :3]
    align = ft + fg - sf
    d3, d4, e5 = omg * p3r, omg * p4r, omg * qr
    lin3, lin4 = (a3 << align) + d3, (a4 << align) + d4
    const5 = (a5 << align) - e5
    outs, sat = [], np.zeros(c.shape[0], np.int64)
    for i, (src, src_fmt) in enumerate([(curv[:, 0], fmt["curv"]), (curv[:, 1], fmt["curv"]), (curv[:, 2], fmt["curv"]),
                                        (lin3, fmt["lin3"]), (lin4, fmt["lin4"]), (const5, fmt["const5"])]):
        gained, over_g = requantise_mask(src, src_fmt, fmt["out"], cfg.out_round, Overflow.SAT)
        passed, over_p = requantise_mask(a[:, i], fmt["coeffs"], fmt["out"], cfg.out_round, Overflow.SAT)
        outs.append(np.where(valid, gained, passed))  # the mux: an invalid texel's coefficients pass through
        sat += np.where(valid, over_g, over_p)  # saturated words, counted one by one
    out = np.stack(outs, axis=1)
    st = {"scale": np.broadcast_to(np.array(S, np.int64), a.shape), "bias": np.broadcast_to(np.array(b, np.int64), a.shape),
          "gain": np.full(c.shape[0], G, np.int64), "one_minus_g": np.full(c.shape[0], omg, np.int64),
          "in_coef": c, "in_quot": quot, "in_valid": valid.astype(np.int64), "centred": centred, "coeffs": a,
          "p3": p3, "p4": p4, "q": q, "p3r": p3r, "p4r": p4r, "qr": qr, "curv": curv, "d3": d3, "d4": d4, "e5": e5,
          "lin3": lin3, "lin4": lin4, "const5": const5, "out": out}
    return st, int(sat.sum())


def run_gain(cfg: GainConfig, coeffs: np.ndarray, quot: np.ndarray, valid: np.ndarray, scale, bias, g: float,
             trace: bool = False) -> StageResult:
    """The stage on coefficient bytes (..., 6), quotients (..., 2) raw (s(F+2).F) and valid (...) with
    the PTM's scale and bias and the frame's g: ``out`` int64 (..., 6), the output words (s(out_bits).FO
    raw); ``events`` {"out": saturated words, "invalid": texels passed through}."""
    S, b = gain_registers(cfg, scale, bias)
    G = gain_register(cfg, g)
    regs = {"scale": S, "bias": b, "gain": G}
    shape = coeffs.shape[:-1]
    c = np.asarray(coeffs).reshape(-1, 6).astype(np.int64)
    qt = np.asarray(quot).reshape(-1, 2).astype(np.int64)
    ok = np.asarray(valid).reshape(-1).astype(bool)
    qf = _S(cfg.normals.quot_frac + 2, cfg.normals.quot_frac)
    if not qf.contains(qt):
        raise ConfigError(f"{cfg.name}: quotients {int(qt.min())}..{int(qt.max())} are outside their wire {qf}",
                          field="quot")
    events = {"invalid": int(np.count_nonzero(~ok))}
    if not trace:  # in chunks on every core: the same operations, int64 temporaries kept in cache
        from .._fast import map_chunks

        out = np.empty((c.shape[0], 6), np.int64)

        def chunk(s0, s1):
            st, n_sat = _stages(cfg, c[s0:s1], qt[s0:s1], ok[s0:s1], S, b, G)
            out[s0:s1] = st["out"]
            return {"out": n_sat}

        events["out"] = map_chunks(c.shape[0], chunk, _CHUNK).get("out", 0)
        return StageResult(out.reshape(shape + (6,)), {"out": events["out"], "invalid": events["invalid"]},
                           {}, regs)
    st, sat = _stages(cfg, c, qt, ok, S, b, G)
    events = {"out": sat, "invalid": events["invalid"]}
    GAIN.check_wires(cfg, st)
    stages = {k: np.asarray(v).reshape(shape + np.asarray(v).shape[1:]) for k, v in st.items()}
    return StageResult(st["out"].reshape(shape + (6,)), events, stages, regs)


# ---------------------------------------------------------------------------
# the scalar oracle: one texel, Python integers and Fractions, from the document
# ---------------------------------------------------------------------------
def oracle_texel(cfg: GainConfig, c, u0: int, v0: int, valid: bool, scale, bias, g: float) -> tuple[list[int], int]:
    """One texel's output words and saturations, read from docs/reflectance.md: exact rationals, each
    rounding of the table applied once (`round_fraction`), the widths taken from the table."""
    sf, f, fg, ft, fo = cfg.normals.scale_fmt.frac_bits, cfg.normals.quot_frac, cfg.gain_frac, cfg.term_frac, cfg.out_frac
    rnd = round_fraction
    S = [rnd(Fraction(float(s)) * 2 ** sf, Rounding.RND) for s in scale]
    G = rnd(Fraction(float(g)) * 2 ** fg, Rounding.RND)
    a = [Fraction((int(c[i]) - int(bias[i])) * S[i], 2 ** sf) for i in range(6)]
    u, v = Fraction(u0, 2 ** f), Fraction(v0, 2 ** f)
    gain = Fraction(G, 2 ** fg)
    omg = 1 - gain

    def term(x):  # to FT fraction bits by term_round
        return Fraction(rnd(x * 2 ** ft, cfg.term_round), 2 ** ft)

    p3, p4 = term(2 * a[0] * u + a[2] * v), term(2 * a[1] * v + a[2] * u)
    q = term(a[0] * u * u + a[1] * v * v + a[2] * u * v)
    new = [gain * a[0], gain * a[1], gain * a[2], a[3] + omg * p3, a[4] + omg * p4, a[5] - omg * q] if valid else a
    lo, hi = -(2 ** (cfg.out_bits - 1)), 2 ** (cfg.out_bits - 1) - 1
    out, sat = [], 0
    for x in new:
        r = rnd(x * 2 ** fo, cfg.out_round)
        sat += not lo <= r <= hi
        out.append(min(hi, max(lo, r)))
    return out, sat


class GainStage(Stage):
    """After the normals datapath: each texel's coefficients transformed about its normal, in words wide
    enough for any g the register holds."""

    name, title, config_type, presets = "gain", "diffuse-gain stage", GainConfig, GAIN_PRESETS
    doc = ("docs/reflectance.md", "Fixed point: the diffuse-gain stage")
    kernel = "ptm_gain.cl"
    wires, run, oracle = staticmethod(gain_wires), staticmethod(run_gain), staticmethod(oracle_texel)

    def thresholds(self, cfg, st):
        # The three terms' rounding (p3, p4, q to p3r, p4r, qr), and each gained output word's rounding and
        # saturation (curv's three, lin3, lin4, const5 into out's format). Sampled on every texel's wires:
        # a texel without a normal computes them too, and its output mux passes its coefficients instead
        # (the design observes no valid bit).
        fmt = self.formats(cfg)
        out = {}
        for term, rounded in (("p3", "p3r"), ("p4", "p4r"), ("q", "qr")):
            drop = fmt[term].frac_bits - fmt[rounded].frac_bits
            if drop > 0:
                out[f"{rounded} rounding tie, LSBs from it"] = (tie_residue(st[term], drop), [-1, 0, 1])
        o = fmt["out"]
        curv = np.asarray(st["curv"], np.int64).reshape(-1, 3)
        for name, values, src in (("curv", curv, fmt["curv"]), ("lin3", st["lin3"], fmt["lin3"]),
                                  ("lin4", st["lin4"], fmt["lin4"]), ("const5", st["const5"], fmt["const5"])):
            values = np.asarray(values, np.int64)
            drop = src.frac_bits - o.frac_bits
            if drop > 0:
                out[f"out rounding tie from {name}, LSBs from it"] = (tie_residue(values, drop), [-1, 0, 1])
            # the word rounded but not saturated (a format wide enough for it): its distance from out's limits
            wide = requantise(values, src, Format(src.bits + 2, o.frac_bits, True), cfg.out_round, Overflow.SAT)[0]
            out[f"out saturation from {name}"] = (wide, [o.min_raw - 1, o.min_raw, o.max_raw, o.max_raw + 1])
        return out

    def run_ptm(self, cfg: GainConfig, p, g: float) -> StageResult:
        """The normals datapath, then this stage, on an LRGB PTM: ``valid`` is the normals' (where
        invalid, the words are the coefficients passed through), ``events`` both stages' ("quot":
        the normals' saturated quotients)."""
        if p.kind != "LRGB":
            raise ConfigError("the gain stage transforms an LRGB PTM's luminance coefficients", field="kind")
        gain_register(cfg, g)  # refused before any work
        nres = nrm.run_normals(cfg.normals, p.coeffs, p.scale, p.bias, carry=True)
        res = run_gain(cfg, p.coeffs, nres.carry["quot"], nres.valid, p.scale, p.bias, g)
        return dataclasses.replace(res, valid=nres.valid, events=dict(res.events, quot=nres.events["quot"]))

    #: A frame reads six coefficient bytes, two int32 quotients and a valid byte, and writes six int64 words.
    bench_bytes = 63

    def bench(self, p, light, limit: int, cache: dict) -> StageBench:
        cfg = self.preset()

        def frame(i):  # the normals' quotients made at the first (warm-up) frame, once for every stage
            nres = nrm.carried(cfg.normals, p, cache)
            return run_gain(cfg, p.coeffs, nres.carry["quot"], nres.valid, p.scale, p.bias, 2.0 + 0.01 * (i % 7))

        return StageBench("gain stage", self.bench_bytes, frame)


GAIN = GainStage()
