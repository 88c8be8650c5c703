"""The error every engine raises when it refuses a config, a frame or a PTM.

Kept in its own module so the scalar oracle can raise the same class without
importing any of the model's arithmetic.
"""

from __future__ import annotations

from ptm import PtmError

__all__ = ["ConfigError"]


class ConfigError(PtmError):
    """An invalid format, datapath configuration or frame; the message names the bad value and its allowed range."""
