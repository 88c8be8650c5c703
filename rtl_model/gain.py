"""The diffuse-gain stage: the seed's coefficient transform in fixed point, per texel after the
normals datapath (docs/reflectance.md, "Fixed point: the diffuse-gain stage"). Not an evaluation
architecture (it outputs coefficients, not an image): its own config, stage model (`run_gain`),
scalar oracle (`oracle_texel`), wire table (`gain_wires`); `gain_ptm` runs it with the normals
datapath on a PTM and makes an 8-bit PTM of its output for any evaluation datapath."""

from __future__ import annotations

import dataclasses
from fractions import Fraction

import numpy as np

import ptm as ptm_mod
from ._exact import dyadic, round_dyadic
from ._formats import HOST_BITS, ConfigError, Format, Overflow, Rounding, requantise, requantise_mask
from ._wires import Wire, wire
from . import normals as nrm

__all__ = ["gain_bits", "GainConfig", "GAIN_PRESETS", "gain_preset", "apply_gain_settings", "GainResult", "gain_wires",
           "gain_registers", "gain_register", "run_gain", "oracle_texel", "gain_ptm", "MAX_GAIN"]

#: g in 0 < g <= 100 (ptm.MAX_DIFFUSE_GAIN): the gain register's 7 integer bits hold it.
MAX_GAIN = ptm_mod.MAX_DIFFUSE_GAIN
_HOST_BITS = HOST_BITS  # the model's int64 arithmetic: every wire within 60 bits
_CHUNK = 1 << 15  # texels per chunk of the untraced model


@dataclasses.dataclass(frozen=True)
class GainConfig:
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
        def need(ok, field, msg):
            if not ok:
                raise ConfigError(f"{self.name}: {msg}", field=field)

        def is_int(v):
            return isinstance(v, int) and not isinstance(v, bool)

        need(isinstance(self.normals, nrm.NormalsConfig), "normals", "normals must be a NormalsConfig")
        sfmt = self.normals.scale_fmt
        need(sfmt.frac_bits <= sfmt.bits, "normals",
             f"the scale registers' fraction ({sfmt.frac_bits} bits) must not exceed their width ({sfmt.bits}): the "
             "table's widths are bounds only then")
        need(is_int(self.gain_frac) and 1 <= self.gain_frac <= 16, "gain_frac",
             f"gain_frac {self.gain_frac!r} is outside 1..16")
        need(is_int(self.term_frac) and 0 <= self.term_frac <= 40, "term_frac",
             f"term_frac {self.term_frac!r} is outside 0..40")
        need(is_int(self.out_bits) and 8 <= self.out_bits <= _HOST_BITS, "out_bits",
             f"out_bits {self.out_bits!r} is outside 8..{_HOST_BITS}")
        need(is_int(self.out_frac) and 0 <= self.out_frac <= 40, "out_frac",
             f"out_frac {self.out_frac!r} is outside 0..40")
        for f in ("term_round", "out_round"):
            need(isinstance(getattr(self, f), Rounding), f, f"{f} must be a rounding mode")
        sf = self.normals.scale_fmt.frac_bits
        need(self.term_frac + self.gain_frac >= sf, "term_frac",
             f"term_frac + gain_frac = {self.term_frac + self.gain_frac} must be at least the scale registers' "
             f"{sf} fraction bits (a3, a4, a5 are aligned to them by a left shift)")
        widths = _widths(self)
        for stage, bits in widths.items():
            field = "normals" if stage in ("p3", "p4", "q") else "out_bits" if stage == "out" else "term_frac"
            need(bits <= _HOST_BITS, field, f"wire {stage} needs {bits} bits, beyond the host's {_HOST_BITS} (the model "
                 "computes in int64); narrow the normals datapath's scale_fmt or quot_frac, term_frac or gain_frac")

    def replace(self, **changes) -> "GainConfig":
        return dataclasses.replace(self, **changes)


def apply_gain_settings(cfg: GainConfig, settings: list[str]) -> GainConfig:
    """``--set field=value`` on the gain stage's fields, or ``normals.FIELD=value`` on its normals config."""
    return nrm.apply_settings_over_normals(
        cfg, settings, ["gain_frac", "term_frac", "term_round", "out_bits", "out_frac", "out_round"], "the gain stage")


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


def gain_bits(cfg: GainConfig) -> int:
    """The per-texel wires' bits x lanes, inputs excluded: the cost a precision study trades against error."""
    return sum(w.bits * w.lanes for w in gain_wires(cfg) if w.when == "texel" and not w.stage.startswith("in_"))


GAIN_PRESETS = {"gain": GainConfig()}


def gain_preset(name: str) -> GainConfig:
    try:
        return GAIN_PRESETS[name]
    except KeyError:
        raise ConfigError(f"unknown gain datapath {name!r}; choose one of {', '.join(GAIN_PRESETS)}",
                          field="datapath") from None


