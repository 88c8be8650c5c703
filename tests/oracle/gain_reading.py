"""An independent reading of the diffuse-gain stage (`rtl_model.gain`), one texel.

Written from docs/reflectance.md, "Fixed point: the diffuse-gain stage", and from
docs/datapath.md's rounding modes and `requantise` only. It shares no code with
`rtl_model`; standard library only (integers and `fractions.Fraction`).

Readings taken where the text leaves room (each one is the most literal reading I
could find; none is silent):

1. Format notation. docs/datapath.md's Notation says `sN.F` has N *integer* bits
   (N + F wide), but the gain (and normals) tables use `s(W).F` with W the *total*
   width: `u(7 + FG).FG` for G <= 100, the quotients `s(F + 2).F` "range [-2, 2)",
   `s9` for -255..255, `scale_fmt` u4.12 = 16 bits. Only the output width changes
   behaviour; it is read as total width: an output word is saturated to
   [-2^(out_bits-1), 2^(out_bits-1) - 1] raw (out_frac fraction bits), as the brief
   also says. Likewise the scale register is unsigned scale_bits wide in total:
   raw 0 .. 2^scale_bits - 1.
2. Saturation events: the table's `out_i` row (out_round, then SAT, counted) is
   read as applying to both mux inputs, so a pass-through (invalid) word that
   saturates counts too. Rounding then saturation, in that order, for every word.
3. Registers are formed and refused whatever `valid` is (they are per PTM / per
   frame): an invalid texel still raises for a bad g, bias or scale.
4. The text says a valid=0 texel passes "unchanged (`out_i` = a_i requantised)":
   read as requantise(a_i, fraction sf -> FO, out_round, SAT), i.e. rounded when
   FO < sf and possibly saturated, not literally unchanged.
5. Rounding-mode names: the seven names, with an `AC_` or `AP_` prefix, and the two
   apytypes names the text spells out (`TIES_EVEN` = RND_CONV, `TO_ZERO` =
   TRN_ZERO). The rest of apytypes' list is elided ("...") in the text, so other
   names are refused rather than guessed.
6. Config refusals: the spec names field ranges (gain_frac 1..16, term_frac 0..40,
   out_bits 8..60, out_frac 0..40, quot_frac 1..20, scale 1..20 bits), the
   precondition FT + FG >= sf, and "every wire of the table fitting the model's 60
   bits"; the last is read as: every width in the table (its formula) <= 60.
   Whether the normals datapath's host precondition 2 cb + 1 + F <= 63 also refuses
   a gain config is not said; it is not applied here. Whether scale_frac may exceed
   scale_bits is not said either; it is accepted (the table's widths then stop
   being bounds, even going negative, but this oracle computes exactly anyway).
7. Inputs outside their formats (a byte outside 0..255, a quotient outside
   s(F + 2).F) are not refusals the text names; they raise ValueError here so that a
   harness feeding them notices, rather than computing something undocumented.
8. A non-finite scale or g cannot have an exact value; it raises ValueError (the
   text says the container refuses them before they get here).
"""

from fractions import Fraction
import math
import operator

__all__ = ["gain_texel", "requantise_raw", "round_fraction", "wire_widths"]

_MODES = ("TRN", "TRN_ZERO", "RND", "RND_CONV", "RND_ZERO", "RND_INF", "RND_MIN_INF")
_ALIASES = {"TIES_EVEN": "RND_CONV", "TO_ZERO": "TRN_ZERO"}


def _mode(name):
    if not isinstance(name, str):
        raise ValueError(f"rounding mode must be a name, not {name!r}")
    n = name
    for prefix in ("AC_", "AP_"):
        if n.startswith(prefix):
            n = n[len(prefix):]
            break
    n = _ALIASES.get(n, n)
    if n not in _MODES:
        raise ValueError(f"rounding mode {name!r} is not modelled")
    return n


def _up(mode, negative, r, h, q_odd):
    """datapath.md's hardware rule: the result is q + up.

    r is the dropped part and h half an LSB, in the same units; negative is x < 0
    for the exact value x; q_odd is q[0]."""
    if mode == "TRN":
        return 0
    if mode == "TRN_ZERO":
        return 1 if (negative and r != 0) else 0
    if mode == "RND":
        return 1 if r >= h else 0
    if mode == "RND_ZERO":
        return 1 if (r > h or (r == h and negative)) else 0
    if mode == "RND_INF":
        return 1 if (r > h or (r == h and not negative)) else 0
    if mode == "RND_MIN_INF":
        return 1 if r > h else 0
    if mode == "RND_CONV":
        return 1 if (r > h or (r == h and q_odd)) else 0
    raise AssertionError(mode)


