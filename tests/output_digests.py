"""What a user sees, as sha256 digests: every golden set (each datapath and stage at a fixed seed and
count), relit images from each engine, normal maps and arrays, mip levels, `datapath show --json`, all
made through the command line (`ptmsim.cli.main`) on a small synthetic capture made here.

`tests/test_output_digests.py` compares them with the digests recorded in
`tests/data/output_digests.json`; a redesign that changes none of what a user sees keeps them all.
Images are digested by their decoded pixels (a PNG's bytes depend on the zlib and libpng that wrote
it), every other file by its bytes. To record them again, after a change meant to alter outputs:

    .venv/bin/python -m tests.output_digests --write
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import io
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

RECORD = Path(__file__).resolve().parent / "data" / "output_digests.json"

#: Evaluation presets, then the stage presets, each with a golden set of this seed and count.
GOLDEN_SEED, GOLDEN_COUNT = 7, 150
EVALUATION = ["mmx", "mmx-wide", "mmx16", "vlsi", "vlsi-texel"]
STAGE_PRESETS = ["normals", "normals-table", "mip", "mip-trn", "mmx-lut", "mmx16-lut", "vlsi-lut", "gain", "specular",
                 "specular-squaring", "normals-rgb"]
LIGHT = ["0.3", "-0.2"]


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _pixels(path: Path) -> str:
    from PIL import Image

    with Image.open(path) as im:
        a = np.asarray(im)
    return _sha(f"{a.dtype} {a.shape}\n".encode() + np.ascontiguousarray(a).tobytes())


def _npy(path: Path) -> str:
    a = np.load(path)
    return _sha(f"{a.dtype} {a.shape}\n".encode() + np.ascontiguousarray(a).tobytes())


def _tree(directory: Path) -> str:
    """Every file below ``directory`` by its name and bytes (the output marker excluded: it names a PID)."""
    h = hashlib.sha256()
    for f in sorted(p for p in directory.rglob("*") if p.is_file() and not p.name.startswith(".ptmsim")):
        h.update(f"{f.relative_to(directory).as_posix()} {_sha(f.read_bytes())}\n".encode())
    return h.hexdigest()


def _run(argv: list[str]) -> str:
    """One command, in process; its stdout (asserting exit status 0)."""
    from ptmsim.cli import main

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(argv)
    if code != 0:
        raise SystemExit(f"ptmsim {' '.join(argv)} exited {code}")
    return out.getvalue()


def compute(work: Path, progress=None) -> dict[str, str]:
    """The digests, made in the empty folder ``work``."""
    say = progress or (lambda name: None)
    d: dict[str, str] = {}
    cap = work / "cap"
    _run(["synth", "-o", str(cap), "--size", "48", "36", "--lights", "20", "--seed", "5"])
    lrgb, rgb = work / "lrgb.ptm", work / "rgb.ptm"
    _run(["fit", str(cap / "capture.lp"), "-o", str(lrgb)])
    _run(["fit", str(cap / "capture.lp"), "-o", str(rgb), "--format", "RGB"])
    lut, clut = work / "lut.ptm", work / "clut.ptm"
    _run(["palettise", str(lrgb), "-o", str(lut), "--entries", "24", "--seed", "1"])
    _run(["palettise", str(lrgb), "-o", str(clut), "--entries", "24", "--seed", "1", "--colour-in-table"])
    for f in (lrgb, rgb, lut, clut):
        d[f"file {f.name}"] = _sha(f.read_bytes())

    for name in EVALUATION + STAGE_PRESETS:
        say(f"golden {name}")
        out = work / f"golden-{name}"
        _run(["golden", "generate", "--datapath", name, "--seed", str(GOLDEN_SEED), "--count", str(GOLDEN_COUNT),
              "--out", str(out)])
        d[f"golden {name}"] = _tree(out)
        _run(["golden", "check", str(out)])  # the checker accepts it (kernel re-evaluation included)
        if name == "mmx":
            ptm_set = work / "golden-mmx-ptm"
            _run(["golden", "generate", "--datapath", name, "--seed", "1", "--count", "40", "--ptm", str(lrgb),
                  "--npz", "--out", str(ptm_set)])
            d["golden mmx --ptm --npz"] = _tree(ptm_set)

    n = 0

    def relight(key: str, src: Path, *args: str) -> None:
        nonlocal n
        n += 1
        png = work / f"relit-{n}.png"
        said = _run(["relight", str(src), "--light", *LIGHT, "-o", str(png), *args])
        d[f"relight {key}"] = _pixels(png)
        d[f"relight {key} stdout"] = _sha(said.replace(str(work), "WORK").encode())

    say("relight")
    for profile in ("canonical", "rtiviewer", "jpview"):
        relight(f"LRGB reference {profile}", lrgb, "--profile", profile)
        relight(f"RGB reference {profile}", rgb, "--profile", profile)
    relight("LRGB reference diffuse gain", lrgb, "--diffuse-gain", "2.5")
    relight("LRGB reference specular", lrgb, "--specular", "1", "0.6", "24")
    for engine in ("model", "opencl"):
        for name in EVALUATION:
            relight(f"LRGB {engine} {name}", lrgb, "--engine", engine, "--datapath", name)
            relight(f"RGB {engine} {name}", rgb, "--engine", engine, "--datapath", name)
        relight(f"LRGB {engine} vlsi --set", lrgb, "--engine", engine, "--datapath", "vlsi", "--set", "acc_bits=26",
                "--set", "lum_frac_bits=2")
        for name in ("mmx-lut", "mmx-wide-lut", "mmx16-lut", "vlsi-lut"):
            relight(f"LUT {engine} {name}", lut, "--engine", engine, "--datapath", name)
            relight(f"C_LUT {engine} {name}", clut, "--engine", engine, "--datapath", name)
        relight(f"LRGB {engine} diffuse gain float", lrgb, "--engine", engine, "--diffuse-gain", "2.5")
        relight(f"LRGB {engine} diffuse gain stage", lrgb, "--engine", engine, "--diffuse-gain", "2.5",
                "--gain-datapath", "gain", "--datapath", "vlsi")
        for spec in ("specular", "specular-squaring"):
            relight(f"LRGB {engine} {spec}", lrgb, "--engine", engine, "--specular", "1", "0.6", "24",
                    "--specular-datapath", spec, "--datapath", "mmx")

    say("normals")
    for i, (key, args) in enumerate((("reference", []), ("reference 16-bit", ["--bits", "16"]),
                      ("model normals", ["--engine", "model"]),
                      ("model normals-table", ["--engine", "model", "--datapath", "normals-table"]),
                      ("model --set", ["--engine", "model", "--set", "quot_frac=9", "--set", "sqrt=table"]),
                      ("opencl normals", ["--engine", "opencl"]),
                      ("opencl normals-table", ["--engine", "opencl", "--datapath", "normals-table"]),
                      ("ps", ["--method", "ps", "--capture", str(cap / "capture.lp")]),
                      ("rtiviewer", ["--profile", "rtiviewer"]),
                      ("seed", ["--method", "seed"]), ("lstsq", ["--method", "lstsq"]))):
        # named by position in this list (not by the digests so far): a set added elsewhere renames nothing
        png, npy = work / f"normals-{i}.png", work / f"normals-{i}.npy"
        said = _run(["normals", str(lrgb), "-o", str(png), "--npy", str(npy), *args])
        d[f"normals {key} png"], d[f"normals {key} npy"] = _pixels(png), _npy(npy)
        d[f"normals {key} stdout"] = _sha(said.replace(str(work), "WORK").encode())

    # added later than the rest, so the file names (and stdout digests) of the earlier ones stay
    relight("LRGB reference specular modulated", lrgb, "--specular", "1", "0.6", "24", "--specular-model", "modulated")
    for kind, src in (("LRGB", lrgb), ("RGB", rgb)):  # RTIViewer's operations (glibc's libm: this machine's)
        relight(f"{kind} rtiviewer diffuse gain", src, "--profile", "rtiviewer", "--diffuse-gain", "2")
        for pow_mode in ("double", "powi"):
            relight(f"{kind} rtiviewer specular {pow_mode}", src, "--profile", "rtiviewer", "--specular", "40%", "70%",
                    "75", "--rtiviewer-pow", pow_mode)

    say("mip")
    for method in ("float", "bytes"):
        out = work / f"mip-{method}"
        _run(["mip", str(lrgb), "-o", str(out), "--method", method])
        d[f"mip {method}"] = _tree(out)

    say("datapath show")
    for name in EVALUATION + ["mmx-lut", "vlsi-lut"]:
        d[f"datapath show {name}"] = _sha(_run(["datapath", "show", name, "--json", "--ptm", str(lrgb)])
                                             .replace(str(work), "WORK").encode())
    d["datapath list"] = _sha(_run(["datapath", "list"]).encode())
    verify = json.loads(_run(["verify", "--ptm", str(lrgb), "--lights", "3", "--json"]))
    verify.pop("device")  # the device's name is the machine's (checked in tests/test_kernels_devices.py)
    d["verify"] = _sha((json.dumps(verify, indent=2) + "\n").replace(str(work), "WORK")
                       .encode())

    say("hdl")
    for name in EVALUATION:
        out = work / f"rtl-{name}"
        _run(["hdl", "generate", "--datapath", name, "-o", str(out)])
        d[f"hdl generate {name}"] = _tree(out)

    say("parametric")
    for kind in ("focus", "time"):
        cap = work / f"param-{kind}"
        _run(["synth", "--kind", kind, "-o", str(cap), "--size", "48", "32", "--frames", "4"])
        # the frames by their pixels (a PNG's bytes are its zlib's), the parameter files by their bytes
        frames = sorted(cap.rglob("*.png"))
        d[f"synth {kind}"] = _sha("".join(f"{f.relative_to(cap).as_posix()} {_pixels(f)}\n" for f in frames).encode()
                                  + (cap / "params.lp").read_bytes() + (cap / "heldout.lp").read_bytes())
        fitted = work / f"param-{kind}.ptm"
        said = _run(["fit", str(cap / "params.lp"), "-o", str(fitted), "--fit-error", "--holdout", str(cap / "heldout.lp")])
        d[f"fit {kind}"] = _sha(fitted.read_bytes())
        d[f"fit {kind} stdout"] = _sha(said.replace(str(work), "WORK").encode())
        png = work / f"param-{kind}.png"
        _run(["relight", str(fitted), "--param", "0.3", "-0.4" if kind == "focus" else "0", "-o", str(png)])
        d[f"relight --param {kind}"] = _pixels(png)

    say("shader")  # the float-wire datapath (docs/shader.md): its golden set, its images by both engines
    out = work / "golden-shader-mediump"
    _run(["golden", "generate", "--datapath", "shader-mediump", "--seed", str(GOLDEN_SEED), "--count",
          str(GOLDEN_COUNT), "--out", str(out)])
    d["golden shader-mediump"] = _tree(out)
    _run(["golden", "check", str(out)])
    for engine in ("model", "opencl"):
        for name in ("shader-fp32", "shader-mediump", "shader-bf16"):
            relight(f"LRGB {engine} {name}", lrgb, "--engine", engine, "--datapath", name)
            relight(f"RGB {engine} {name}", rgb, "--engine", engine, "--datapath", name)
        relight(f"LRGB {engine} shader --set", lrgb, "--engine", engine, "--datapath", "shader-mediump", "--set",
                "fragment_fmt=e4m9,ftz", "--set", "rounding=RTZ", "--set", "contract=0")
    # Bump maps and BRDFs as PTMs from the capture's normal map: their tables' shadings once went through
    # BLAS (n @ light), whose last bits differ by CPU kernel (tests/test_ptm_fixed_order.py)
    say("bump2ptm, brdf2ptm")
    for key, command, args in (("bump2ptm", "bump2ptm", ()), ("bump2ptm --specular 20", "bump2ptm", ("--specular", "20")),
                               *((f"brdf2ptm {m}", "brdf2ptm", ("--model", m))
                                 for m in ("cook-torrance", "ward", "lafortune"))):
        out = work / f"{key.replace(' ', '_')}.ptm"
        said = _run([command, str(work / "cap" / "normals.png"), "-o", str(out), *args])
        d[f"{key} file"] = _sha(out.read_bytes())
        d[f"{key} stdout"] = _sha(said.replace(str(work), "WORK").encode())
    say("hdl stages")  # the stages' RTL (hdl.stage): its text and port map as written
    for name in ("mip", "mip-trn", "gain", "specular-squaring", "normals", "normals-table", "specular", "normals-rgb"):
        out = work / f"rtl-{name}"
        _run(["hdl", "generate", "--datapath", name, "-o", str(out)])
        d[f"hdl generate {name}"] = _tree(out)

    say("jpview operations")
    for kind, src in (("LRGB", lrgb), ("RGB", rgb)):
        relight(f"{kind} jpview diffuse gain", src, "--profile", "jpview", "--diffuse-gain", "3.5")
        relight(f"{kind} jpview specular", src, "--profile", "jpview", "--specular", "40%", "78%", "75")
    png, npy = work / "normals-jpview.png", work / "normals-jpview.npy"
    said = _run(["normals", str(lrgb), "-o", str(png), "--npy", str(npy), "--profile", "jpview"])
    d["normals jpview png"], d["normals jpview npy"] = _pixels(png), _npy(npy)
    d["normals jpview stdout"] = _sha(said.replace(str(work), "WORK").encode())

    say("hdl lookups")  # the palette lookups' two-phase RTL and its bench, as written
    for name in ("mmx-lut", "vlsi-lut"):
        out = work / f"rtl-{name}"
        _run(["hdl", "generate", "--datapath", name, "-o", str(out)])
        d[f"hdl generate {name}"] = _tree(out)
    return d


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--write", action="store_true", help=f"record the digests in {RECORD}")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="ptmsim_digests_") as tmp:
        digests = compute(Path(tmp), progress=lambda s: print(s, file=sys.stderr))
    if a.write:
        RECORD.parent.mkdir(exist_ok=True)
        RECORD.write_text(json.dumps(digests, indent=1, sort_keys=True) + "\n")
        print(f"recorded {len(digests)} digests in {RECORD}")
        return 0
    recorded = json.loads(RECORD.read_text())
    bad = sorted(k for k in set(digests) | set(recorded) if digests.get(k) != recorded.get(k))
    for k in bad:
        print(f"differs: {k}")
    print(f"{len(digests) - len(bad)} of {len(digests)} digests as recorded")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
