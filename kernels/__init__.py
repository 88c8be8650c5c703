"""kernels: the OpenCL evaluators (PoCL on the CPU), bit-exact with rtl_model.

Sources are ``*.cl`` files beside this module; ``ptm_datapath.h`` includes the
shared wire operations and one header per architecture (``arch_*.h``), and
integer kernels are specialised by ``-D`` options derived from a
`DatapathConfig` through its architecture module. Imports rtl_model, ptm and
pyopencl.
"""

from ._build import build_options
from ._explain import ENGINES, Explanation, explain
from ._host import KERNEL_DIR, RESIDENT_LIGHT, KernelError, Session, compare, evaluate, get_context
from ._normals import NormalsSession, normals_quotients, run_normals
from ._gain import GainSession, gain_kernel, run_gain
from ._palette import PaletteSession, run_lookup
from ._specular import SpecularSession, specular_kernel

__all__ = ["ENGINES", "KERNEL_DIR", "RESIDENT_LIGHT", "Explanation", "KernelError", "Session", "build_options", "compare",
           "evaluate", "explain", "get_context", "NormalsSession", "normals_quotients", "run_normals", "PaletteSession", "run_lookup",
           "GainSession", "gain_kernel", "run_gain", "SpecularSession", "specular_kernel"]
