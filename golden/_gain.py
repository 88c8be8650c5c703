"""Golden vectors for the diffuse-gain stage (rtl_model.gain; docs/reflectance.md): every wire of every
vector as a $readmemh file, the per-PTM and per-frame registers repeated per vector, a manifest; and
the checker (regenerate and compare byte for byte, then the OpenCL kernel's outputs).

Cases: directed corners (g = 1, the smallest g the register holds, g = 100, the quotient wire's ends,
bytes 0 and 255, invalid texels), random bytes, quotients and valid bits under random registers and
gains, and a PTM's texels with the normals datapath's own quotients."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import ptm
from rtl_model import Rounding
from rtl_model import gain as fixed
from rtl_model import normals as nfixed

from ._check import regenerated_problems, set_values
from ._generate import TOOL, default_ptm, ptm_digest, wire_file, write_set
from ._normals import normals_config_dict, normals_config_from_dict

__all__ = ["generate_gain", "check_gain_golden", "gain_config_dict", "gain_config_from_dict"]

_GROUP = 4096  # vectors that share one set of registers


def gain_config_dict(cfg: fixed.GainConfig) -> dict:
    return {"name": cfg.name, "normals": normals_config_dict(cfg.normals), "gain_frac": cfg.gain_frac,
            "term_frac": cfg.term_frac, "term_round": cfg.term_round.name, "out_bits": cfg.out_bits,
            "out_frac": cfg.out_frac, "out_round": cfg.out_round.name}


def gain_config_from_dict(d: dict) -> fixed.GainConfig:
    return fixed.GainConfig(name=str(d["name"]), normals=normals_config_from_dict(d["normals"]),
                            gain_frac=int(d["gain_frac"]), term_frac=int(d["term_frac"]),
                            term_round=Rounding[d["term_round"]], out_bits=int(d["out_bits"]),
                            out_frac=int(d["out_frac"]), out_round=Rounding[d["out_round"]])


def _groups(cfg: fixed.GainConfig, seed: int, count: int, p: ptm.Ptm) -> list[dict]:
    """Vector groups: {kind, coeffs (k, 6) u8, quot (k, 2), valid (k,), scale (6,), bias (6,), g}."""
    rng = np.random.default_rng(seed)
    f = cfg.normals.quot_frac
    lim = 1 << (f + 1)
    sf = cfg.normals.scale_fmt
    unit_scale = np.full(6, 1.0)
    if sf.real(sf.max_raw) < 1.0:
        unit_scale = np.full(6, sf.real(sf.max_raw))
    ends = np.array([[0] * 6, [255] * 6, [0, 255] * 3, [255, 0] * 3, [128] * 6], np.uint8)
    quots = np.array([[0, 0], [-lim, -lim], [lim - 1, lim - 1], [-lim, lim - 1], [1 << f, 0], [0, -(1 << f)]])
    c = np.repeat(ends, len(quots), axis=0)
    q = np.tile(quots, (len(ends), 1))
    k = c.shape[0]
    g_min = 2.0 ** -(cfg.gain_frac + 1) * 1.5  # rounds to G = 1, the register's smallest
    groups = []
    for g in (1.0, g_min, fixed.MAX_GAIN, 2.0):
        for valid in (True, False):
            groups.append({"kind": "corner", "coeffs": c, "quot": q, "valid": np.full(k, valid), "scale": unit_scale,
                           "bias": np.array([0, 255, 128, 127, 1, 0]), "g": g})
    n_rand = max(1, count)
    for s in range(0, n_rand, _GROUP):
        k = min(_GROUP, n_rand - s)
        hi = sf.real(sf.max_raw)
        groups.append({"kind": "random", "coeffs": rng.integers(0, 256, (k, 6), dtype=np.uint8),
                       "quot": rng.integers(-lim, lim, (k, 2)), "valid": rng.integers(0, 4, k) > 0,
                       "scale": rng.uniform(min(hi, 2.0 ** -sf.frac_bits), hi, 6),
                       "bias": rng.integers(0, 256, 6), "g": float(rng.choice([0.25, 0.5, 1.5, 2.0, 5.0, 37.5]))})
    nr = nfixed.run_normals(cfg.normals, p.coeffs, p.scale, p.bias, quotients=True)
    flat = p.coeffs.reshape(-1, 6)
    idx = rng.choice(flat.shape[0], min(max(1, count // 4), flat.shape[0]), replace=False)
    groups.append({"kind": "ptm", "coeffs": flat[idx], "quot": nr.quot.reshape(-1, 2)[idx],
                   "valid": nr.valid.reshape(-1)[idx], "scale": p.scale, "bias": p.bias, "g": 2.0})
    return groups


def _columns(cfg: fixed.GainConfig, groups) -> tuple[dict, list, int]:
    """{stem: (wire, lane, values)} over all vectors, the case list, the vector count, the saturated words."""
    cols: dict[str, list] = {}
    cases, first, saturated = [], 0, 0
    for gr in groups:
        r = fixed.run_gain(cfg, gr["coeffs"], gr["quot"], gr["valid"], gr["scale"], gr["bias"], gr["g"], trace=True)
        k = gr["coeffs"].shape[0]
        saturated += r.events["out"]
        for name, v in r.stages.items():
            v = np.broadcast_to(np.asarray(v), (k,) + np.asarray(v).shape[1:]).reshape(k, -1)
            for lane in range(v.shape[1]):
                stem = f"{name}_{lane}" if v.shape[1] > 1 else name
                cols.setdefault(stem, [name, lane, []])[2].append(np.asarray(v[:, lane], np.int64))
        cases.append({"kind": gr["kind"], "first": first, "count": k, "g": gr["g"],
                      "scale": [float(x) for x in gr["scale"]], "bias": [int(x) for x in gr["bias"]]})
        first += k
    return {s: (w, lane, np.concatenate(vs)) for s, (w, lane, vs) in cols.items()}, cases, first, saturated


def _build(cfg, seed, count, p, command) -> tuple[dict[str, bytes], dict]:
    src = default_ptm(seed) if p is None else p
    files, cases, n, saturated = _columns(cfg, _groups(cfg, seed, count, src))
    fmts = {w.stage: w.format() for w in fixed.gain_wires(cfg)}
    out, meta = {}, {}
    for stem, (wire, lane, v) in sorted(files.items()):
        out[f"{stem}.hex"], meta[f"{stem}.hex"] = wire_file("diffuse-gain stage", stem, wire, lane, v, fmts[wire], command,
                                                            f"seed {seed}, datapath {cfg.name}, {n} vectors")
    manifest = {"tool": TOOL, "kind": "gain", "command": command, "seed": seed, "count": count, "vectors": n,
                "ptm": {"synthetic": p is None, "sha256": ptm_digest(src)}, "datapath": cfg.name,
                "config": gain_config_dict(cfg), "cases": cases,
                "counts": {k: sum(c["count"] for c in cases if c["kind"] == k) for k in ("corner", "random", "ptm")},
                "saturated_words": int(saturated), "files": meta}
    return out, manifest


def generate_gain(cfg: fixed.GainConfig, out, seed: int = 0, count: int = 1000, p: ptm.Ptm | None = None,
                  command: str = "", force: bool = False) -> dict:
    """Write a set into ``out`` atomically; return its manifest."""
    if p is not None and p.kind != "LRGB":
        raise ptm.PtmError("the diffuse-gain stage takes an LRGB PTM", field="format")
    files, manifest = _build(cfg, seed, count, p, command or f"golden.generate_gain({cfg.name}, seed={seed})")
    write_set(out, files, manifest, force)
    return manifest


def check_gain_golden(directory: str | Path, manifest: dict, use_kernel: bool = True,
                      ptm_file: str | Path | None = None) -> list[str]:
    """Problems in a gain set: files missing, extra or changed; the set regenerated and compared byte
    for byte; then the kernel's output words on the set's inputs, group by group."""
    directory = Path(directory)
    try:
        cfg = gain_config_from_dict(manifest["config"])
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

    coeffs = np.stack([val(f"in_coef_{i}") for i in range(6)], axis=1).astype(np.uint8)
    quot = np.stack([val("in_quot_0"), val("in_quot_1")], axis=1)
    valid = val("in_valid").astype(bool)
    outs = np.stack([val(f"out_{i}") for i in range(6)], axis=1)
    for case in manifest["cases"]:
        a, k = case["first"], case["count"]
        r = kernels.gain_kernel(cfg, coeffs[a:a + k], quot[a:a + k], valid[a:a + k], case["scale"], case["bias"],
                                case["g"])
        for i in range(6):
            if not np.array_equal(r.out[:, i], outs[a:a + k, i]):
                problems.append(f"kernel out_{i} differs in the {case['kind']} case at vector {a}")
    return problems
