"""Build options and launch arguments for the OpenCL kernels, from a DatapathConfig's architecture.

Everything the host and the device must agree on is defined here once and
passed as ``-D`` options: the architecture's header and ``kernel_defines``
(its wire table), the device-counted event stages (``EV_<STAGE>``,
``EV_LEN``), the work-group size, the study kernel's block and histogram.
"""

from __future__ import annotations

import numpy as np

import ptm
import rtl_model
from rtl_model import DatapathConfig, FrameConstants, TexelRegisters

from ._session import cl

__all__ = ["build_options", "event_names", "event_slots", "frame_args", "frame_params", "FP_LEN", "WG_SIZE", "STUDY_BLOCK",
           "STUDY_NSTAT", "STATS_WG"]

#: Frame arguments: three long8 (fa = W0..W5, K, F; fb = bias0..5, mmx16's rounding constant, 0;
#: fc = the texel datapath's scale register, 0, 0).
FP_LEN = 24
#: Work-group size of eval_ptm when it counts events (the group adds its counts in local memory).
WG_SIZE = 256
#: Texels per work-item of the study kernel, and its statistics per work-item.
STUDY_BLOCK = 256
#: Work-items per group of the statistics kernel (ptm_stats.cl), 8 texels each.
STATS_WG = 64
STUDY_NSTAT = 4 + 2 * rtl_model.HIST_HALF + 3


def event_names(cfg: DatapathConfig) -> tuple[str, ...]:
    """The stages whose overflow events the kernel counts, in counter order."""
    return rtl_model.architecture(cfg).event_stages


def event_slots(cfg: DatapathConfig) -> int:
    """The length of the kernel's counter arrays: the event stages, padded to a multiple of 4.

    Measured under PoCL 3.0: with EV_LEN = 2 (mmx16's two stages) the kernel counted
    nothing at all, while 3, 4 and 8 counted exactly; padding keeps every
    architecture on array lengths that were shown to work. The unused slots stay 0."""
    return max(4, -(-len(event_names(cfg)) // 4) * 4)


def build_options(cfg: DatapathConfig, rgb_ptm: bool, frames=()) -> tuple[str, ...]:
    """``-D`` options selecting and sizing the datapath (ptm_datapath.h and the architecture's header).

    ``frames``: the constants of the frames one launch evaluates; the architecture's per-frame
    defines (a lane width) take, for each key, the least value any frame needs (0 if no frames)."""
    arch = rtl_model.architecture(cfg)
    d = dict(arch.kernel_defines(cfg), PTM_RGB=int(rgb_ptm), WG_SIZE=WG_SIZE, BLOCK=STUDY_BLOCK,
             HIST_HALF=rtl_model.HIST_HALF, EV_LEN=event_slots(cfg))
    d.update({f"EV_{stage.upper()}": k for k, stage in enumerate(arch.event_stages)})
    per_frame: dict[str, int] = {}
    for consts in frames:
        for k, v in arch.kernel_frame_defines(cfg, consts).items():
            per_frame[k] = min(v, per_frame.get(k, v))
    d.update(per_frame)
    return (f"-DARCH_HEADER={arch.kernel_header}",) + tuple(f"-D{k}={v}" for k, v in sorted(d.items()))


def frame_args(fp: np.ndarray) -> tuple:
    """The 24 frame parameters (`frame_params`) as the kernels' three long8 arguments fa, fb, fc."""
    long8 = cl().cltypes.long8
    return tuple(np.ascontiguousarray(fp[k:k + 8]).view(long8)[0] for k in (0, 8, 16))


def frame_params(cfg: DatapathConfig, p: ptm.Ptm, consts) -> np.ndarray:
    """The frame constants or per-PTM registers as the 24 int64 of the fa, fb, fc arguments."""
    fp = np.zeros(FP_LEN, dtype=np.int64)
    fp[8:14] = p.bias
    if isinstance(consts, FrameConstants):
        fp[0:6] = consts.weights
        fp[6] = consts.bias_constant
        fp[7] = consts.shift
        fp[14] = consts.round_offset
    else:
        assert isinstance(consts, TexelRegisters)
        fp[16:22] = consts.scale
    return fp
