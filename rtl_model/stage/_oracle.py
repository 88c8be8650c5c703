"""What the stages' scalar oracles share, and nothing the models use: rounding an exact rational."""

from __future__ import annotations

import math
from fractions import Fraction

from .._formats import Rounding

__all__ = ["round_fraction"]


def round_fraction(x: Fraction, mode: Rounding) -> int:
    """x rounded to an integer: floor, toward zero, or nearest with the mode's ties (read from the
    document's table of modes, not from the model's `round_up`)."""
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
