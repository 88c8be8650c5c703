"""The C library's libm on numpy arrays, for the viewer profiles that reproduce a program's
transcendental functions (RTIViewer's cosf, acosf, powf; jpview's Math.pow, acos, cos, sin):
numpy's own float functions are not libm's (its SIMD paths differ in the last bit on some
arguments), so each distinct argument is passed to this machine's libm through ctypes."""

from __future__ import annotations

import ctypes
import ctypes.util
import functools

import numpy as np

from ._errors import PtmError

__all__ = ["libm_call", "libm_masked"]

F32, F64 = np.float32, np.float64
#: name -> (result and argument type, argument count).
_FUNCTIONS = {"cosf": (ctypes.c_float, 1), "sinf": (ctypes.c_float, 1), "acosf": (ctypes.c_float, 1),
              "powf": (ctypes.c_float, 2), "cos": (ctypes.c_double, 1), "sin": (ctypes.c_double, 1),
              "acos": (ctypes.c_double, 1), "pow": (ctypes.c_double, 2)}


@functools.cache
def _libm():
    path = ctypes.util.find_library("m")
    if path is None:
        raise PtmError("the viewer profiles call the C library's libm (cos, acos, pow), and none was found",
                       field="profile")
    lib = ctypes.CDLL(path)
    for name, (t, n) in _FUNCTIONS.items():
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = t, [t] * n
    return lib


def libm_call(name: str, x: np.ndarray, *const) -> np.ndarray:
    """libm's ``name`` on every element of ``x`` (float32 for the float functions, float64 for the
    double ones), extra arguments constant. Called once per distinct bit pattern (so -0 and +0
    stay apart)."""
    fn = getattr(_libm(), name)
    dtype = F32 if name.endswith("f") else F64
    x = np.ascontiguousarray(x, dtype=dtype)
    if x.size == 0:
        return x.copy()
    bits = x.view(np.uint32 if dtype == F32 else np.uint64).reshape(-1)
    uniq, inverse = np.unique(bits, return_inverse=True)
    args = uniq.view(dtype)
    out = np.fromiter((fn(float(v), *const) for v in args), dtype=dtype, count=args.size)
    return out[inverse].reshape(x.shape)


def libm_masked(name: str, x: np.ndarray, mask: np.ndarray, *const) -> np.ndarray:
    """`libm_call` where ``mask`` holds (NaN elsewhere): libm runs only on the taken branch."""
    dtype = F32 if name.endswith("f") else F64
    out = np.full(x.shape, np.nan, dtype)
    if mask.any():
        out[mask] = libm_call(name, x[mask], *const)
    return out
