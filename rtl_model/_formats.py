"""Fixed-point number formats, rounding and overflow modes, and requantise:
the one operation that narrows a wire.

A raw hardware value is an integer; its real value is ``raw * 2**-frac_bits``.
Arithmetic before a requantise grows without loss (numpy int64, guarded so
that no intermediate can exceed it); requantise is the only place where bits
are dropped, and it counts every overflow it resolves.
"""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

from ._errors import ConfigError

__all__ = ["Rounding", "Overflow", "Format", "requantise", "requantise_mask", "round_up", "HOST_BITS", "SHIFT_BITS", "ConfigError"]

#: Widest wire the numpy model carries: products of two such values are not
#: formed, and sums of up to 8 stay inside int64.
HOST_BITS = 60
#: The widest value `requantise` moves left (int64 with its sign and one bit spare); a config whose
#: requantisation could need more is refused by the config naming its field, not when it runs.
SHIFT_BITS = 62


#: Other tools' names for the same modes: ac_fixed's and ap_fixed's (AC_/AP_ prefixes, handled by
#: stripping the prefix) and apytypes' descriptive names.
_ALIASES = {
    "TO_NEG": "TRN", "TO_ZERO": "TRN_ZERO", "TIES_POS": "RND", "TIES_ZERO": "RND_ZERO",
    "TIES_AWAY": "RND_INF", "TIES_NEG": "RND_MIN_INF", "TIES_EVEN": "RND_CONV",
}
#: Modes of those tools ptmsim does not model, refused by name rather than as unknown.
_NOT_MODELLED = {"SAT_ZERO": "saturation to zero", "WRAP_SM": "sign-magnitude wrapping",
                 "TRN_INF": "truncation toward plus infinity", "TO_POS": "truncation toward plus infinity",
                 "TO_AWAY": "truncation away from zero", "TRN_AWAY": "truncation away from zero",
                 "TRN_MAG": "magnitude truncation", "TIES_ODD": "ties to odd", "RND_CONV_ODD": "ties to odd",
                 "JAM": "jamming", "JAM_UNBIASED": "unbiased jamming", "STOCH_EQUAL": "stochastic rounding",
                 "STOCH_WEIGHTED": "stochastic rounding", "NUMERIC_STD": "numeric_std resizing"}


def _parse_mode(cls, v, what: str):
    """A member of the enum ``cls`` from itself, its name or an alias (any case): ac_fixed's
    ``AC_RND_CONV``, ap_fixed's ``AP_SAT``, apytypes' ``TIES_EVEN``."""
    if isinstance(v, cls):
        return v
    key = str(v).strip().upper()
    if key.startswith(("AC_", "AP_")):
        key = key[3:]
    key = _ALIASES.get(key, key)
    try:
        return cls[key]
    except KeyError:
        pass
    choices = ", ".join(m.name for m in cls)
    if key in _NOT_MODELLED:
        raise ConfigError(f"{what} {v!r} ({_NOT_MODELLED[key]}) is not modelled; choose one of {choices}")
    raise ConfigError(f"unknown {what} {v!r}; choose one of {choices} (AC_/AP_ prefixes accepted)")


class Rounding(enum.Enum):
    """How dropped LSBs are resolved (ac_fixed's names, which apytypes also takes)."""

    TRN = "TRN"  # floor: toward minus infinity (an arithmetic right shift)
    TRN_ZERO = "TRN_ZERO"  # toward zero (truncation of sign-magnitude)
    RND = "RND"  # nearest, ties toward plus infinity (add half, then floor)
    RND_ZERO = "RND_ZERO"  # nearest, ties toward zero
    RND_INF = "RND_INF"  # nearest, ties away from zero
    RND_MIN_INF = "RND_MIN_INF"  # nearest, ties toward minus infinity
    RND_CONV = "RND_CONV"  # nearest, ties to even (convergent rounding)

    @classmethod
    def parse(cls, v) -> "Rounding":
        return _parse_mode(cls, v, "rounding")

    @property
    def nearest(self) -> bool:
        """Rounds to the nearest value (error at most half an LSB), as opposed to truncating."""
        return self.name.startswith("RND")


