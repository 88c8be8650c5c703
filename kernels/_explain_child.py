"""The child process of `kernels.explain`: build, warm and time one engine and its roofline
probe in a process whose PoCL keeps its compiled kernels (the parent sets the environment).

argv: ENGINE SIZE RGB_PTM SECONDS OUT. Writes {"engine": Mpixel/s, "probe": Mpixel/s, "fraction":
the median over rounds of probe time / engine time} to the file
OUT (PoCL prints its remarks on stdout and stderr); writes "@@engine" and "@@probe" to both
before each is first built, so the parent can tell whose remarks follow."""

from __future__ import annotations

import json
import statistics
import sys
import time

import numpy as np


def clock_ghz(s) -> float:
    """The clock of the core running the clock probe (3 cycles per step of its chain), the
    fastest of 5 runs of 2^26 steps."""
    import pyopencl as cl

    buf = cl.Buffer(s.ctx, cl.mem_flags.READ_WRITE | cl.mem_flags.COPY_HOST_PTR, hostbuf=np.ones(1, np.uint32))
    kern = s.kernel("ptm_copy.cl", "clock_chain")
    steps = 1 << 26
    kern(s.queue, (1,), (1,), buf, np.uint32(1 << 10))
    s.finish()
    best = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        kern(s.queue, (1,), (1,), buf, np.uint32(steps))
        s.finish()
        best = min(best, time.perf_counter() - t0)
    return 3 * steps / best / 1e9


def main(argv: list[str]) -> int:
    import ptm
    import rtl_model
    from kernels import RESIDENT_LIGHT, STAGE_KERNELS, Session

    engine, size, rgb_ptm, seconds, out = argv[0], int(argv[1]), bool(int(argv[2])), float(argv[3]), argv[4]
    rng = np.random.default_rng(0)  # the benchmark's PTM: random bytes, HP's tablet scale and bias
    shape = (size, size, 3, 6) if rgb_ptm else (size, size, 6)
    p = ptm.Ptm(rng.integers(0, 256, shape, dtype=np.uint8),
                None if rgb_ptm else rng.integers(0, 256, (size, size, 3), dtype=np.uint8),
                np.full(6, 2.0), np.array([160, 160, 160, 127, 127, 0]))
    lights = [(0.6 * float(np.cos(0.7 * i)), 0.6 * float(np.sin(0.7 * i))) for i in range(64)]
    texel = engine in rtl_model.PRESETS and rtl_model.preset(engine).texel_light
    if engine in STAGE_KERNELS:  # the stage kernels alone, against their own probes
        bench = STAGE_KERNELS[engine].bench(p, lights, alone=True)
        s, frame, probe = bench.session, bench.frame, bench.probe
    else:
        s = Session(p)
        probe = lambda i: s.launch_copy(with_light=texel)  # noqa: E731
        if engine == "float32":
            frame = lambda i: s.launch_float(lights[i % 64])  # noqa: E731
        elif engine == "probe":
            frame = lambda i: s.launch_copy()  # noqa: E731
        elif texel:
            cfg = rtl_model.preset(engine)
            s.upload_light(cfg, (np.full((size, size), 0.31), np.full((size, size), -0.27)))
            frame = lambda i: s.launch(RESIDENT_LIGHT, cfg, count_events=False)  # noqa: E731
        else:
            cfg = rtl_model.preset(engine)
            frame = lambda i: s.launch(lights[i % 64], cfg, count_events=False)  # noqa: E731
    for marker, f in (("@@engine", frame), ("@@probe", probe)):
        print(marker, file=sys.stderr, flush=True)
        print(marker, flush=True)
        f(0)
        s.finish()
    times = {"engine": [], "probe": []}
    for r in range(7):  # interleaved rounds, medians: a burst of noise hits both alike
        for name, f in (("engine", frame), ("probe", probe)):
            n, t0 = 0, time.perf_counter()
            while True:
                f(n)
                s.finish()
                n += 1
                if time.perf_counter() - t0 >= seconds / 14:
                    break
            times[name].append((time.perf_counter() - t0) / n)
    doc = {k: size * size / statistics.median(v) / 1e6 for k, v in times.items()}
    doc["ghz"] = clock_ghz(s)
    doc["device"] = s.ctx.devices[0].version  # "OpenCL 3.0 PoCL HSTR: pthread-x86_64-...-rocketlake"
    # The fraction of the roofline per round (probe and engine moments apart), then the median.
    doc["fraction"] = statistics.median(p / t for p, t in zip(times["probe"], times["engine"]))
    with open(out, "w") as f:
        json.dump(doc, f)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