def gain_registers(cfg: GainConfig, scale, bias) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """The per-PTM registers S_0..S_5 (the normals datapath's rule, six of them) and b_0..b_5."""
    b = tuple(int(x) for x in bias)
    bad = [i for i, x in enumerate(b) if not 0 <= x <= 255]
    if bad:
        raise ConfigError(f"{cfg.name} centres c - b in s9 and needs every bias in 0..255; bias[{bad[0]}] = "
                          f"{b[bad[0]]}", field="bias")
    sf = cfg.normals.scale_fmt
    S = []
    for i, s in enumerate(scale):
        r = round_dyadic(dyadic(float(s)), sf.frac_bits, Rounding.RND)
        if not sf.min_raw <= r <= sf.max_raw:
            raise ConfigError(f"{cfg.name}: scale[{i}] = {float(s):g} does not fit scale_fmt {sf}", field="scale")
        S.append(r)
    return tuple(S), b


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


@dataclasses.dataclass(frozen=True, eq=False)
class GainResult:
    """``out`` int64 (..., 6): the output words (s(out_bits).FO raw); ``stages`` every wire (traced);
    ``events`` {"out": saturated words, "invalid": texels passed through}."""

    out: np.ndarray
    stages: dict
    events: dict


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
             trace: bool = False) -> GainResult:
    """The stage on coefficient bytes (..., 6), quotients (..., 2) raw (s(F+2).F) and valid (...) with
    the PTM's scale and bias and the frame's g."""
    S, b = gain_registers(cfg, scale, bias)
    G = gain_register(cfg, g)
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
        from ._fast import map_chunks

        out = np.empty((c.shape[0], 6), np.int64)

        def chunk(s0, s1):
            st, n_sat = _stages(cfg, c[s0:s1], qt[s0:s1], ok[s0:s1], S, b, G)
            out[s0:s1] = st["out"]
            return {"out": n_sat}

        events["out"] = map_chunks(c.shape[0], chunk, _CHUNK).get("out", 0)
        return GainResult(out.reshape(shape + (6,)), {}, {"out": events["out"], "invalid": events["invalid"]})
    st, sat = _stages(cfg, c, qt, ok, S, b, G)
    events = {"out": sat, "invalid": events["invalid"]}
    fmts = {w.stage: w.format() for w in gain_wires(cfg)}
    for k, v in st.items():
        assert fmts[k].contains(np.asarray(v)), k  # a model that disagrees with its own wire table stops here
    stages = {k: np.asarray(v).reshape(shape + np.asarray(v).shape[1:]) for k, v in st.items()}
    return GainResult(st["out"].reshape(shape + (6,)), stages, events)


# ---------------------------------------------------------------------------
# the scalar oracle: one texel, Python integers and Fractions, from the document
# ---------------------------------------------------------------------------
def oracle_texel(cfg: GainConfig, c, u0: int, v0: int, valid: bool, scale, bias, g: float) -> tuple[list[int], int]:
    """One texel's output words and saturations, read from docs/reflectance.md: exact rationals, each
    rounding of the table applied once (`normals._round_fraction`), the widths taken from the table."""
    sf, f, fg, ft, fo = cfg.normals.scale_fmt.frac_bits, cfg.normals.quot_frac, cfg.gain_frac, cfg.term_frac, cfg.out_frac
    rnd = nrm._round_fraction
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


# ---------------------------------------------------------------------------
# host side
# ---------------------------------------------------------------------------
def gain_ptm(cfg: GainConfig, p: ptm_mod.Ptm, g: float, engine: str = "model") -> tuple[ptm_mod.Ptm, dict]:
    """An LRGB PTM's diffuse gain through the normals datapath and this stage (``engine`` "model" or
    "opencl"), the texels out of the hardware's scope filled from `ptm.diffuse_gain`, quantised to
    8 bits (`ptm.quantise`); returns (the PTM, events {"out", "invalid", "quot"})."""
    if p.kind != "LRGB":
        raise ConfigError("the gain stage transforms an LRGB PTM's luminance coefficients", field="kind")
    gain_register(cfg, g)  # refused before any work
    if engine == "opencl":
        import kernels

        res, nres = kernels.run_gain(p, cfg, g)
    else:
        nres = nrm.run_normals(cfg.normals, p.coeffs, p.scale, p.bias, quotients=True)
        res = run_gain(cfg, p.coeffs, nres.quot, nres.valid, p.scale, p.bias, g)
    words = res.out.astype(np.float64) / 2.0 ** cfg.out_frac  # exact: |out| < 2^62
    invalid = ~nres.valid
    if invalid.any():
        words[invalid] = ptm_mod.diffuse_gain(p, g).coeffs[invalid]
    events = dict(res.events, quot=nres.events["quot"])
    return ptm_mod.quantise(ptm_mod.FloatPtm(words, p.rgb.astype(np.float64))), events
