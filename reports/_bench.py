"""Throughput benchmarks: every figure measured in the same run, on the machine named.

Each engine gets one warm-up frame; then the engines of a size are timed in
interleaved rounds (so a burst of noise on this shared machine hits all of
them alike), each round repeating an engine's frame until its share of
``min_seconds`` has passed. A figure is the median time per frame over the
rounds. A different light every frame, so nothing carries over. An engine
measured against no roofline probe, and probe to none, whose warm-up frame
alone outlasts a round's share is timed in `SLOW_ROUNDS` rounds of one frame
each (its figure still a median; `round_seconds` shows how many): the seven
rounds exist to pair an engine with its probe moments apart, and a 5 s frame
seven times over is most of a report's run time.
"""

from __future__ import annotations

import dataclasses
import os
import platform
import statistics
import time
from typing import Callable

import numpy as np

import ptm
import rtl_model

__all__ = ["ROUNDS", "SLOW_ROUNDS", "SEED_MPIXELS", "Engine", "Figure", "bench_ptm", "machine_name", "engines_for",
           "run_bench"]

#: The seed's MMX figure: 6.5 Mpixel/s on a 1 GHz CPU (software only).
SEED_MPIXELS = 6.5
#: Bytes one LRGB frame moves per texel (six coefficients and RGB read, RGB written);
#: the per-texel light datapath also reads two int32 light planes; an RGB PTM's frame
#: reads 18 coefficients and writes RGB.
FRAME_BYTES = 12
TEXEL_BYTES = 20
RGB_FRAME_BYTES = 21
#: The normals datapath reads five coefficient planes and writes three bytes and a valid flag; the
#: float64 normals read five and write three float64s (counted as the map's three bytes).
NORMALS_BYTES = rtl_model.STAGES["normals"].bench_bytes
#: Normals in numpy are slow (measured on the random bench PTM, most of whose texels take the rim
#: search: float64 0.2 Mtexel/s, the model 1.3-3.6): measured up to these sizes only.
FLOAT_NORMALS_LIMIT = 256
MODEL_NORMALS_LIMIT = 1024
#: A palette lookup (docs/palettes.md) per texel: the index and R, G, B read, R, G, B written (PTM_LUT);
#: with the colour in the table, the index read and R, G, B written (PTM_C_LUT).
LUT_BYTES = 7
C_LUT_BYTES = 4
#: One mip level from the one above: nine bytes read per texel above, a quarter as many written.
MIP_BYTES = 11
#: The diffuse-gain stage reads six coefficient bytes, two int32 quotients and a valid byte, and writes six
#: int64 words; the specular unit reads the normal (two int32 quotients, z, valid) and three colour bytes and
#: writes three (the numpy model's int64 inputs are counted at the wires' bytes).
GAIN_BYTES = rtl_model.STAGES["gain"].bench_bytes
SPECULAR_BYTES = rtl_model.STAGES["specular"].bench_bytes
#: The float64 diffuse gain and specular enhancement compute the float normals (the rim search): measured up
#: to this size only.
FLOAT_REFLECTANCE_LIMIT = 256
#: Storing a PTM: palettising it (K-means, 256 entries) and coding it as lossless JPEG-LS (every plane against
#: every earlier one, 45 encodes) and decoding that, measured up to this size only: seconds per frame (about 2
#: and 0.3 at 256^2 on the Xeon, the palettiser 3.5 on the AMD host; 3.5 and 5 at 1024^2), and not at all in the quick report (``storage=False``).
STORE_LIMIT = 256
STORE_BYTES = 9  # the PTM's own bytes per texel
ROUNDS = 7
SLOW_ROUNDS = 3
#: With nothing measured before, a first frame must pass twice one_frame_above to be the figure alone: a first
#: frame pays its page faults and built tables (float64 normals at 256^2: 0.8-1.0 s cold, 0.5 s after), and an
#: engine just under the limit would otherwise be published at its cold time.
FIRST_FRAME_FACTOR = 2


@dataclasses.dataclass(frozen=True)
class Engine:
    name: str
    bytes_per_texel: int
    frame: Callable[[int], object]
    probe: str | None = None  # the roofline probe this engine is measured against
    sync: Callable[[], None] | None = None  # waits for queued device work


