"""rtl_model: the bit-accurate fixed-point PTM evaluation datapaths.

Number formats and requantise, SIMD instruction semantics, `DatapathConfig`
and presets, the stage-by-stage numpy model, the naive scalar oracle and the
error bounds. Imports `ptm` and numpy only (never pyopencl).
"""

from ._formats import HOST_BITS, ConfigError, Format, Overflow, Rounding, requantise

__all__ = ["HOST_BITS", "ConfigError", "Format", "Overflow", "Rounding", "requantise"]