def round_fraction(v, mode):
    """Round an exact rational v to an integer by the named mode."""
    mode = _mode(mode)
    v = Fraction(v)
    q = math.floor(v)
    r = v - q                      # 0 <= r < 1
    return q + _up(mode, v < 0, r, Fraction(1, 2), q & 1 == 1)


def requantise_raw(x, src_frac, dst_frac, mode):
    """requantise's step (1): move the binary point of the raw integer x from
    src_frac to dst_frac fraction bits (y >= x: exact left shift; else drop the
    LSBs with `mode`, in integers: q = x >> s, r the dropped bits, h = 2^(s-1))."""
    mode = _mode(mode)
    s = src_frac - dst_frac
    if s <= 0:
        return x << (-s)
    q = x >> s                     # floor (Python's >> is arithmetic)
    r = x - (q << s)               # 0 <= r < 2^s
    h = 1 << (s - 1)
    return q + _up(mode, x < 0, r, h, q & 1 == 1)


def _sat(x, bits):
    lo, hi = -(1 << (bits - 1)), (1 << (bits - 1)) - 1
    if x < lo:
        return lo, True
    if x > hi:
        return hi, True
    return x, False


def _exact_float(x, what):
    if isinstance(x, bool) or not isinstance(x, (int, float, Fraction)):
        raise ValueError(f"{what} must be a number, not {x!r}")
    if isinstance(x, float) and not math.isfinite(x):
        raise ValueError(f"{what} is not finite: {x!r}")
    return Fraction(x)             # exact value of a float64


def wire_widths(*, scale_bits=16, scale_frac=12, quot_frac=12, gain_frac=8, term_frac=16,
                out_bits=28):
    """The table's total widths (reading 1), by wire."""
    sb, sf, F, FG, FT = scale_bits, scale_frac, quot_frac, gain_frac, term_frac
    return {
        "centred": 9,
        "coeffs": 9 + sb,
        "p3": 12 + sb + F,
        "q": 13 + sb + 2 * F,
        "p3r": 13 + sb - sf + FT,
        "qr": 14 + sb - sf + FT,
        "curv": 16 + sb + FG,
        "d3": 20 + sb - sf + FT + FG,
        "e5": 21 + sb - sf + FT + FG,
        "lin3": 21 + sb - sf + FT + FG,
        "const5": 22 + sb - sf + FT + FG,
        "gain_reg": 7 + FG,
        "omg": 8 + FG,
        "out": out_bits,
    }


def _check_config(sb, sf, F, FG, FT, ob, FO, term_round, out_round):
    for name, v, lo, hi in (("normals (scale bits)", sb, 1, 20),
                            ("normals (quot_frac)", F, 1, 20),
                            ("gain_frac", FG, 1, 16),
                            ("term_frac", FT, 0, 40),
                            ("out_bits", ob, 8, 60),
                            ("out_frac", FO, 0, 40)):
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise ValueError(f"{name} = {v!r} is outside {lo}..{hi}")
    if isinstance(sf, bool) or not isinstance(sf, int) or sf < 0:
        raise ValueError(f"normals (scale fraction) = {sf!r} must be an integer >= 0")
    _mode(term_round)
    _mode(out_round)
    if FT + FG < sf:
        raise ValueError(f"term_frac: term_frac + gain_frac = {FT + FG} < scale fraction {sf}")
    w = wire_widths(scale_bits=sb, scale_frac=sf, quot_frac=F, gain_frac=FG, term_frac=FT,
                    out_bits=ob)
    for wire, width in w.items():
        if width > 60:
            field = {"centred": "normals", "coeffs": "normals", "p3": "normals",
                     "q": "normals", "curv": "gain_frac", "gain_reg": "gain_frac",
                     "omg": "gain_frac", "out": "out_bits"}.get(wire, "term_frac")
            raise ValueError(f"{field}: wire {wire} is {width} bits wide, beyond 60")


