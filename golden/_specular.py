"""Golden vectors for the specular unit (rtl_model.specular; docs/reflectance.md): every wire of every vector
as a $readmemh file, the frame registers repeated per vector, each frame's power table (a table config),
a manifest; and the checker (regenerate and compare byte for byte, then the OpenCL kernel's outputs).

Cases, each a frame (light, kd, ks, n): directed corners (N straight up, N along H, the quotient and z
wires' ends, colour bytes 0 and 255, kd and ks at 0, 1 and 100, invalid texels), random normals and colours
under random frames, and a PTM's normals from the normals datapath with its vlsi image as the colour."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

import ptm
import rtl_model
from rtl_model import Rounding
from rtl_model import normals as nfixed
from rtl_model import specular as fixed

from ._check import regenerated_problems, set_values
from ._generate import TOOL, default_ptm, ptm_digest, wire_file, write_set
from ._hexfile import encode_hex
from ._normals import normals_config_dict, normals_config_from_dict

__all__ = ["generate_specular", "check_specular_golden", "specular_config_dict", "specular_config_from_dict"]

_GROUP = 4096


def specular_config_dict(cfg: fixed.SpecularConfig) -> dict:
    return {"name": cfg.name, "normals": normals_config_dict(cfg.normals), "half_frac": cfg.half_frac,
            "dot_frac": cfg.dot_frac, "dot_round": cfg.dot_round.name, "power": cfg.power,
            "table_bits": cfg.table_bits, "pow_frac": cfg.pow_frac, "pow_round": cfg.pow_round.name,
            "coef_frac": cfg.coef_frac}


def specular_config_from_dict(d: dict) -> fixed.SpecularConfig:
    return fixed.SpecularConfig(name=str(d["name"]), normals=normals_config_from_dict(d["normals"]),
                                half_frac=int(d["half_frac"]), dot_frac=int(d["dot_frac"]),
                                dot_round=Rounding[d["dot_round"]], power=str(d["power"]),
                                table_bits=int(d["table_bits"]), pow_frac=int(d["pow_frac"]),
                                pow_round=Rounding[d["pow_round"]], coef_frac=int(d["coef_frac"]))


def _groups(cfg: fixed.SpecularConfig, seed: int, count: int, p: ptm.Ptm) -> list[dict]:
    """Vector groups: {kind, quot (k, 2), z (k,), valid (k,), diffuse (k, 3), light, kd, ks, n}."""
    rng = np.random.default_rng(seed)
    f = cfg.normals.quot_frac
    one, lim = 1 << f, 1 << (f + 1)
    integer = cfg.power == "squaring"
    light = (0.3, 0.2)
    h = fixed.half_vector(*light)
    hq = np.rint(h * one).astype(np.int64)
    normals = [(0, 0, one), (hq[0], hq[1], hq[2]), (lim - 1, lim - 1, lim - 1), (-lim, -lim, 0), (one, 0, 0),
               (0, -one, 0), (-hq[0], -hq[1], 0)]
    quot = np.array([[u, v] for u, v, _ in normals], np.int64)
    z = np.array([w for _, _, w in normals], np.int64)
    colours = np.array([[0, 0, 0], [255, 255, 255], [255, 0, 128]], np.int64)
    q = np.repeat(quot, len(colours), axis=0)
    zz = np.repeat(z, len(colours))
    dif = np.tile(colours, (len(normals), 1))
    k = q.shape[0]
    groups = []
    for kd, ks, n in ((1.0, 1.0, 20.0), (0.0, 1.0, 1.0), (1.0, 0.0, 64.0), (100.0, 100.0, 5.0),
                      (0.5, 2.0, 64.0 if integer else 7.5)):
        for valid in (True, False):
            groups.append({"kind": "corner", "quot": q, "z": zz, "valid": np.full(k, valid), "diffuse": dif,
                           "light": light, "kd": kd, "ks": ks, "n": n})
    for s in range(0, max(1, count), _GROUP):
        k = min(_GROUP, max(1, count) - s)
        th, ph = rng.uniform(0, 2 * np.pi, k), rng.uniform(0, np.pi / 2, k)
        qq = np.rint(np.stack([np.sin(ph) * np.cos(th), np.sin(ph) * np.sin(th)], axis=1) * one).astype(np.int64)
        r, t = float(np.sqrt(rng.uniform(0, 1.3))), float(rng.uniform(0, 2 * np.pi))
        n = float(rng.integers(1, 129)) if integer else float(rng.uniform(0.5, 128))
        groups.append({"kind": "random", "quot": np.clip(qq, -lim, lim - 1), "z": np.rint(np.cos(ph) * one).astype(np.int64),
                       "valid": rng.integers(0, 8, k) > 0, "diffuse": rng.integers(0, 256, (k, 3)),
                       "light": (r * np.cos(t), r * np.sin(t)), "kd": float(rng.uniform(0, 2)),
                       "ks": float(rng.uniform(0, 2)), "n": n})
    nr = nfixed.run_normals(cfg.normals, p.coeffs, p.scale, p.bias, quotients=True)
    diffuse = rtl_model.evaluate(p, light, rtl_model.preset("vlsi"))
    idx = rng.choice(p.width * p.height, min(max(1, count // 4), p.width * p.height), replace=False)
    groups.append({"kind": "ptm", "quot": nr.quot.reshape(-1, 2)[idx], "z": nr.z.reshape(-1)[idx],
                   "valid": nr.valid.reshape(-1)[idx], "diffuse": diffuse.reshape(-1, 3)[idx].astype(np.int64),
                   "light": light, "kd": 1.0, "ks": 0.5, "n": 20.0})
    return groups


def _build(cfg, seed, count, p, command) -> tuple[dict[str, bytes], dict]:
    src = default_ptm(seed) if p is None else p
    fmts = {w.stage: w for w in fixed.specular_wires(cfg)}
    cols: dict[str, list] = {}
    cases, first, events = [], 0, {"ndoth": 0, "out": 0}
    out, meta = {}, {}
    for j, gr in enumerate(_groups(cfg, seed, count, src)):
        fr = fixed.specular_frame(cfg, gr["light"], gr["kd"], gr["ks"], gr["n"])
        r = fixed.run_specular(cfg, gr["quot"], gr["z"], gr["valid"], gr["diffuse"], gr["light"], gr["kd"], gr["ks"],
                               gr["n"], trace=True)
        k = gr["quot"].shape[0]
        for key in events:
            events[key] += r.events[key]
        regs = {"half": np.tile(np.array(fr.half, np.int64), (k, 1)), "kd": np.full(k, fr.kd, np.int64),
                "ks": np.full(k, fr.ks, np.int64)}
        for name, v in list(regs.items()) + list(r.stages.items()):
            v = np.asarray(v).reshape(k, -1)
            for lane in range(v.shape[1]):
                stem = f"{name}_{lane}" if v.shape[1] > 1 else name
                cols.setdefault(stem, [name, lane, []])[2].append(v[:, lane].astype(np.int64))
        case = {"kind": gr["kind"], "first": first, "count": k, "light": [float(x) for x in gr["light"]],
                "kd": gr["kd"], "ks": gr["ks"], "n": gr["n"]}
        if fr.table is not None:  # the frame's ROM, as a testbench loads it
            name = f"pow_table_{j:03d}.hex"
            data = encode_hex(fr.table, fmts["pow"].bits, [f"ptmsim golden vectors (specular unit): the power table of "
                                                          f"case {j}, 2^{cfg.table_bits} + 1 entries u({fmts['pow'].bits})."
                                                          f"{cfg.pow_frac}", f"command: {command}"])
            out[name] = data
            meta[name] = {"wire": "pow_table", "lane": 0, "bits": fmts["pow"].bits, "signed": False,
                          "format": str(fmts["pow"].format()), "sha256": hashlib.sha256(data).hexdigest()}
            case["table"] = name
        cases.append(case)
        first += k
    for stem, (wire, lane, vs) in sorted(cols.items()):
        out[f"{stem}.hex"], meta[f"{stem}.hex"] = wire_file("specular unit", stem, wire, lane, np.concatenate(vs),
                                                            fmts[wire].format(), command,
                                                            f"seed {seed}, datapath {cfg.name}, {first} vectors")
    manifest = {"tool": TOOL, "kind": "specular", "command": command, "seed": seed, "count": count, "vectors": first,
                "ptm": {"synthetic": p is None, "sha256": ptm_digest(src)}, "datapath": cfg.name,
                "config": specular_config_dict(cfg), "cases": cases, "events": events,
                "counts": {k: sum(c["count"] for c in cases if c["kind"] == k) for k in ("corner", "random", "ptm")},
                "files": meta}
    return out, manifest


def generate_specular(cfg: fixed.SpecularConfig, out, seed: int = 0, count: int = 1000, p: ptm.Ptm | None = None,
                      command: str = "", force: bool = False) -> dict:
    """Write a set into ``out`` atomically; return its manifest."""
    if p is not None and p.kind != "LRGB":
        raise ptm.PtmError("the specular unit takes an LRGB PTM's normals", field="format")
    files, manifest = _build(cfg, seed, count, p, command or f"golden.generate_specular({cfg.name}, seed={seed})")
    write_set(out, files, manifest, force)
    return manifest


def check_specular_golden(directory: str | Path, manifest: dict, use_kernel: bool = True,
                          ptm_file: str | Path | None = None) -> list[str]:
    """Problems in a specular set: files missing, extra or changed; the set regenerated and compared byte
    for byte; then the kernel's output bytes on the set's inputs, case by case."""
    directory = Path(directory)
    try:
        cfg = specular_config_from_dict(manifest["config"])
        files, seed, count = manifest["files"], int(manifest["seed"]), int(manifest["count"])
    except (KeyError, TypeError, ValueError) as e:
        return [f"manifest: {e}"]
    problems = regenerated_problems(directory, manifest, ptm_file,
                                    lambda p: _build(cfg, seed, count, p, manifest["command"]))
    if problems or not use_kernel:
        return problems
    import kernels

    def val(stem):
        return set_values(directory, files, stem)

    quot = np.stack([val("in_quot_0"), val("in_quot_1")], axis=1)
    z, valid = val("in_z"), val("in_valid").astype(bool)
    diffuse = np.stack([val(f"in_diffuse_{c}") for c in range(3)], axis=1)
    outs = np.stack([val(f"out_{c}") for c in range(3)], axis=1)
    for case in manifest["cases"]:
        a, k = case["first"], case["count"]
        r = kernels.specular_kernel(cfg, quot[a:a + k], z[a:a + k], valid[a:a + k], diffuse[a:a + k],
                                    tuple(case["light"]), case["kd"], case["ks"], case["n"])
        for c in range(3):
            if not np.array_equal(r.out[:, c], outs[a:a + k, c]):
                problems.append(f"kernel out_{c} differs in the {case['kind']} case at vector {a}")
    return problems
