"""`ptmsim normals`: surface normals of a PTM (or by photometric stereo) as a normal map."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

import engines
import ptm
import rtl_model

from .._args import BARS, EXIT_OK, file_force_arg

NAME = "normals"
HELP = "surface normals of a PTM (or by photometric stereo) as a normal map"
DESCRIPTION = ("Each texel's normal, from the PTM alone or from the capture's photographs. --method robust (the "
               "default): a Lambertian normal fitted to the PTM sampled at 80 lights over the hemisphere, shadowed, "
               "beyond-the-terminator and highlight samples dropped; lstsq: the same fit over every sample; seed: "
               "where the PTM's polynomial is largest over the unit disk (the seed's stationary point where it is a "
               "maximum inside the disk, else the maximum on its rim; the fixed-point datapath's method); ps: "
               "least-squares photometric stereo from the photographs. Written as a normal map (x toward image "
               "right, y toward image top, z toward the viewer; RGB = round(m (N + 1) / 2)), optionally as float32 "
               ".npy; with --truth, prints the angular error.")


def add_arguments(s) -> None:
    stage = rtl_model.STAGES["normals"]
    s.add_argument("file", metavar="FILE.ptm")
    s.add_argument("-o", "--output", required=True, metavar="OUT.png")
    s.add_argument("--method", default=None, choices=list(ptm.NORMAL_METHODS) + ["ptm", "ps"],
                   help="robust (default with the reference engine): a Lambertian fit to the PTM sampled over the "
                        "hemisphere, outliers dropped; lstsq: the same fit, every sample; seed (or its older name "
                        "ptm; the default with --engine model/opencl and --profile rtiviewer): the polynomial's "
                        "maximum over the disk; ps: photometric stereo from --capture (docs/reflectance.md)")
    s.add_argument("--capture", metavar="CAPTURE.lp", help="the capture's light file (--method ps); its images "
                                                         "must be the PTM's size")
    s.add_argument("--npy", metavar="FILE.npy", help="also write the normals as float32 (H, W, 3), top-down")
    s.add_argument("--bits", type=int, choices=[8, 16], default=8, help="PNG bits per channel (default 8)")
    s.add_argument("--truth", metavar="NORMALS.npy",
                   help="ground-truth normals (ptmsim synth writes normals.npy): print the angular error")
    s.add_argument("--profile", default="canonical", choices=["canonical", "rtiviewer", "jpview"],
                   help="--method seed, reference engine: canonical, ptmsim's float64 normals (default); "
                        "rtiviewer, RTIViewer 1.1's own in float32 (its stationary point, its quartic rim solver), "
                        "and its normal map ((N + 1) / 2 x 255 truncated); jpview, the HP Java viewer's own "
                        "(HPNormals in double, its rim solver) and its normal map ((N + 1) / 2 x 255 rounded), "
                        "LRGB PTMs only (jpview's normal map of an RGB PTM fails)")
    s.add_argument("--engine", default="reference", choices=list(engines.ENGINES),
                   help="--method seed: reference, float64 (default); model: the fixed-point normals datapath "
                        "(rtl_model.normals; an RGB PTM's channels summed), its rim texels (out of the hardware's scope) from the "
                        "float64 rim maximum; opencl: the same datapath as an OpenCL kernel (bit-exact)")
    s.add_argument("--datapath", metavar="NAME", help="normals datapath preset for --engine model: "
                                                      + ", ".join(stage.presets) + " (default normals; "
                                                      "normals-rgb, the channels summed, for an RGB PTM)")
    s.add_argument("--set", dest="settings", action="append", default=[], metavar="FIELD=VALUE",
                   help="change one field of the normals datapath (" + ", ".join(stage.settable()) + "); repeatable")
    file_force_arg(s)


def _float_normals(a, p: ptm.Ptm) -> tuple[np.ndarray, str]:
    """The float64 normals (photometric stereo or the PTM's) and how they were found."""
    if a.profile == "rtiviewer":
        if a.method != "seed" or a.capture or a.engine != "reference" or a.bits != 8:
            raise ptm.PtmError("--profile rtiviewer is RTIViewer's normals from the PTM (its maximum of the "
                               "polynomial): --method seed with the reference engine, 8-bit map, no --capture")
        n, path = ptm.rtiviewer_normals(p, progress=BARS)
        counts = np.bincount(path.reshape(-1), minlength=len(ptm.RTIVIEWER_NORMAL_PATHS))
        return n, "RTIViewer's (float32): " + ", ".join(f"{k} {int(v)}" for k, v in
                                                        zip(ptm.RTIVIEWER_NORMAL_PATHS, counts))
    if a.profile == "jpview":
        if a.method != "seed" or a.capture or a.engine != "reference" or a.bits != 8:
            raise ptm.PtmError("--profile jpview is jpview's normals from the PTM (HPNormals): --method seed with "
                               "the reference engine, 8-bit map, no --capture")
        if p.kind != "LRGB":
            raise ptm.PtmError("jpview draws no normal map of an RGB PTM (its NormalMapOp reads the LRGB normals, "
                               "which an RGBPTM does not have, and throws): use --profile canonical or rtiviewer",
                               field="kind")
        n, path = ptm.jpview_normals(p, progress=BARS)
        counts = np.bincount(path.reshape(-1), minlength=len(ptm.JPVIEW_NORMAL_PATHS))
        return n, "jpview's (HPNormals, double, stored as float): " + ", ".join(
            f"{k} {int(v)}" for k, v in zip(ptm.JPVIEW_NORMAL_PATHS, counts))
    if a.method == "ps":
        if not a.capture:
            raise ptm.PtmError("--method ps needs the capture: --capture CAPTURE.lp")
        capture = ptm.load_capture(a.capture, progress=BARS)
        shape = capture.images.shape[1:3]
        if shape != (p.height, p.width):
            raise ptm.PtmError(f"the capture's images are {shape[1]}x{shape[0]}, the PTM {p.width}x{p.height}",
                               field="capture")
        return ptm.photometric_stereo(capture), f"photometric stereo from {len(capture.lights)} images"
    if a.capture:
        raise ptm.PtmError(f"--capture is for --method ps; --method {a.method} reads the PTM only")
    if a.method != "seed":
        label = ("robust Lambertian fit" if a.method == "robust" else "least-squares Lambertian fit")
        return (ptm.normals_by(p, a.method, progress=BARS),
                f"{label} to the PTM at {len(ptm.hemisphere_lights())} lights over the hemisphere")
    nrm = ptm.normals(p, progress=BARS)
    return nrm.normals, "from the PTM: " + ", ".join(f"{k} {v}" for k, v in nrm.counts.items())


def _refuse_datapath(a, p: ptm.Ptm) -> None:
    if (a.datapath or a.settings) and a.engine == "reference":
        raise ptm.PtmError("--datapath and --set configure the normals datapath: add --engine model")
    if a.engine == "reference":
        return
    if a.method != "seed":
        raise ptm.PtmError(f"--engine {a.engine} is the fixed-point normals datapath, which computes the seed's "
                           f"method (the polynomial's maximum); --method {a.method} has no datapath: use --method "
                           "seed, or the reference engine")
    if a.bits == 16:
        raise ptm.PtmError("the normals datapath writes 8-bit normal-map bytes; leave out --bits 16")


def _truth(a, shape) -> np.ndarray | None:
    if not a.truth:
        return None
    try:
        with ptm.open_regular(a.truth, "a .npy file") as f:
            truth = np.load(f)
    except (OSError, ValueError) as e:
        raise ptm.PtmError(f"cannot read {a.truth}: {e}", field="truth") from None
    if truth.shape != shape:
        raise ptm.PtmError(f"{a.truth} holds {truth.shape}, the normals are {shape}", field="truth")
    return truth


def _refuse_outputs(a) -> None:
    """The PNG and the .npy: neither an input (the PTM, the capture and its images, the truth), nor each other."""
    inputs = [a.file, a.truth, a.capture]
    if a.capture:
        inputs += [Path(a.capture).parent / q for q in ptm.read_lp(a.capture).paths or ()]
    ptm.check_output(a.output, "png", inputs, a.force)
    if a.npy:
        if Path(a.npy).resolve() == Path(a.output).resolve():
            raise ptm.PtmError("is also the PNG's name; give the .npy another", file=a.npy)
        ptm.check_output(a.npy, "npy", inputs, a.force)


def _method(a) -> str:
    """--method, its older name ptm read as seed; unset: robust, or seed where only the seed's method exists
    (a datapath engine, the viewer profiles)."""
    if a.method == "ptm":
        return "seed"
    if a.method is None:
        return "seed" if a.engine != "reference" or a.profile in ("rtiviewer", "jpview") else "robust"
    return a.method


def run(a) -> int:
    a.method = _method(a)
    p = ptm.read_ptm(a.file)
    _refuse_outputs(a)
    _refuse_datapath(a, p)  # before any normals are computed or a capture is loaded
    n, how = _float_normals(a, p)
    image = None
    if a.engine != "reference":
        # an RGB PTM's channels summed by default (normals-rgb); a config of the other kind is refused by name
        default = "normals" if p.kind == "LRGB" else "normals-rgb"
        cfg = rtl_model.STAGES["normals"].configure(a.datapath or default, a.settings)
        rtl_model.normals.check_input(cfg, p.coeffs, p.kind)
        m = engines.normals_map(p, cfg, a.engine, n)
        image, n = m.image, m.normals
        how = (f"normals datapath {cfg.name} ({a.engine}): {int(m.valid.sum())} texels in fixed point, "
               f"{int((~m.valid).sum())} from the float64 rim maximum"
               + (f", {m.events['quot']} quotients saturated" if m.events["quot"] else ""))
    truth = _truth(a, n.shape)
    if a.profile == "rtiviewer":
        image = ptm.rtiviewer_normal_map(n)
    elif a.profile == "jpview":
        image = ptm.jpview_normal_map(n)
    ptm.write_png(ptm.normal_map_bytes(n, a.bits) if image is None else image, a.output, force=a.force)
    if a.npy:
        buf = io.BytesIO()
        np.save(buf, n.astype(np.float32))
        ptm.atomic_write_bytes(a.npy, buf.getvalue(), "npy", a.force)
    print(f"wrote {a.output}{' and ' + a.npy if a.npy else ''}: {p.width}x{p.height} normals, {how}")
    if truth is not None:
        unit = n.astype(np.float64)
        unit /= np.linalg.norm(unit, axis=-1, keepdims=True)  # a viewer's float32 unit vectors, to float64
        err = ptm.angular_error(unit, truth)
        print(f"angular error against {a.truth}: mean {err.mean():.2f}, median {np.median(err):.2f}, "
              f"95th percentile {np.percentile(err, 95):.2f} degrees")
    return EXIT_OK
