"""Error statistics of a datapath's output against the canonical reference, in output LSBs.

Integer-valued throughout, so two engines that see the same images produce
identical statistics (the OpenCL study kernel is checked against this).
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["HIST_HALF", "ErrorStats", "error_stats"]

#: The histogram has one bin per error in -HIST_HALF..HIST_HALF LSB, plus one
#: bin below and one above.
HIST_HALF = 8


@dataclasses.dataclass(frozen=True)
class ErrorStats:
    """err = output - reference over every channel of every texel."""

    count: int
    max_abs: int
    sum: int
    sum_sq: int
    exact: int
    hist: tuple[int, ...]  # bins: below -HIST_HALF, -HIST_HALF..HIST_HALF, above

    @property
    def mean(self) -> float:
        return self.sum / self.count

    @property
    def mean_abs_bound(self) -> float:
        """RMS error, an upper bound on the mean absolute error."""
        return float(np.sqrt(self.sum_sq / self.count))

    @property
    def exact_fraction(self) -> float:
        return self.exact / self.count

    def __add__(self, other: "ErrorStats") -> "ErrorStats":
        return ErrorStats(self.count + other.count, max(self.max_abs, other.max_abs), self.sum + other.sum,
                          self.sum_sq + other.sum_sq, self.exact + other.exact,
                          tuple(a + b for a, b in zip(self.hist, other.hist)))

    def as_dict(self) -> dict:
        return {"count": self.count, "max_abs": self.max_abs, "sum": self.sum, "sum_sq": self.sum_sq,
                "exact": self.exact, "hist": list(self.hist), "mean": self.mean, "rms": self.mean_abs_bound,
                "exact_fraction": self.exact_fraction}


def error_stats(image: np.ndarray, reference: np.ndarray) -> ErrorStats:
    """Statistics of ``image - reference`` (uint8 arrays of one shape), computed in int64."""
    err = image.astype(np.int64) - reference.astype(np.int64)
    idx = np.clip(err, -HIST_HALF - 1, HIST_HALF + 1) + HIST_HALF + 1
    hist = np.bincount(idx.ravel(), minlength=2 * HIST_HALF + 3)
    return ErrorStats(int(err.size), int(np.abs(err).max()) if err.size else 0, int(err.sum()),
                      int((err * err).sum()), int(np.count_nonzero(err == 0)), tuple(int(h) for h in hist))
