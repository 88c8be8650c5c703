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
from rtl_model import StageResult
from rtl_model import gain as fixed
from rtl_model import normals as nfixed

from ._stage_set import CASE_FIELDS, PTM_FIELDS, StageSet, register, run_kernel

__all__ = ["GAIN_SET"]

_GROUP = 4096  # vectors that share one set of registers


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
    nr = nfixed.run_normals(cfg.normals, p.coeffs, p.scale, p.bias, carry=True)
    flat = p.coeffs.reshape(-1, 6)
    idx = rng.choice(flat.shape[0], min(max(1, count // 4), flat.shape[0]), replace=False)
    groups.append({"kind": "ptm", "coeffs": flat[idx], "quot": nr.carry["quot"].reshape(-1, 2)[idx],
                   "valid": nr.valid.reshape(-1)[idx], "scale": p.scale, "bias": p.bias, "g": 2.0})
    return groups


class GainSet(StageSet):
    stage, kinds, groups = fixed.GAIN, ("corner", "random", "ptm"), staticmethod(_groups)
    fields = {**PTM_FIELDS, **CASE_FIELDS, "saturated_words": (int, lambda v: v >= 0, "a non-negative integer")}

    def run(self, cfg, gr) -> tuple[StageResult, dict]:
        return fixed.run_gain(cfg, gr["coeffs"], gr["quot"], gr["valid"], gr["scale"], gr["bias"], gr["g"],
                              trace=True), {}

    def case(self, j, gr, result) -> dict:
        return {"g": gr["g"], "scale": [float(x) for x in gr["scale"]], "bias": [int(x) for x in gr["bias"]]}

    def tally(self, results) -> dict:
        return {"saturated_words": int(sum(r.events["out"] for r in results))}

    def summary(self, manifest: dict) -> str:
        return super().summary(manifest)[:-1] + f"; {manifest['saturated_words']} saturated words)"

    def kernel_problems(self, cfg, directory: Path, manifest: dict, p) -> list[str]:
        """The kernel's output words on the set's inputs, group by group."""
        val = self.values(directory, manifest)
        coeffs = np.stack([val(f"in_coef_{i}") for i in range(6)], axis=1).astype(np.uint8)
        quot = np.stack([val("in_quot_0"), val("in_quot_1")], axis=1)
        valid = val("in_valid").astype(bool)
        outs = np.stack([val(f"out_{i}") for i in range(6)], axis=1)
        problems = []
        for case in manifest["cases"]:
            a, k = case["first"], case["count"]
            r = run_kernel("gain", cfg, coeffs[a:a + k], quot[a:a + k], valid[a:a + k], case["scale"], case["bias"],
                           case["g"])
            for i in range(6):
                if not np.array_equal(r.out[:, i], outs[a:a + k, i]):
                    problems.append(f"kernel out_{i} differs in the {case['kind']} case at vector {a}")
        return problems


GAIN_SET = register(GainSet())
