"""`ptmsim golden generate | check`: golden vectors for RTL testbenches."""

from __future__ import annotations

import json
import shlex
from pathlib import Path

import ptm
import rtl_model

from .._args import EXIT_BAD_INPUT, EXIT_OK, Parser, bounded_int, config, datapath_args, force_arg, warn

NAME = "golden"
HELP = "golden vectors for RTL testbenches: generate a set, or check one"
DESCRIPTION = ("Golden vectors: every stage of a datapath, exact to the bit, as $readmemh files (one fixed-width hex "
               "word per line) with a manifest.")


def add_arguments(s) -> None:
    gsub = s.add_subparsers(dest="golden_command", metavar="ACTION", required=True, parser_class=Parser)
    g = gsub.add_parser("generate", help="write a vector set",
                        description="Directed corners (with values one LSB either side of each rounding tie and "
                                    "saturation threshold), seeded random texels and lights, then texels of a PTM; "
                                    "per stage an input or expected-value file, frame constants in their own "
                                    "files, manifest.json with widths, counts and sha256. The same seed and config "
                                    "give byte-identical files; the directory appears whole or not at all. "
                                    "--datapath normals or normals-table: the normals datapath's set (every wire "
                                    "of docs/reflectance.md, --set on its fields), normals-rgb: its RGB form (the "
                                    "channels summed; --ptm an RGB PTM); --datapath mip or mip-trn: the "
                                    "byte mip-map datapath's (docs/mipmaps.md, --set rounding=MODE); --datapath "
                                    "mmx-lut, vlsi-lut (any PRESET-lut): the palette lookup's, both forms (colour per "
                                    "texel and in the table) over frame lights (docs/palettes.md); --datapath gain: the "
                                    "diffuse-gain stage's, specular or specular-squaring: the specular unit's "
                                    "(docs/reflectance.md; --set FIELD=V, normals.FIELD=V).")
    datapath_args(g)
    g.add_argument("--seed", type=bounded_int("--seed", 0, 2**63 - 1), default=0, help="0..2^63-1 (default 0)")
    g.add_argument("--out", required=True, metavar="DIR")
    g.add_argument("--ptm", metavar="FILE.ptm", help="texels for the third case kind (default: the synthetic PTM)")
    g.add_argument("--count", type=bounded_int("--count", 1, 10**7), default=10000,
                   help="random vectors, 1..10^7 (the evaluation datapaths: the PTM case adds a quarter as many; "
                        "the stages' sets: COUNT split over their generated kinds, the PTM case adds up to COUNT "
                        "more; default 10000)")
    g.add_argument("--npz", action="store_true", help="also write stages.npz with every file's values")
    force_arg(g)
    g.set_defaults(run=run_generate)
    g = gsub.add_parser("check", help="verify a set: manifest, files, regeneration, the kernel's outputs",
                        description="Validate the manifest (every violation named), report changed, missing or "
                                    "extra files anywhere in the tree, regenerate the set from what the manifest "
                                    "records (config, seed, count, the PTM by its content hash) and compare every "
                                    "file byte for byte, then re-evaluate every output with the OpenCL kernel. "
                                    "Exit status 0 only if everything agrees.")
    g.add_argument("dir", metavar="DIR")
    g.add_argument("--ptm", metavar="FILE.ptm", help="the PTM the set was made from, when it was (checked by content)")
    g.add_argument("--no-opencl", action="store_true", help="skip the OpenCL kernel's re-evaluation")
    g.add_argument("--json", action="store_true", help="print the verdict and problems as JSON")
    g.set_defaults(run=run_check)


def run(a) -> int:
    return {"generate": run_generate, "check": run_check}[a.golden_command](a)


def _command(a) -> str:
    """The command that makes these vectors, without --out: the same set regenerated anywhere has the same
    bytes. The PTM by its file name, not the path as typed (the manifest records its content hash)."""
    parts = ["ptmsim", "golden", "generate", "--datapath", a.datapath or "mmx", "--seed", str(a.seed), "--count",
             str(a.count)]
    parts += [x for setting in a.settings for x in ("--set", setting)] + (["--ptm", Path(a.ptm).name] if a.ptm else [])
    parts += ["--npz"] if a.npz else []
    return " ".join(shlex.quote(x) for x in parts)


def run_generate(a) -> int:
    import golden

    if a.count < 1:
        raise ptm.PtmError(f"--count must be at least 1, got {a.count}")
    p = ptm.read_ptm(a.ptm) if a.ptm else None
    ptm.refuse_inputs_inside(Path(a.out), [a.ptm])
    stage = rtl_model.stage_of(a.datapath)
    if stage is not None:
        sset = golden.stage_set(stage.name)
        if a.npz or (a.ptm and not sset.takes_ptm):
            what = "--npz" + (" and --ptm are" if not sset.takes_ptm else " is")
            raise ptm.PtmError(f"{what} for the evaluation datapaths' sets; a {a.datapath} set is its hex files")
        m = golden.generate_stage_set(stage.name, stage.configure(a.datapath, a.settings), a.out, a.seed, a.count, p,
                                      _command(a), a.force)
        print(f"wrote {sset.summary(m)} in {len(m['files'])} files to {a.out}")
        return EXIT_OK
    name = Path(a.ptm).name if a.ptm else None
    manifest, seconds = golden.generate(config(a.datapath, a.settings), a.out, a.seed, a.count, p, _command(a), a.npz,
                                        a.force, name)
    counts = ", ".join(f"{k} {v}" for k, v in manifest["counts"].items())
    print(f"wrote {manifest['vectors']} vectors ({counts}) in {len(manifest['files'])} files to {a.out}")
    missing = [k for k, v in manifest["thresholds_found"].items() if v == 0]
    if missing:
        warn(f"thresholds not reachable in the search pool: {'; '.join(missing)}")
    print(f"{manifest['vectors'] / seconds:,.0f} vectors/s ({seconds:.2f} s)")
    return EXIT_OK


def run_check(a) -> int:
    import golden

    problems = golden.check(a.dir, use_kernel=not a.no_opencl, ptm_file=a.ptm)
    manifest = golden.read_manifest(a.dir)
    kernel = not a.no_opencl and golden.has_kernel(manifest)
    n = manifest.get("vectors")
    if a.json:
        print(json.dumps({"directory": str(a.dir), "ok": not problems, "vectors": n, "problems": problems,
                          "kernel": kernel}, indent=2))
        return EXIT_BAD_INPUT if problems else EXIT_OK
    if problems:
        for p in problems:
            print(f"FAIL {p}")
        return EXIT_BAD_INPUT
    extra = ", every output re-evaluated by the OpenCL kernel agrees" if kernel else ""
    print(f"OK {a.dir}: the manifest is valid, every hash matches, the set regenerates byte for byte "
          f"({n} vectors){extra}")
    return EXIT_OK