class Overflow(enum.Enum):
    """What happens to a value outside the destination range."""

    WRAP = "WRAP"  # two's complement wrap: keep the low bits
    SAT = "SAT"  # clamp to the nearest representable value
    SAT_SYM = "SAT_SYM"  # clamp to -max..max: a signed wire never holds its most negative value

    @classmethod
    def parse(cls, v) -> "Overflow":
        return _parse_mode(cls, v, "overflow mode")


def round_up(mode: Rounding, negative, q, r, half):
    """Whether ``x = q 2^s + r`` (q = floor(x / 2^s), 0 <= r < 2^s, half = 2^(s-1)) rounds to q + 1.
    Written with ``&`` and ``|`` so that it works elementwise on numpy arrays and on Python ints."""
    if mode is Rounding.TRN:
        return False  # floor keeps q
    if mode is Rounding.TRN_ZERO:
        return negative & (r != 0)
    if mode is Rounding.RND:
        return r >= half
    if mode is Rounding.RND_ZERO:
        return (r > half) | ((r == half) & negative)
    if mode is Rounding.RND_INF:
        return (r > half) | ((r == half) & (negative ^ True))  # ^ True: not, for arrays and bools alike
    if mode is Rounding.RND_MIN_INF:
        return r > half
    if mode is Rounding.RND_CONV:
        return (r > half) | ((r == half) & ((q & 1) == 1))
    raise ValueError(f"unknown rounding {mode!r}")


@dataclasses.dataclass(frozen=True)
class Format:
    """A fixed-point format: ``bits`` total, ``frac_bits`` below the binary point.

    ``int_bits = bits - frac_bits`` counts the sign bit of a signed format
    (apytypes' convention), so ``s3.13`` is 16 bits covering [-4, 4) in steps
    of 2^-13, and ``u8.0`` is a byte. ``frac_bits`` may be negative (LSB
    weight above 1) or exceed ``bits`` (all bits fractional).
    """

    bits: int
    frac_bits: int
    signed: bool

    def __post_init__(self) -> None:
        if not isinstance(self.bits, int) or not 1 <= self.bits <= HOST_BITS:
            raise ConfigError(f"format width {self.bits!r} is outside 1..{HOST_BITS}")
        if not isinstance(self.frac_bits, int) or abs(self.frac_bits) > 2 * HOST_BITS:
            raise ConfigError(f"frac_bits {self.frac_bits!r} is not an integer within +-{2 * HOST_BITS}")
        if self.signed and self.bits < 2:
            raise ConfigError("a signed format needs at least 2 bits")

    @classmethod
    def s(cls, int_bits: int, frac_bits: int = 0) -> "Format":
        """Signed, ``int_bits`` including the sign bit."""
        return cls(int_bits + frac_bits, frac_bits, True)

    @classmethod
    def u(cls, int_bits: int, frac_bits: int = 0) -> "Format":
        return cls(int_bits + frac_bits, frac_bits, False)

    @classmethod
    def parse(cls, text: str) -> "Format":
        """``s3.13`` / ``u8.0`` / ``u8``."""
        t = str(text).strip().lower()
        try:
            sign, rest = t[0], t[1:]
            int_s, _, frac_s = rest.partition(".")
            int_bits, frac_bits = int(int_s), int(frac_s or 0)
        except (IndexError, ValueError):
            raise ConfigError(f"cannot read format {text!r}; write it like s3.13 or u8.0") from None
        if sign not in "su":
            raise ConfigError(f"format {text!r} must start with s (signed) or u (unsigned)")
        return cls.s(int_bits, frac_bits) if sign == "s" else cls.u(int_bits, frac_bits)

    @property
    def int_bits(self) -> int:
        return self.bits - self.frac_bits

    @property
    def min_raw(self) -> int:
        return -(1 << (self.bits - 1)) if self.signed else 0

    @property
    def max_raw(self) -> int:
        return (1 << (self.bits - 1)) - 1 if self.signed else (1 << self.bits) - 1

    @property
    def lsb(self) -> float:
        return 2.0 ** -self.frac_bits

    def real(self, raw):
        """Raw integers to real values (float64), for the edges only."""
        return np.asarray(raw, dtype=np.float64) * self.lsb

    def contains(self, raw) -> bool:
        raw = np.asarray(raw)
        return bool(raw.size == 0 or (raw.min() >= self.min_raw and raw.max() <= self.max_raw))

    def __str__(self) -> str:
        return f"{'s' if self.signed else 'u'}{self.int_bits}.{self.frac_bits}"


