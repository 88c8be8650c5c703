"""Golden vectors for the normals datapath (rtl_model.normals; docs/reflectance.md): every wire of
every vector as a $readmemh file, the per-PTM registers repeated per vector, a manifest; and the
checker (regenerate and compare byte for byte, then the OpenCL kernel's outputs).

Cases: directed corners (flat, all 0 and all 255 bytes, a saddle, a minimum, a parabolic
cylinder, a saturating quotient, the disk's rim, each rounding tie of the division, a quotient
exactly +-2^e at every bit e), concave
texels with their maximum all over the disk (a dome), random bytes, and a PTM's texels. For an RGB
config (channels 3) every texel has three channels' bytes: the corners' equal (so their ties stay
ties), the other kinds' apart by a few units (docs/reflectance.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import ptm
from rtl_model import Format, StageResult
from rtl_model import normals as fixed

from ._stage_set import CASE_FIELDS, PTM_FIELDS, StageSet, register, run_kernel

__all__ = ["NORMALS_SET"]

#: Groups of texels share one PTM's registers (scale and bias).
_GROUP = 4096


def _poly_group(a: np.ndarray) -> ptm.Ptm:
    """Texels (k, 6) of float polynomials quantised as one PTM (its own scale and bias)."""
    k = a.shape[0]
    return ptm.quantise(ptm.FloatPtm(a.reshape(1, k, 6), np.zeros((1, k, 3))))


def _tie_group(cfg: fixed.NormalsConfig) -> ptm.Ptm | None:
    """Texels whose quotients are exact ties of the division (the rounding decides), in bytes and
    registers chosen for them: a0 = a1 = -A with A = 2^F (centred -2^(F - j) times S = 2^j), a2 = 0 and
    a3, a4 = odd B (centred B times S = 1): lu = B / 2A, so lu 2^F = B / 2, half an odd integer. None
    where the scale register cannot hold 2^j (j = max(0, F - 7) keeps the centred byte in reach)."""
    f, sf = cfg.quot_frac, cfg.scale_fmt
    j = max(0, f - 7)
    if (1 << j) > sf.max_raw:
        return None
    centred = -(1 << (f - j))
    rows = []
    for b3, b4 in ((1, 0), (3, 0), (-1, 0), (-3, 0), (0, 1), (0, -1), (5, -7), (-5, 7), (127, 0), (-127, 0)):
        rows.append([128 + centred, 128 + centred, 128, 128 + b3, 128 + b4, 128])
    raw = np.array(rows, np.uint8).reshape(1, -1, 6)
    scale = np.array([(1 << j), (1 << j), 1, 1, 1, 1], np.float64) * 2.0 ** -sf.frac_bits
    return ptm.Ptm(raw, np.zeros((1, raw.shape[1], 3), np.uint8), scale, np.full(6, 128))


def _bit_groups(cfg: fixed.NormalsConfig) -> list[ptm.Ptm]:
    """Texels whose quotient is exactly +-2^e for every e = 0..F + 1, on each lane: a divider that sets
    quotient bit e must meet its partial remainder equal to D 2^e there (a digit recurrence's boundary,
    which random texels almost never reach). With a2 = 0, a0 = -2^(m+j) (centred -2^m times S = 2^j
    raw), a1 = -2^j (centred -1, the same S) and a3 = c 2^i (centred c = +-1 times S = 2^i raw):
    det = 2^(m + 2j + 2), nu = -2 a1 a3 = c 2^(i + j + 1), so lu 2^F = c 2^(F - 1 - m - j + i) exactly
    (v the same way with a0, a1 and a3, a4 swapped); m = 0..7 spans eight bits per group, and groups of
    other (i, j) span the rest (at F + 1 the positive one saturates). Groups whose scale the register
    cannot hold are left out."""
    f, sf = cfg.quot_frac, cfg.scale_fmt
    out, covered, top = [], set(), f + 1
    while top >= 0:
        i, j = (top - (f - 1), 0) if top >= f - 1 else (0, f - 1 - top)
        if max(1 << i, 1 << j) > sf.max_raw:
            break
        rows = []
        for m in range(8):
            e = top - m
            if e < 0:
                break
            covered.add(e)
            for c in (1, -1):  # lane u (a0 large, a1 = -1), then lane v (a1 large, a0 = -1)
                rows.append([128 - (1 << m), 127, 128, 128 + c, 128, 128])
                rows.append([127, 128 - (1 << m), 128, 128, 128 + c, 128])
        raw = np.array(rows, np.uint8).reshape(1, -1, 6)
        scale = np.array([1 << j, 1 << j, 1, 1 << i, 1 << i, 1], np.float64) * 2.0 ** -sf.frac_bits
        out.append(ptm.Ptm(raw, np.zeros((1, raw.shape[1], 3), np.uint8), scale, np.full(6, 128)))
        top -= 8
    return out


def _rgb_group(g: ptm.Ptm, rng: np.random.Generator, spread: int) -> ptm.Ptm:
    """An LRGB group as an RGB PTM with its registers: red the group's bytes, green and blue moved by up to
    ``spread`` either way (clipped), so the channels' sum stays near three times the polynomial."""
    c = g.coeffs.reshape(-1, 6).astype(np.int64)
    moves = rng.integers(-spread, spread + 1, (2,) + c.shape) if spread else np.zeros((2,) + c.shape, np.int64)
    rgb = np.stack([c, np.clip(c + moves[0], 0, 255), np.clip(c - moves[1], 0, 255)], axis=1)
    return ptm.Ptm(rgb.astype(np.uint8).reshape(1, -1, 3, 6), None, g.scale, g.bias)