def gain_texel(c, u0, v0, valid, scale, bias, g, *, scale_bits=16, scale_frac=12, quot_frac=12,
               gain_frac=8, term_frac=16, term_round="RND", out_bits=28, out_frac=8, out_round="RND"):
    """Returns (out, saturations): out is a list of six Python ints, the raw output words
    s(out_bits).out_frac of the texel; saturations how many of the six words saturated."""
    sb, sf, F = scale_bits, scale_frac, quot_frac
    FG, FT, FO = gain_frac, term_frac, out_frac
    _check_config(sb, sf, F, FG, FT, out_bits, FO, term_round, out_round)

    c = list(c)
    scale = list(scale)
    bias = list(bias)
    if len(c) != 6 or len(scale) != 6 or len(bias) != 6:
        raise ValueError("c, scale and bias must each have six entries")

    # ---- per-PTM registers: S_i = RND(scale_i 2^sf), u(sb) total, i = 0..5; biases 0..255
    S = []
    for i, s in enumerate(scale):
        v = round_fraction(_exact_float(s, f"scale[{i}]") * (1 << sf), "RND")
        if not 0 <= v <= (1 << sb) - 1:
            raise ValueError(f"scale[{i}] = {s!r} gives register {v}, outside u{sb - sf}.{sf}")
        S.append(v)
    b = []
    for i, x in enumerate(bias):
        if isinstance(x, bool):
            raise ValueError(f"bias[{i}] must be an integer")
        try:
            x = operator.index(x)
        except TypeError:
            raise ValueError(f"bias[{i}] = {x!r} is not an integer") from None
        if not 0 <= x <= 255:
            raise ValueError(f"bias[{i}] = {x} is outside 0..255")
        b.append(x)

    # ---- per-frame registers: G = RND(g 2^FG), u(7+FG).FG; omg = 2^FG - G, s(8+FG).FG
    gx = _exact_float(g, "gain")
    if not (0 < gx <= 100):
        raise ValueError(f"gain: g = {g!r} is outside 0 < g <= 100")
    G = round_fraction(gx * (1 << FG), "RND")
    if G == 0:
        raise ValueError(f"gain: g = {g!r} rounds to G = 0 with {FG} fraction bits")
    assert 0 < G < (1 << (7 + FG))
    omg = (1 << FG) - G
    assert -(1 << (7 + FG)) <= omg < (1 << (7 + FG))

    # ---- per-texel inputs
    for i, x in enumerate(c):
        if isinstance(x, bool) or not isinstance(x, int) or not 0 <= x <= 255:
            raise ValueError(f"c[{i}] = {x!r} is not a byte")
    qlo, qhi = -(1 << (F + 1)), (1 << (F + 1)) - 1
    for name, x in (("u0", u0), ("v0", v0)):
        if isinstance(x, bool) or not isinstance(x, int) or not qlo <= x <= qhi:
            raise ValueError(f"{name} = {x!r} is outside s{F + 2}.{F} raw {qlo}..{qhi}")

    # ---- wires (all exact unless rounded)
    centred = [c[i] - b[i] for i in range(6)]                 # s9
    a = [centred[i] * S[i] for i in range(6)]                 # fraction sf
    p3 = 2 * a[0] * u0 + a[2] * v0                            # fraction sf + F
    p4 = 2 * a[1] * v0 + a[2] * u0                            # fraction sf + F
    q = a[0] * u0 * u0 + a[1] * v0 * v0 + a[2] * u0 * v0      # fraction sf + 2F
    p3r = requantise_raw(p3, sf + F, FT, term_round)          # fraction FT
    p4r = requantise_raw(p4, sf + F, FT, term_round)
    qr = requantise_raw(q, sf + 2 * F, FT, term_round)
    curv = [G * a[i] for i in range(3)]                       # fraction sf + FG
    d3 = omg * p3r                                            # fraction FT + FG
    d4 = omg * p4r
    e5 = omg * qr
    k = FT + FG - sf                                          # >= 0 (checked)
    lin3 = (a[3] << k) + d3                                   # fraction FT + FG
    lin4 = (a[4] << k) + d4
    const5 = (a[5] << k) - e5

    if valid:
        pre = [requantise_raw(curv[0], sf + FG, FO, out_round),
               requantise_raw(curv[1], sf + FG, FO, out_round),
               requantise_raw(curv[2], sf + FG, FO, out_round),
               requantise_raw(lin3, FT + FG, FO, out_round),
               requantise_raw(lin4, FT + FG, FO, out_round),
               requantise_raw(const5, FT + FG, FO, out_round)]
    else:
        pre = [requantise_raw(a[i], sf, FO, out_round) for i in range(6)]

    out, sats = [], 0
    for x in pre:
        y, s = _sat(x, out_bits)
        out.append(y)
        sats += s
    return out, sats