def _shift_right(x: np.ndarray, s: int, rounding: Rounding) -> np.ndarray:
    """``x / 2**s`` rounded as ``rounding``, exact on int64 for 0 < s < 63."""
    if rounding is Rounding.RND:  # ties up: floor(x / 2^s + 1/2), one add and one shift
        return (x + (1 << (s - 1))) >> s
    q = x >> s  # floor
    if rounding is Rounding.TRN:
        return q
    r = x - (q << s)  # remainder in [0, 2^s)
    return q + round_up(rounding, x < 0, q, r, 1 << (s - 1))


def requantise(x, src: Format, dst: Format, rounding: Rounding, overflow: Overflow, check: bool = True):
    """Narrow raw values ``x`` in ``src`` to ``dst``; return ``(raw, overflow_events)``.

    First the binary point moves (dropping ``src.frac_bits - dst.frac_bits``
    LSBs with ``rounding``, or appending zeros), then a value outside ``dst``
    wraps (keeps the low ``dst.bits`` bits) or saturates; SAT_SYM saturates a
    signed wire to -max..max, so its most negative value counts as an overflow
    too. ``overflow_events`` counts the values that overflowed, whichever the mode.

    ``check=False`` skips testing that ``x`` lies in ``src`` (two passes): for fast paths whose
    ``x`` is in ``src`` by construction (a product or sum of values in their formats).
    """
    y, over = _requantise(x, src, dst, rounding, overflow, check)
    return y, 0 if over is None else int(np.count_nonzero(over))


def requantise_mask(x, src: Format, dst: Format, rounding: Rounding, overflow: Overflow):
    """`requantise` with the overflow events as a mask: ``(raw, overflowed)``, bool like ``x``
    (for tables whose entries are counted per lookup)."""
    y, over = _requantise(x, src, dst, rounding, overflow)
    return y, np.zeros(y.shape, dtype=bool) if over is None else over


def _requantise(x, src: Format, dst: Format, rounding: Rounding, overflow: Overflow, check: bool = True):
    """The two above: ``(raw, overflow mask or None where nothing overflowed)``."""
    x = np.asarray(x, dtype=np.int64)
    if check and not src.contains(x):
        raise ConfigError(f"value {int(x.min())}..{int(x.max())} is outside its own format {src} "
                          f"({src.min_raw}..{src.max_raw})")
    shift = src.frac_bits - dst.frac_bits
    if shift > 62:
        # numpy's >> is undefined from 64 bits on; no datapath drops this many.
        raise ConfigError(f"moving {src} to {dst} drops {shift} bits; at most 62 are supported")
    if shift > 0:
        y = _shift_right(x, shift, rounding)
    elif shift < 0:
        if src.bits - shift > SHIFT_BITS:
            raise ConfigError(f"moving {src} to {dst} needs {src.bits - shift} bits, beyond the host's {SHIFT_BITS}")
        y = x << (-shift)
    else:
        y = x.copy()
    lo = dst.min_raw + 1 if (overflow is Overflow.SAT_SYM and dst.signed) else dst.min_raw
    if y.size == 0 or (lo <= y.min() and y.max() <= dst.max_raw):  # two reductions, no temporaries
        return y, None
    over = (y < lo) | (y > dst.max_raw)
    if overflow is not Overflow.WRAP:
        y = np.clip(y, lo, dst.max_raw)
    else:
        mask = (1 << dst.bits) - 1
        y = y & mask
        if dst.signed:
            y = np.where(y > dst.max_raw, y - (1 << dst.bits), y)
    return y, over
