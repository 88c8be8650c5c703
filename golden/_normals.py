"""Golden vectors for the normals datapath (rtl_model.normals; docs/reflectance.md): every wire of
every vector as a $readmemh file, the per-PTM registers repeated per vector, a manifest; and the
checker (regenerate and compare byte for byte, then the OpenCL kernel's outputs).

Cases: directed corners (flat, all 0 and all 255 bytes, a saddle, a minimum, a parabolic
cylinder, a saturating quotient, the disk's rim, each rounding tie of the division), concave
texels with their maximum all over the disk (a dome), random bytes, and a PTM's texels."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import ptm
from rtl_model import Format, Rounding
from rtl_model import normals as fixed

from ._check import regenerated_problems, set_values
from ._generate import TOOL, default_ptm, ptm_digest, wire_file, write_set

__all__ = ["generate_normals", "check_normals_golden", "normals_config_dict", "normals_config_from_dict"]

#: Groups of texels share one PTM's registers (scale and bias).
_GROUP = 4096


def normals_config_dict(cfg: fixed.NormalsConfig) -> dict:
    return {"name": cfg.name, "scale_fmt": str(cfg.scale_fmt), "quot_frac": cfg.quot_frac,
            "div_round": cfg.div_round.name, "sqrt": cfg.sqrt, "sqrt_round": cfg.sqrt_round.name,
            "sqrt_table_bits": cfg.sqrt_table_bits}


def normals_config_from_dict(d: dict) -> fixed.NormalsConfig:
    return fixed.NormalsConfig(name=str(d["name"]), scale_fmt=Format.parse(d["scale_fmt"]),
                               quot_frac=int(d["quot_frac"]), div_round=Rounding[d["div_round"]], sqrt=str(d["sqrt"]),
                               sqrt_round=Rounding[d["sqrt_round"]], sqrt_table_bits=int(d["sqrt_table_bits"]))


def _poly_group(a: np.ndarray) -> ptm.Ptm:
    """Texels (k, 6) of float polynomials quantised as one PTM (its own scale and bias)."""
    k = a.shape[0]
    return ptm.quantise(ptm.FloatPtm(a.reshape(1, k, 6), np.zeros((1, k, 3))))


def _groups(cfg: fixed.NormalsConfig, seed: int, count: int, p: ptm.Ptm) -> list[tuple[str, ptm.Ptm]]:
    rng = np.random.default_rng(seed)
    corners = np.array([
        [0, 0, 0, 0, 0, 50], [-60, -60, 0, 30, -20, 100], [40, -40, 0, 10, 10, 0], [30, 30, 0, 0, 0, 0],
        [-50, 0, 0, 20, 0, 0], [-1, -1, 0, 500, 0, 0], [-50, -50, 0, 100, 0, 0], [-50, -50, 0, 0, -100, 0],
        [-50, -50, 0, 70.71, 70.71, 0], [-64, -64, 0, 32, 32, 0], [-64, -64, 0, 1, -1, 0], [-64, -64, 40, 0, 0, 0],
    ], dtype=float)
    groups = [("corner", _poly_group(corners))]
    # bytes at their ends under the PTM's registers: all 0, all 255, and mixtures
    q = groups[0][1]
    ends = np.array([[0] * 6, [255] * 6, [0, 0, 255, 255, 0, 0], [255, 255, 0, 0, 255, 255]], np.uint8)
    groups.append(("corner", q.replace(coeffs=ends.reshape(1, -1, 6), rgb=np.zeros((1, 4, 3), np.uint8))))
    # division ties: numerators an odd multiple of det / 2^(F+1) (the rounding decides)
    f = cfg.quot_frac
    ties = []
    for m in (1, 3, -1, -3, 2 * (1 << f) - 1):
        lu = m / (1 << (f + 1))
        ties.append([-64, -64, 0, 128 * lu, 0, 0])
    groups.append(("corner", _poly_group(np.array(ties))))
    # concave texels whose maximum lies all over the disk and just beyond it
    n_dome = max(1, count // 2)
    for s in range(0, n_dome, _GROUP):
        k = min(_GROUP, n_dome - s)
        r = np.sqrt(rng.uniform(0, 1.2, k))
        th = rng.uniform(0, 2 * np.pi, k)
        u0, v0 = r * np.cos(th), r * np.sin(th)
        c0, c1 = -rng.uniform(20, 120, k), -rng.uniform(20, 120, k)
        c2 = rng.uniform(-1, 1, k) * np.sqrt(4 * c0 * c1) * 0.9
        a3, a4 = -(2 * c0 * u0 + c2 * v0), -(2 * c1 * v0 + c2 * u0)
        groups.append(("concave", _poly_group(np.stack([c0, c1, c2, a3, a4, rng.uniform(0, 255, k)], axis=1))))
    n_rand = max(1, count - n_dome)
    for s in range(0, n_rand, _GROUP):
        k = min(_GROUP, n_rand - s)
        coeffs = rng.integers(0, 256, (1, k, 6), dtype=np.uint8)
        bias = rng.integers(0, 256, 6)
        scale = rng.choice([0.25, 0.5, 1.0, 1.5, 2.0], 6)
        groups.append(("random", ptm.Ptm(coeffs, np.zeros((1, k, 3), np.uint8), scale, bias)))
    flat = p.coeffs.reshape(-1, 6)
    idx = rng.choice(flat.shape[0], min(count, flat.shape[0]), replace=False)
    groups.append(("ptm", p.replace(coeffs=flat[idx].reshape(1, -1, 6), rgb=np.zeros((1, idx.size, 3), np.uint8))))
    return groups


def _stage_files(cfg: fixed.NormalsConfig, groups) -> tuple[dict, list, int]:
    """{stem: (wire, lane, values)} over all vectors, the case list, the vector count."""
    wires = {w.stage: w for w in fixed.normals_wires(cfg)}
    cols: dict[str, list] = {}
    cases, first = [], 0
    for kind, g in groups:
        S, b = fixed.registers(cfg, g.scale, g.bias)
        r = fixed.run_normals(cfg, g.coeffs, g.scale, g.bias, trace=True)
        k = g.width * g.height
        c = g.coeffs.reshape(-1, 6)
        per = {f"in_coef_{i}": ("in", i, c[:, i].astype(np.int64)) for i in range(5)}
        per.update({f"reg_scale_{i}": ("scale", i, np.full(k, S[i], np.int64)) for i in range(5)})
        per.update({f"reg_bias_{i}": ("bias", i, np.full(k, b[i], np.int64)) for i in range(5)})
        for name, v in r.stages.items():
            v = v.reshape(k, -1)
            for lane in range(v.shape[1]):
                per[f"{name}_{lane}" if v.shape[1] > 1 else name] = (name, lane, v[:, lane])
        for stem, (wire, lane, v) in per.items():
            cols.setdefault(stem, [wire, lane, []])[2].append(v)
        cases.append({"kind": kind, "first": first, "count": k})
        first += k
    files = {stem: (wire, lane, np.concatenate(vs)) for stem, (wire, lane, vs) in cols.items()}
    for stem, (wire, lane, v) in files.items():
        fmt = Format.u(8) if wire == "in" else wires[wire].format()
        assert fmt.contains(v), stem  # every value on its wire
    return files, cases, first


def _file_format(cfg, wire: str) -> Format:
    if wire == "in":
        return Format.u(8)
    return {w.stage: w.format() for w in fixed.normals_wires(cfg)}[wire]


def _build(cfg, seed, count, p, command) -> tuple[dict[str, bytes], dict]:
    files, cases, n = _stage_files(cfg, _groups(cfg, seed, count, default_ptm(seed) if p is None else p))
    out, meta = {}, {}
    for stem, (wire, lane, v) in sorted(files.items()):
        out[f"{stem}.hex"], meta[f"{stem}.hex"] = wire_file("normals datapath", stem, wire, lane, v,
                                                            _file_format(cfg, wire), command,
                                                            f"seed {seed}, datapath {cfg.name}, {n} vectors")
    manifest = {"tool": TOOL, "kind": "normals", "command": command, "seed": seed, "count": count, "vectors": n,
                "ptm": {"synthetic": p is None, "sha256": ptm_digest(default_ptm(seed) if p is None else p)},
                "datapath": cfg.name, "config": normals_config_dict(cfg), "cases": cases,
                "counts": {k: sum(c["count"] for c in cases if c["kind"] == k)
                           for k in ("corner", "concave", "random", "ptm")},
                "valid": int(files["valid"][2].sum()), "files": meta}
    return out, manifest


def generate_normals(cfg: fixed.NormalsConfig, out, seed: int = 0, count: int = 1000, p: ptm.Ptm | None = None,
                     command: str = "", force: bool = False) -> dict:
    """Write a set into ``out`` atomically; return its manifest."""
    if p is not None and p.kind != "LRGB":
        raise ptm.PtmError("the normals datapath takes an LRGB PTM", field="format")
    files, manifest = _build(cfg, seed, count, p, command or f"golden.generate_normals({cfg.name}, seed={seed})")
    write_set(out, files, manifest, force)
    return manifest


def check_normals_golden(directory: str | Path, manifest: dict, use_kernel: bool = True,
                         ptm_file: str | Path | None = None) -> list[str]:
    """Problems found in a normals set: files missing, extra or changed; the set regenerated and
    compared byte for byte; then the kernel's outputs on the set's inputs and registers."""
    directory = Path(directory)
    try:
        cfg = normals_config_from_dict(manifest["config"])
        files = manifest["files"]
        seed, count = int(manifest["seed"]), int(manifest["count"])
    except (KeyError, TypeError, ValueError) as e:
        return [f"manifest: {e}"]
    problems = regenerated_problems(directory, manifest, ptm_file,
                                    lambda p: _build(cfg, seed, count, p, manifest["command"]))
    if problems or not use_kernel:
        return problems
    import kernels

    def val(stem):
        return set_values(directory, files, stem)
    coeffs = np.stack([val(f"in_coef_{i}") for i in range(5)] + [np.zeros(manifest["vectors"], np.int64)], axis=1)
    scale = np.stack([val(f"reg_scale_{i}") for i in range(5)], axis=1)
    bias = np.stack([val(f"reg_bias_{i}") for i in range(5)], axis=1)
    sf = cfg.scale_fmt
    for case in manifest["cases"]:
        a, k = case["first"], case["count"]
        s_real = [float(x) * 2.0 ** -sf.frac_bits for x in scale[a]] + [1.0]  # exact: the register's own value
        g = ptm.Ptm(coeffs[a:a + k].astype(np.uint8).reshape(1, k, 6), np.zeros((1, k, 3), np.uint8),
                    np.array(s_real), np.array(list(bias[a]) + [0]))
        r = kernels.run_normals(g, cfg)
        for lane in range(3):
            if not np.array_equal(r.out[0, :, lane], val(f"out_{lane}")[a:a + k]):
                problems.append(f"kernel out_{lane} differs in the {case['kind']} case at vector {a}")
        if not np.array_equal(r.valid[0].astype(np.int64), val("valid")[a:a + k]):
            problems.append(f"kernel valid differs in the {case['kind']} case at vector {a}")
    return problems
