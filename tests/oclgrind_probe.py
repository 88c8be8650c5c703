"""Run the kernels under Oclgrind (a simulating OpenCL device with memory checking).

Invoked by tests/test_kernels_oclgrind.py in a subprocess, so that Oclgrind's
reports on stderr belong to this run alone. Prints one line per check.
"""

import numpy as np
import pyopencl as cl

import kernels
import rtl_model
from tests.helpers import random_ptm


def main() -> None:
    plat = [p for p in cl.get_platforms() if p.name == "Oclgrind"][0]
    ctx = cl.Context(plat.get_devices())
    rng = np.random.default_rng(0)
    for kind in ("LRGB", "RGB"):
        for h, w in ((1, 1), (3, 5), (7, 3)):
            p = random_ptm(rng, h, w, kind)
            # Oclgrind's interpreter lacks the saturating-add intrinsics LLVM's optimiser
            # makes of mmx16's PADDSW; unoptimised code has the same memory accesses.
            s = kernels.Session(p, ctx, extra_options=("-cl-opt-disable",))
            for name in rtl_model.PRESETS:
                for light in ((0.0, 0.0), (0.8, -0.6), (2.0, -1.5)):
                    img, _ = s.run(light, rtl_model.preset(name))
                    ok = np.array_equal(img, rtl_model.evaluate(p, light, rtl_model.preset(name)))
                    print(f"{kind} {h}x{w} {name} {light}: {'equal' if ok else 'DIFFERENT'}")
                s.luminance((0.3, 0.2), rtl_model.preset(name))
            s.evaluate_float((0.3, 0.2))
            s.launch_copy()
            s.finish()
            lu = rng.uniform(-2, 2, (h, w))
            img = s.evaluate((lu, -lu), rtl_model.preset("vlsi-texel"))
            ok = np.array_equal(img, rtl_model.evaluate(p, (lu, -lu), rtl_model.preset("vlsi-texel")))
            print(f"{kind} {h}x{w} texel light map: {'equal' if ok else 'DIFFERENT'}")
    print("done")


if __name__ == "__main__":
    main()
