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

__all__ = ["Rounding", "Overflow", "Format", "requantise", "HOST_BITS", "ConfigError"]

#: Widest wire the numpy model carries: products of two such values are not
#: formed, and sums of up to 8 stay inside int64.
HOST_BITS = 60


def _parse_mode(cls, v, what: str):
    """A member of the enum ``cls`` from itself or its name (any case)."""
    if isinstance(v, cls):
        return v
    try:
        return cls[str(v).upper()]
    except KeyError:
        raise ConfigError(f"unknown {what} {v!r}; choose one of {', '.join(m.name for m in cls)}") from None


class Rounding(enum.Enum):
    """How dropped LSBs are resolved (apytypes' names)."""

    TRN = "TRN"  # floor: toward minus infinity (an arithmetic right shift)
    TRN_ZERO = "TRN_ZERO"  # toward zero (truncation of sign-magnitude)
    RND = "RND"  # nearest, ties toward plus infinity (add half, then floor)
    RND_CONV = "RND_CONV"  # nearest, ties to even (convergent rounding)

    @classmethod
    def parse(cls, v) -> "Rounding":
        return _parse_mode(cls, v, "rounding")


class Overflow(enum.Enum):
    """What happens to a value outside the destination range."""

    WRAP = "WRAP"  # two's complement wrap: keep the low bits
    SAT = "SAT"  # clamp to the nearest representable value

    @classmethod
    def parse(cls, v) -> "Overflow":
        return _parse_mode(cls, v, "overflow mode")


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
    q = x >> s  # floor
    if rounding is Rounding.TRN:
        return q
    r = x - (q << s)  # remainder in [0, 2^s)
    half = 1 << (s - 1)
    if rounding is Rounding.TRN_ZERO:
        return q + ((x < 0) & (r != 0))
    if rounding is Rounding.RND:
        return q + (r >= half)
    return q + ((r > half) | ((r == half) & ((q & 1) == 1)))  # RND_CONV


def requantise(x, src: Format, dst: Format, rounding: Rounding, overflow: Overflow):
    """Narrow raw values ``x`` in ``src`` to ``dst``; return ``(raw, overflow_events)``.

    First the binary point moves (dropping ``src.frac_bits - dst.frac_bits``
    LSBs with ``rounding``, or appending zeros), then a value outside ``dst``
    wraps (keeps the low ``dst.bits`` bits) or saturates. ``overflow_events``
    counts the values that overflowed, whichever the mode.
    """
    x = np.asarray(x, dtype=np.int64)
    if not src.contains(x):
        raise ConfigError(f"value {int(x.min())}..{int(x.max())} is outside its own format {src} "
                          f"({src.min_raw}..{src.max_raw})")
    shift = src.frac_bits - dst.frac_bits
    if shift > 62:
        # numpy's >> is undefined from 64 bits on; no datapath drops this many.
        raise ConfigError(f"moving {src} to {dst} drops {shift} bits; at most 62 are supported")
    if shift > 0:
        y = _shift_right(x, shift, rounding)
    elif shift < 0:
        if src.bits - shift > 62:
            raise ConfigError(f"moving {src} to {dst} needs {src.bits - shift} bits, beyond the host's 62")
        y = x << (-shift)
    else:
        y = x.copy()
    over = (y < dst.min_raw) | (y > dst.max_raw)
    events = int(np.count_nonzero(over))
    if events:
        if overflow is Overflow.SAT:
            y = np.clip(y, dst.min_raw, dst.max_raw)
        else:
            mask = (1 << dst.bits) - 1
            y = y & mask
            if dst.signed:
                y = np.where(y > dst.max_raw, y - (1 << dst.bits), y)
    return y, events
