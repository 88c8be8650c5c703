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
from rtl_model import Format, StageResult
from rtl_model import normals as nfixed
from rtl_model import specular as fixed

from ._hexfile import encode_hex
from ._stage_set import CASE_FIELDS, PTM_FIELDS, StageSet, register, run_kernel

__all__ = ["SPECULAR_SET"]

_GROUP = 4096
#: Each vector's case number in a table config's set (table_case.hex): up to 2^16 cases of 4096 vectors.
TABLE_CASE = Format.u(16)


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
    frames = [(1.0, 1.0, 20.0), (0.0, 1.0, 1.0), (1.0, 0.0, 64.0), (100.0, 100.0, 5.0), (0.5, 2.0, 64.0 if integer else 7.5)]
    if integer:  # the exponent register's top bits: n = 1023 sets bits 0..9, 1024 bit 10 alone
        frames += [(0.5, 1.0, 1023.0), (0.5, 1.0, 1024.0)]
    for kd, ks, n in frames:
        for valid in (True, False):
            groups.append({"kind": "corner", "quot": q, "z": zz, "valid": np.full(k, valid), "diffuse": dif,
                           "light": light, "kd": kd, "ks": ks, "n": n})
    # random frames, each with its own light, kd, ks and n (at least eight frames where count allows: every
    # bit of a squaring config's exponent register is then likely set in some frame)
    size = max(16, min(_GROUP, max(1, count) // 8))
    for s in range(0, max(1, count), size):
        k = min(size, max(1, count) - s)
        th, ph = rng.uniform(0, 2 * np.pi, k), rng.uniform(0, np.pi / 2, k)
        qq = np.rint(np.stack([np.sin(ph) * np.cos(th), np.sin(ph) * np.sin(th)], axis=1) * one).astype(np.int64)
        r, t = float(np.sqrt(rng.uniform(0, 1.3))), float(rng.uniform(0, 2 * np.pi))
        # squaring: n log-uniform over the register's 1..1024, so that its high bits are drawn too
        n = float(min(1024, max(1, round(2.0 ** rng.uniform(0, 10))))) if integer else float(rng.uniform(0.5, 128))
        groups.append({"kind": "random", "quot": np.clip(qq, -lim, lim - 1), "z": np.rint(np.cos(ph) * one).astype(np.int64),
                       "valid": rng.integers(0, 8, k) > 0, "diffuse": rng.integers(0, 256, (k, 3)),
                       "light": (r * np.cos(t), r * np.sin(t)), "kd": float(rng.uniform(0, 2)),
                       "ks": float(rng.uniform(0, 2)), "n": n})
    nr = nfixed.run_normals(cfg.normals, p.coeffs, p.scale, p.bias, carry=True)
    diffuse = rtl_model.evaluate(p, light, rtl_model.preset("vlsi"))
    idx = rng.choice(p.width * p.height, min(max(1, count // 4), p.width * p.height), replace=False)
    groups.append({"kind": "ptm", "quot": nr.carry["quot"].reshape(-1, 2)[idx], "z": nr.carry["z"].reshape(-1)[idx],
                   "valid": nr.valid.reshape(-1)[idx], "diffuse": diffuse.reshape(-1, 3)[idx].astype(np.int64),
                   "light": light, "kd": 1.0, "ks": 0.5, "n": 20.0})
    return groups


class SpecularSet(StageSet):
    stage, kinds = fixed.SPECULAR, ("corner", "random", "ptm")
    fields = {**PTM_FIELDS, **CASE_FIELDS, "events": (dict, None, "")}

    def run(self, cfg, gr) -> tuple[StageResult, dict]:
        r = fixed.run_specular(cfg, gr["quot"], gr["z"], gr["valid"], gr["diffuse"], gr["light"], gr["kd"], gr["ks"],
                               gr["n"], trace=True)
        fr = r.registers["frame"]
        regs = {"half": ("half", np.array(fr.half)[None, :]), "kd": ("kd", fr.kd), "ks": ("ks", fr.ks)}
        if fr.table is None:  # squaring: the exponent is a frame register (a table config's is in its ROM)
            regs["n"] = ("n", int(fr.n))
        else:  # which case's table (pow_table_NNN.hex) fills the ROM for this vector: a bench reloads it there
            regs["table_case"] = ("table_case", gr["case"])
        return r, regs

    def groups(self, cfg, seed, count, p) -> list[dict]:
        return [dict(g, case=j) for j, g in enumerate(_groups(cfg, seed, count, p))]

    def file_format(self, cfg, wire: str):
        return TABLE_CASE if wire == "table_case" else super().file_format(cfg, wire)

    def case(self, j, gr, result) -> dict:
        case = {"light": [float(x) for x in gr["light"]], "kd": gr["kd"], "ks": gr["ks"], "n": gr["n"]}
        if result.registers["frame"].table is not None:
            case["table"] = _table_name(j)
        return case

    def extra_files(self, cfg, j, gr, result, command) -> dict:
        """The frame's power table, as a testbench loads the ROM (a table config)."""
        table = result.registers["frame"].table
        if table is None:
            return {}
        pw = self.stage.formats(cfg)["pow"]
        data = encode_hex(table, pw.bits, [f"ptmsim golden vectors (specular unit): the power table of case {j}, "
                                           f"2^{cfg.table_bits} + 1 entries u({pw.bits}).{cfg.pow_frac}",
                                           f"command: {command}"])
        return {_table_name(j): (data, {"wire": "pow_table", "lane": 0, "bits": pw.bits, "signed": False,
                                        "format": str(pw), "sha256": hashlib.sha256(data).hexdigest()})}

    def tally(self, results) -> dict:
        return {"events": {key: int(sum(r.events[key] for r in results)) for key in ("ndoth", "out")}}

    def kernel_problems(self, cfg, directory: Path, manifest: dict, p) -> list[str]:
        """The kernel's output bytes on the set's inputs, case by case."""
        val = self.values(directory, manifest)
        quot = np.stack([val("in_quot_0"), val("in_quot_1")], axis=1)
        z, valid = val("in_z"), val("in_valid").astype(bool)
        diffuse = np.stack([val(f"in_diffuse_{c}") for c in range(3)], axis=1)
        outs = np.stack([val(f"out_{c}") for c in range(3)], axis=1)
        problems = []
        for case in manifest["cases"]:
            a, k = case["first"], case["count"]
            r = run_kernel("specular", cfg, quot[a:a + k], z[a:a + k], valid[a:a + k], diffuse[a:a + k],
                           tuple(case["light"]), case["kd"], case["ks"], case["n"])
            for c in range(3):
                if not np.array_equal(r.out[:, c], outs[a:a + k, c]):
                    problems.append(f"kernel out_{c} differs in the {case['kind']} case at vector {a}")
        return problems


def _table_name(j: int) -> str:
    return f"pow_table_{j:03d}.hex"


SPECULAR_SET = register(SpecularSet())
