"""rtl_model: the bit-accurate fixed-point PTM evaluation datapaths.

Number formats and requantise, SIMD instruction semantics, `DatapathConfig`
and presets, the stage-by-stage numpy model, the naive scalar oracle and the
error bounds (docs/datapath.md is the design). Imports `ptm` and numpy only.
"""

from ._bound import ErrorBound, error_bound
from ._config import ARCHS, PRESETS, DatapathConfig, apply_settings, preset, preset_names
from ._datapath import Evaluation, FrameConstants, evaluate, frame_constants, quantise_light, run, scale_register
from ._stats import HIST_HALF, ErrorStats, error_stats
from ._wires import Wire, datapath_bits, wire_table
from ._formats import HOST_BITS, ConfigError, Format, Overflow, Rounding, requantise

__all__ = [
    "ErrorBound", "error_bound",
    "ARCHS", "PRESETS", "DatapathConfig", "apply_settings", "preset", "preset_names",
    "Evaluation", "FrameConstants", "evaluate", "frame_constants", "quantise_light", "run", "scale_register",
    "HIST_HALF", "ErrorStats", "error_stats",
    "Wire", "datapath_bits", "wire_table",
    "HOST_BITS", "ConfigError", "Format", "Overflow", "Rounding", "requantise",
]
