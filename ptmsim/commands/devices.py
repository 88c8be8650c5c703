"""`ptmsim devices`: the OpenCL devices this machine has, as `ptmsim --device` names them."""

from __future__ import annotations

import json
import os

import kernels

from .._args import EXIT_OK

NAME = "devices"
HELP = "list the OpenCL devices and the one the kernels use"
DESCRIPTION = ("List every OpenCL device the ICD loader finds, with the index `ptmsim --device P:D` takes, and mark the "
               "one the kernels use (PTMSIM_OPENCL_DEVICE or --device, else PYOPENCL_CTX, else PoCL's CPU device). "
               "Every kernel is bit-exact on any device that builds it; `ptmsim --device D verify FILE.ptm` checks one.")


def add_arguments(s) -> None:
    s.add_argument("--json", action="store_true", help="print the list as one JSON document")


def run(a) -> int:
    found = kernels.devices()
    chosen = kernels.get_context().devices[0]
    rows = [{"index": key, "platform": d.platform.name.strip(), "device": d.name.strip(),
             "version": d.version.strip(), "compute_units": d.max_compute_units,
             "in_use": d.int_ptr == chosen.int_ptr} for key, d in found]
    if a.json:
        print(json.dumps({"env": os.environ.get(kernels.DEVICE_ENV), "devices": rows}, indent=2))
        return EXIT_OK
    for r in rows:
        mark = "*" if r["in_use"] else " "
        print(f"{mark} {r['index']:<5} {r['device']} ({r['platform']}; {r['version']}, {r['compute_units']} compute "
              f"units)")
    print("* the device the kernels use")
    return EXIT_OK