@dataclasses.dataclass(frozen=True)
class Figure:
    engine: str
    size: int  # texels per side
    seconds_per_frame: float
    repeats: int
    bytes_per_texel: int
    probe: str | None = None
    roofline_fraction: float | None = None
    round_seconds: tuple = ()  # seconds per frame in each interleaved round
    round_fractions: tuple = ()  # the probe's time over the engine's in each round (the fraction is their median)
    loop: str | None = None  # the widest registers of the work-item loop PoCL compiled (kernels.loop_width)
    single_frame: bool = False  # timed on one frame only (run_bench's one_frame_above: a slow host engine)

    @property
    def texels(self) -> int:
        return self.size * self.size

    @property
    def mpixels_per_s(self) -> float:
        return self.texels / self.seconds_per_frame / 1e6

    @property
    def gb_per_s(self) -> float:
        return self.texels * self.bytes_per_texel / self.seconds_per_frame / 1e9

    def as_dict(self) -> dict:
        return {"engine": self.engine, "size": self.size, "texels": self.texels,
                "seconds_per_frame": self.seconds_per_frame, "repeats": self.repeats,
                "mpixels_per_s": self.mpixels_per_s, "gb_per_s": self.gb_per_s,
                "roofline_probe": self.probe, "roofline_fraction": self.roofline_fraction,
                "round_seconds": list(self.round_seconds), "round_fractions": list(self.round_fractions),
                "loop": self.loop, "single_frame": self.single_frame}

    @property
    def fraction_range(self) -> tuple[float, float] | None:
        """The lowest and highest per-round fraction: how far one run's rounds disagree."""
        return (min(self.round_fractions), max(self.round_fractions)) if self.round_fractions else None


def machine_name() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.machine()}"


def device_facts() -> dict:
    """The OpenCL device the kernels run on: its label, and for PoCL the LLVM CPU it compiles for."""
    import kernels

    dev = kernels.get_context().devices[0]
    return {"device": kernels.device_label(dev),
            "target_cpu": kernels.target_cpu(dev.version) if kernels.is_pocl(dev) else None}


def _warm_up(e: Engine) -> tuple[float, str | None]:
    """The first frame (builds, caches, first touch of buffers: a slow host engine's is kept as its first
    round, where a multi-second frame's page faults are a small part): its seconds, and for an OpenCL engine the
    width of the work-item loop of the last kernel it launched that is its own (not a partial vector's)."""
    if e.sync is None:  # not an OpenCL engine
        t0 = time.perf_counter()
        e.frame(0)
        return time.perf_counter() - t0, None
    import kernels

    t0 = time.perf_counter()
    with kernels.recording() as used:
        e.frame(0)
        e.sync()
    seconds = time.perf_counter() - t0
    whole = [(prog, name, size) for prog, name, options, size in used if "-DPARTIAL_VECTOR=1" not in options]
    return seconds, (kernels.loop_width(*whole[-1]) if whole else None)


def bench_ptm(size: int, seed: int = 0, kind: str = "LRGB") -> ptm.Ptm:
    """A random PTM with HP's tablet scale and bias (every texel different, no cache luck)."""
    rng = np.random.default_rng(seed)
    if kind == "RGB":
        return ptm.Ptm(rng.integers(0, 256, (size, size, 3, 6), dtype=np.uint8), None,
                       np.full(6, 2.0), np.array([160, 160, 160, 127, 127, 0]))
    return ptm.Ptm(rng.integers(0, 256, (size, size, 6), dtype=np.uint8),
                   rng.integers(0, 256, (size, size, 3), dtype=np.uint8),
                   np.full(6, 2.0), np.array([160, 160, 160, 127, 127, 0]))


def bench_palette(p: ptm.Ptm, colour_in_table: bool, entries: int = 256, seed: int = 2) -> ptm.Ptm:
    """``p`` as a palettised PTM with a random table of ``entries`` and a random index per texel (the
    lookup's speed does not depend on how the table was made; K-means on 16M random texels would
    dominate the bench)."""
    rng = np.random.default_rng(seed)
    pal = ptm.Palette(table=rng.integers(0, 256, (entries, 6), dtype=np.uint8),
                      colour=rng.integers(0, 256, (entries, 3), dtype=np.uint8) if colour_in_table else None,
                      index=rng.integers(0, entries, (p.height, p.width), dtype=np.uint8))
    return ptm.Ptm(pal.coeffs(), pal.rgb() if colour_in_table else p.rgb, p.scale, p.bias, palette=pal)


def _light(i: int) -> tuple[float, float]:
    t = 0.7 * i
    return (0.6 * float(np.cos(t)), 0.6 * float(np.sin(t)))