def _groups(cfg: fixed.NormalsConfig, seed: int, count: int, p: ptm.Ptm) -> list[tuple[str, ptm.Ptm]]:
    groups = _lrgb_groups(cfg, seed, count, p if p.kind == "LRGB" else None)
    if cfg.channels == 1:
        return groups
    rng = np.random.default_rng(seed + 1)
    out = [(kind, _rgb_group(g, rng, 0 if kind == "corner" else 3)) for kind, g in groups if kind != "ptm"]
    # an RGB PTM's own texels
    flat = p.coeffs.reshape(-1, 3, 6)
    idx = rng.choice(flat.shape[0], min(count, flat.shape[0]), replace=False)
    return out + [("ptm", p.replace(coeffs=flat[idx].reshape(1, -1, 3, 6), rgb=None))]


def _lrgb_groups(cfg: fixed.NormalsConfig, seed: int, count: int, p: ptm.Ptm | None) -> list[tuple[str, ptm.Ptm]]:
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
    ties = _tie_group(cfg)
    if ties is not None:
        groups.append(("corner", ties))
    groups += [("corner", g) for g in _bit_groups(cfg)]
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
    if p is not None:
        flat = p.coeffs.reshape(-1, 6)
        idx = rng.choice(flat.shape[0], min(count, flat.shape[0]), replace=False)
        groups.append(("ptm", p.replace(coeffs=flat[idx].reshape(1, -1, 6),
                                        rgb=np.zeros((1, idx.size, 3), np.uint8))))
    return groups


class NormalsSet(StageSet):
    stage, kinds = fixed.NORMALS, ("corner", "concave", "random", "ptm")
    fields = {**PTM_FIELDS, **CASE_FIELDS, "valid": (int, lambda v: v >= 0, "a non-negative integer")}

    def ptm_kind(self, cfg) -> str:
        return "LRGB" if cfg.channels == 1 else "RGB"

    def groups(self, cfg, seed, count, p) -> list[dict]:
        fixed.check_input(cfg, p.coeffs, p.kind)  # a --ptm of the other kind: refused by name
        return [{"kind": kind, "ptm": g} for kind, g in _groups(cfg, seed, count, p)]

    def run(self, cfg, group) -> tuple[StageResult, dict]:
        g = group["ptm"]
        k = g.width * g.height
        regs = {}
        if cfg.channels == 1:
            r = fixed.run_normals(cfg, g.coeffs.reshape(k, 6), g.scale, g.bias, trace=True)
            regs["in_coef"] = ("in", g.coeffs.reshape(k, 6)[:, :5])
        else:
            c = g.coeffs.reshape(k, 3, 6)
            r = fixed.run_normals(cfg, c, g.scale, g.bias, trace=True)
            for ch, name in enumerate("rgb"):
                regs[f"in_coef_{name}"] = ("in", c[:, ch, :5])
            regs["reg_bias3"] = ("bias3", 3 * np.array(r.registers["bias"])[None, :])
        return r, {**regs, "reg_scale": ("scale", np.array(r.registers["scale"])[None, :]),
                   "reg_bias": ("bias", np.array(r.registers["bias"])[None, :])}

    def file_format(self, cfg, wire: str) -> Format:
        return Format.u(8) if wire == "in" else super().file_format(cfg, wire)

    def tally(self, results) -> dict:
        return {"valid": int(sum(int(r.valid.sum()) for r in results))}

    def summary(self, manifest: dict) -> str:
        return super().summary(manifest)[:-1] + f"; {manifest['valid']} valid)"

    def kernel_problems(self, cfg, directory: Path, manifest: dict, p) -> list[str]:
        """The kernel's outputs on the set's inputs and registers, case by case."""
        val = self.values(directory, manifest)
        pad = [np.zeros(manifest["vectors"], np.int64)]
        if cfg.channels == 1:
            coeffs = np.stack([val(f"in_coef_{i}") for i in range(5)] + pad, axis=1)
        else:
            coeffs = np.stack([np.stack([val(f"in_coef_{ch}_{i}") for i in range(5)] + pad, axis=1) for ch in "rgb"],
                              axis=1)
        scale = np.stack([val(f"reg_scale_{i}") for i in range(5)], axis=1)
        bias = np.stack([val(f"reg_bias_{i}") for i in range(5)], axis=1)
        sf = cfg.scale_fmt
        problems = []
        for case in manifest["cases"]:
            a, k = case["first"], case["count"]
            s_real = [float(x) * 2.0 ** -sf.frac_bits for x in scale[a]]  # exact: the register's own value
            r = run_kernel("normals", cfg, coeffs[a:a + k].astype(np.uint8), s_real, list(bias[a]))
            for lane in range(3):
                if not np.array_equal(r.out[:, lane], val(f"out_{lane}")[a:a + k]):
                    problems.append(f"kernel out_{lane} differs in the {case['kind']} case at vector {a}")
            if not np.array_equal(r.valid.astype(np.int64), val("valid")[a:a + k]):
                problems.append(f"kernel valid differs in the {case['kind']} case at vector {a}")
        return problems


NORMALS_SET = register(NormalsSet())