def light_maps(h: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-texel lights as a scan converter leaves them for a point light near the surface: every
    texel its own (lu, lv), all inside the unit disk."""
    yy, xx = np.mgrid[0:h, 0:w]
    dx, dy, dz = (xx - 0.3 * w) / max(w, 1), (0.4 * h - yy) / max(h, 1), 0.8
    r = np.sqrt(dx * dx + dy * dy + dz * dz)
    return dx / r, dy / r


def engines_for(p: ptm.Ptm, opencl: bool = True, storage: bool = True) -> tuple[list[Engine], dict]:
    """The engines of the benchmark on ``p``, and facts about them (upload time)."""
    size = p.width
    engines = [Engine("numpy float64 reference", FRAME_BYTES, lambda i: ptm.relight(p, _light(i)))]
    maps = light_maps(p.height, p.width)
    for name in rtl_model.PRESETS:
        cfg = rtl_model.preset(name)
        if cfg.texel_light:  # its own light at every texel, quantised at the datapath's edge each frame
            engines.append(Engine(f"numpy model {name} (light maps)", TEXEL_BYTES,
                                  (lambda c: lambda i: rtl_model.evaluate(p, maps, c))(cfg)))
        engines.append(Engine(f"numpy model {name}", FRAME_BYTES,  # vlsi-texel: the frame's light at every texel
                              (lambda c: lambda i: rtl_model.evaluate(p, _light(i), c))(cfg)))
    lookup = rtl_model.lookup
    palettes = {form: bench_palette(p, form == "C_LUT") for form in ("LUT", "C_LUT")}
    for form, q in palettes.items():
        per = LUT_BYTES if form == "LUT" else C_LUT_BYTES
        for name in ("mmx-lut", "vlsi-lut"):
            engines.append(Engine(f"numpy model {name} {form}", per,
                                  (lambda q, c: lambda i: lookup.run_lookup(q, _light(i), c))(q, lookup.LOOKUP.preset(name))))
    if storage and size <= STORE_LIMIT:
        engines.append(Engine("ptm palettise (256 entries)", STORE_BYTES, lambda i: ptm.palettise(p, 256)))
        jls = ptm.encode_ptm(p, "JPEGLS_LRGB", near=0)
        engines.append(Engine("ptm JPEG-LS encode (lossless)", STORE_BYTES,
                              lambda i: ptm.encode_ptm(p, "JPEGLS_LRGB", near=0)))
        engines.append(Engine("ptm JPEG-LS decode", STORE_BYTES, lambda i: ptm.parse_ptm(jls)))
    engines.append(Engine("numpy mip level (float)", MIP_BYTES, lambda i: ptm.mip_level(p, "float")))
    engines.append(Engine("numpy mip level (bytes)", MIP_BYTES, lambda i: ptm.mip_level(p, "bytes")))
    if size <= FLOAT_NORMALS_LIMIT:
        engines.append(Engine("numpy float64 normals", NORMALS_BYTES - 1, lambda i: ptm.normals(p)))
    if size <= FLOAT_REFLECTANCE_LIMIT:
        engines.append(Engine("numpy float64 diffuse gain", GAIN_BYTES, lambda i: ptm.diffuse_gain(p, 2.0)))
        engines.append(Engine("numpy float64 specular", SPECULAR_BYTES, lambda i: ptm.specular(p, _light(i), 1.0, 0.5, 20)))
    shared: dict = {}  # the normals' quotients, made once for the stages after them
    for stage in rtl_model.STAGES.values():  # each stage's model alone, on its own inputs
        bench = stage.bench(p, _light, MODEL_NORMALS_LIMIT, shared)
        if bench is not None:
            engines.append(Engine(f"numpy model {bench.label}", bench.bytes, bench.frame))
    facts = {}
    if opencl:
        import kernels

        s = kernels.Session(p)
        facts["upload_seconds"] = s.upload_seconds
        lu = np.full((p.height, p.width), 0.31)
        lv = np.full((p.height, p.width), -0.27)  # one resident pair of light maps, as a scan converter leaves them
        engines.append(Engine("opencl roofline probe", FRAME_BYTES, lambda i: s.launch_copy(), sync=s.finish))
        engines.append(Engine("opencl roofline probe (light maps)", TEXEL_BYTES,
                              lambda i: s.launch_copy(with_light=True), sync=s.finish))
        for name in rtl_model.PRESETS:
            cfg = rtl_model.preset(name)
            if cfg.texel_light:
                s.upload_light(cfg, (lu, lv))
                engines.append(Engine(f"opencl {name}", TEXEL_BYTES,
                                      (lambda c: lambda i: s.launch(kernels.RESIDENT_LIGHT, c, count_events=False))(cfg),
                                      "opencl roofline probe (light maps)", s.finish))
            else:
                engines.append(Engine(f"opencl {name}", FRAME_BYTES,
                                      (lambda c: lambda i: s.launch(_light(i), c, count_events=False))(cfg),
                                      "opencl roofline probe", s.finish))
        engines.append(Engine("opencl mmx with event counters", FRAME_BYTES,
                              lambda i: s.launch(_light(i), rtl_model.preset("mmx")), "opencl roofline probe",
                              s.finish))
        engines.append(Engine("opencl float32", FRAME_BYTES, lambda i: s.launch_float(_light(i)),
                              "opencl roofline probe", s.finish))
        # RGB PTMs: three polynomials per texel and no colour multiply, against their own probe.
        r = kernels.Session(bench_ptm(size, seed=1, kind="RGB"))
        probe = "opencl roofline probe (RGB PTM)"
        engines.append(Engine(probe, RGB_FRAME_BYTES, lambda i: r.launch_copy(), sync=r.finish))
        for name in rtl_model.PRESETS:
            cfg = rtl_model.preset(name)
            if not cfg.texel_light:
                engines.append(Engine(f"opencl {name} RGB PTM", RGB_FRAME_BYTES,
                                      (lambda c: lambda i: r.launch(_light(i), c, count_events=False))(cfg), probe,
                                      r.finish))
        engines.append(Engine("opencl float32 RGB PTM", RGB_FRAME_BYTES, lambda i: r.launch_float(_light(i)), probe,
                              r.finish))
        for form, q in palettes.items():
            ps = kernels.PaletteSession(q)
            probe = f"opencl roofline probe ({form})"
            engines.append(Engine(probe, LUT_BYTES if form == "LUT" else C_LUT_BYTES, (lambda s: lambda i: s.launch_copy())(ps),
                                  sync=ps.finish))
            for name in ("mmx-lut", "vlsi-lut"):
                engines.append(Engine(f"opencl {name} {form}", LUT_BYTES if form == "LUT" else C_LUT_BYTES,
                                      (lambda s, c: lambda i: s.launch(_light(i), c, count_events=False))(
                                          ps, lookup.LOOKUP.preset(name)), probe, ps.finish))
        lights = [_light(i) for i in range(64)]
        for k in kernels.STAGE_KERNELS.values():  # each stage's kernel against its own probe
            if k.bench is not None and (k.bench_side is None or size <= k.bench_side):
                b = k.bench(p, lights, alone=False)
                engines.append(Engine(k.probe_label, k.bytes, b.probe, sync=b.session.finish))
                engines.append(Engine(k.label, k.bytes, b.frame, k.probe_label, b.session.finish))
    return engines, facts


def _time_round(e: Engine, seconds: float, start_index: int) -> tuple[float, int]:
    n, t0 = 0, time.perf_counter()
    while True:
        e.frame(start_index + n)
        if e.sync:
            e.sync()
        n += 1
        elapsed = time.perf_counter() - t0
        if elapsed >= seconds:
            return elapsed / n, n


def bench_subjects() -> tuple[str, ...]:
    """What ``--engines`` selects by: every architecture, every stage, every lookup preset, the float
    engines, the reference and the storage engines (a name selects every engine whose name holds it)."""
    return (tuple(rtl_model.ARCHITECTURES) + tuple(rtl_model.STAGES) + tuple(rtl_model.lookup.LOOKUP_PRESETS)
            + ("float32", "reference", "palettise", "JPEG-LS"))


def selected(engines: list[Engine], subjects) -> list[Engine]:
    """The engines named by ``subjects`` (see `bench_subjects`; ``lookup`` selects every lookup preset),
    with the roofline probes they are measured against."""
    if not subjects:
        return engines
    unknown = [s for s in subjects if s not in bench_subjects()]
    if unknown:
        raise ptm.PtmError(f"{unknown[0]!r} is none of {', '.join(bench_subjects())}", field="engines")

    def named(e: Engine) -> bool:
        words = e.name.replace("(", " ").replace(")", " ").split()
        return any(s in words or (s == "lookup" and any(w.endswith("-lut") for w in words)) for s in subjects)

    keep = [e for e in engines if named(e)]
    probes = {e.probe for e in keep if e.probe}
    return [e for e in engines if e in keep or e.name in probes]


def run_bench(sizes: list[int], min_seconds: float = 0.3, opencl: bool = True, progress=None,
              storage: bool = True, subjects=None, slow_rounds: int = SLOW_ROUNDS,
              one_frame_above: float | None = None) -> dict:
    """All figures, grouped by size; ``progress(figure)`` is called as each is made; ``subjects``: only
    the engines they name (`selected`), with their probes; ``slow_rounds``: the rounds of an engine
    slower than a round's share and paired with no probe (1 for a quick look, which takes one round of
    a slow engine with a probe too). ``one_frame_above``
    (seconds): a host engine (numpy, no device, no probe) whose frame, scaled by texels from the last
    size it ran at, would take longer, or (measured at no earlier size) whose first frame took
    `FIRST_FRAME_FACTOR` times longer, is timed on its first frame alone (``single_frame``): the
    report's 4096^2 numpy frames take 1-6 s each, the palettiser's 256^2 frame 3.5 s on the AMD host. (Scaling the 1024^2 frame instead was tried and
    rejected: numpy's frames at 4096^2 were 1.3-2.6x slower per texel than that predicts.)"""
    figures, facts = [], {}
    measured: dict[str, tuple[int, float]] = {}  # engine -> (size, seconds per frame) last measured
    for size in sizes:
        p = bench_ptm(size)
        engines, facts[size] = engines_for(p, opencl, storage)
        engines = selected(engines, subjects)
        paired = {e.probe for e in engines if e.probe}
        once = set()
        if one_frame_above is not None:
            for e in engines:
                if e.sync is None and not e.probe and e.name not in paired and e.name in measured:
                    at, spf = measured[e.name]
                    if spf * (size * size) / (at * at) > one_frame_above:
                        once.add(e.name)
        share = min_seconds / ROUNDS
        rounds_of, loops = {}, {}
        times = {e.name: [] for e in engines}
        repeats = {e.name: 0 for e in engines}
        for e in engines:
            seconds, loops[e.name] = _warm_up(e)
            # a quick look (one round) times a slow kernel once too, against its probe's round beside it (the
            # shader kernel's seven 1024^2 rounds were 2 of the quick report's 30 s)
            slow = seconds > share and e.name not in paired and (not e.probe or slow_rounds == 1)
            if (one_frame_above is not None and slow and e.sync is None and e.name not in measured
                    and seconds > FIRST_FRAME_FACTOR * one_frame_above):
                once.add(e.name)
            rounds_of[e.name] = slow_rounds if slow else ROUNDS
            if e.name in once:  # one frame: the warm-up's is the measurement
                times[e.name].append(seconds)
                repeats[e.name] += 1
                rounds_of[e.name] = 0
            elif slow and e.sync is None:
                # a host engine (numpy) builds nothing on its first frame: that frame is its first round
                # (a 4096^2 report pays 19 s less: the slow host engines' frames are 1-6 s each)
                times[e.name].append(seconds)
                repeats[e.name] += 1
                rounds_of[e.name] -= 1
        for r in range(ROUNDS):
            for e in engines:
                if r >= rounds_of[e.name]:
                    continue
                per_frame, n = _time_round(e, share, 1 + 1000 * r)
                times[e.name].append(per_frame)
                repeats[e.name] += n
        median = {name: statistics.median(v) for name, v in times.items()}
        for e in engines:
            fraction, rounds = None, ()
            if e.probe:
                # Per round, the probe's time over the engine's (moments apart: this machine's memory
                # bandwidth drifts between runs by 2x and more), then the median over rounds. The
                # same bytes move, so the time ratio is the GB/s ratio.
                rounds = tuple(p / t for p, t in zip(times[e.probe], times[e.name]))
                fraction = statistics.median(rounds)
            fig = Figure(e.name, size, median[e.name], repeats[e.name], e.bytes_per_texel, e.probe, fraction,
                         tuple(times[e.name]), rounds, loops[e.name], single_frame=e.name in once)
            measured[e.name] = (size, median[e.name])
            figures.append(fig)
            if progress:
                progress(fig)
    return {"machine": machine_name(), **(device_facts() if opencl else {"device": None, "target_cpu": None}),
            "seed_mpixels_per_s": SEED_MPIXELS, "rounds": ROUNDS,
            "min_seconds": min_seconds, "figures": figures,
            "upload_seconds": {size: f.get("upload_seconds") for size, f in facts.items()}}
