"""Golden vectors for the specular unit (rtl_model.specular; docs/reflectance.md): every wire of every vector
as a $readmemh file, the frame registers repeated per vector, each frame's power table (a table config),
a manifest; and the checker (regenerate and compare byte for byte, then the OpenCL kernel's outputs).

Cases, each a frame (light, kd, ks, n): directed corners (N straight up, N along H, the quotient and z
wires' ends, colour bytes 0 and 255, kd and ks at 0, 1 and 100, invalid texels), random normals and colours
under random frames, and a PTM's normals from the normals datapath with its vlsi image as the colour."""

from __future__ import annotations

import hashlib
import math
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
    groups += _threshold_groups(cfg, rng)
    nr = nfixed.run_normals(cfg.normals, p.coeffs, p.scale, p.bias, carry=True)
    diffuse = rtl_model.evaluate(p, light, rtl_model.preset("vlsi"))
    idx = rng.choice(p.width * p.height, min(max(1, count // 4), p.width * p.height), replace=False)
    groups.append({"kind": "ptm", "quot": nr.carry["quot"].reshape(-1, 2)[idx], "z": nr.carry["z"].reshape(-1)[idx],
                   "valid": nr.valid.reshape(-1)[idx], "diffuse": diffuse.reshape(-1, 3)[idx].astype(np.int64),
                   "light": light, "kd": 1.0, "ks": 0.5, "n": 20.0})
    return groups


#: The lights the directed threshold vectors may be made under (the first whose h has no common factor, so
#: that N.H reaches every residue; a coarse FH can round (0.3, 0.2)'s h to (2, 2, 16)); n as in the PTM case.
_THRESHOLD_LIGHTS, _THRESHOLD_N = ((0.3, 0.2), (0.37, 0.11), (0.13, 0.41), (0.55, 0.3)), 20.0
#: Vectors per threshold bin.
_PER_BIN = 4


def _egcd(a: int, b: int) -> tuple[int, int, int]:
    """(g, x, y) with a x + b y = g = gcd(a, b) >= 0."""
    if b == 0:
        return (abs(a), 1 if a >= 0 else -1, 0)
    g, x, y = _egcd(b, a % b)
    return g, y, x - (a // b) * y


def _normals_with_dot(cfg: fixed.SpecularConfig, half, targets, rng) -> np.ndarray:
    """(u0, v0, z) rows, in the wires' ranges, whose N.H (u0 h_x + v0 h_y + z h_z, exact) is exactly each
    target, up to ``_PER_BIN`` per target (none where the frame's h cannot make it: a target that gcd(h)
    does not divide). For a z drawn near target / h_z the rest R = u0 h_x + v0 h_y is solved exactly: with
    a h_x + b h_y = g = gcd(h_x, h_y), every solution is (a, b) R / g + k (h_y, -h_x) / g, and k is chosen to
    put u0 near a drawn value whose v0 then falls in range."""
    lim = 1 << (cfg.normals.quot_frac + 1)
    hx, hy, hz = (int(v) for v in half)
    g, a, b = _egcd(hx, hy)
    rows = []
    for t in targets:
        got = 0
        for _ in range(64):
            if got == _PER_BIN:
                break
            z = int(np.clip(round(t / hz) + int(rng.integers(-16, 17)), 0, lim - 1)) if hz else int(rng.integers(0, lim))
            rest = t - z * hz
            if g == 0 or rest % g:
                if g == 0 and rest == 0:  # h = (0, 0, h_z): any u0, v0
                    rows.append((int(rng.integers(-lim, lim)), int(rng.integers(-lim, lim)), z))
                    got += 1
                continue
            u, v = a * (rest // g), b * (rest // g)
            su, sv = hy // g, -hx // g  # the step between solutions
            # u0 drawn where v0 can follow: |v0| ~ |u0 h_x / h_y| must stay within range
            span = lim if hx == 0 else max(1, min(lim, lim * abs(hy) // abs(hx))) - 1
            want = int(rng.integers(-span, span + 1))
            k = round((want - u) / su) if su else 0
            u, v = u + k * su, v + k * sv
            if -lim <= u < lim and -lim <= v < lim:
                rows.append((u, v, z))
                got += 1
    return np.array(rows, np.int64).reshape(-1, 3)


def _threshold_groups(cfg: fixed.SpecularConfig, rng) -> list[dict]:
    """Directed vectors on the unit's threshold bins (`SpecularStage.thresholds`, what coverage counts), which
    random normals reach about once in 2^(F + FH - D) draws: N.H exactly at dot_round's tie and one LSB either
    side, at 0 and 1 LSB around it (the clamp), and at 1 and one LSB around it (the saturation); mix at the
    output byte's rounding tie and one LSB either side, a frame each: mix = KD D 2^P + 255 KS pow is made to
    end in 2^(FK + P - 1) + delta by choosing KS so that 255 KS pow = delta modulo 2^P (pow odd) and KD so that
    KD D makes up the rest modulo 2^FK (D odd); and the output byte before its clamp at 254, 255 and 256, a
    frame each. Bins the config cannot reach get none: a residue h's gcd does not divide, or, where P > FK + 6,
    an output tie no drawn pow gives a KS the register holds."""
    f, fh, d, fk, pf = cfg.normals.quot_frac, cfg.half_frac, cfg.dot_frac, cfg.coef_frac, cfg.pow_frac
    shift = f + fh - d
    frames = [(light, fixed.specular_frame(cfg, light, 1.0, 1.0, _THRESHOLD_N)) for light in _THRESHOLD_LIGHTS]
    light, frame = next(((li, fr) for li, fr in frames if math.gcd(*(int(h) for h in fr.half)) == 1), frames[0])
    # N.H values as dot values: D finer than F + FH (shift < 0) shifts dot left, so only multiples reach
    targets = [v << shift if shift >= 0 else v >> -shift for v in (-1, 0, 1, (1 << d) - 1, 1 << d, (1 << d) + 1)
               if shift >= 0 or v % (1 << -shift) == 0]
    if shift > 0:
        targets += [(int(k) << shift) + (1 << (shift - 1)) + delta for k in rng.integers(1, 1 << d, 2)
                    for delta in (-1, 0, 1)]
    n = _normals_with_dot(cfg, frame.half, targets, rng)
    k = len(n)
    groups = [{"kind": "corner", "quot": n[:, :2], "z": n[:, 2], "valid": np.ones(k, bool),
               "diffuse": rng.integers(0, 256, (k, 3)), "light": light, "kd": 1.0, "ks": 1.0,
               "n": _THRESHOLD_N}] if k else []
    # the output byte's tie: a normal whose pow is odd under the frame (N.H drawn from 0.7..1, where pow is
    # large enough to be odd), then KS and KD solved for it
    cand = _normals_with_dot(cfg, frame.half, [int(t) << shift if shift >= 0 else int(t) >> -shift
                                               for t in rng.integers(int(0.7 * (1 << d)), 1 << d, 16)], rng)
    if len(cand) == 0:
        return groups
    probe = fixed.run_specular(cfg, cand[:, :2], cand[:, 2], np.ones(len(cand), bool), np.zeros((len(cand), 3), np.int64),
                               light, 1.0, 1.0, _THRESHOLD_N, trace=True)
    pw = np.asarray(probe.stages["pow"], np.int64).reshape(-1)
    mod_p, mod_k = 1 << pf, 1 << fk
    for delta in (-1, 0, 1):
        # the first odd pow whose KS the register holds (0..100, u(7 + FK).FK: short of 2^P when P > FK + 6)
        found = next(((j, ks) for j in np.nonzero(pw % 2 == 1)[0]
                      for ks in [(delta * pow(255 * int(pw[j]), -1, mod_p)) % mod_p] if ks <= 100 * mod_k), None)
        if found is None:
            continue
        j, ks_reg = int(found[0]), int(found[1])
        pow_ = int(pw[j])
        rest = ((1 << (fk + pf - 1)) + delta - 255 * ks_reg * pow_)
        assert rest % mod_p == 0
        want = (rest >> pf) % mod_k  # KD D modulo 2^FK
        dif = rng.integers(0, 128, 3) * 2 + 1  # odd bytes: invertible modulo 2^FK
        kd_reg = (want * pow(int(dif[0]), -1, mod_k)) % mod_k
        groups.append({"kind": "corner", "quot": cand[j:j + 1, :2], "z": cand[j:j + 1, 2], "valid": np.ones(1, bool),
                       "diffuse": dif[None, :].astype(np.int64), "light": light, "kd": kd_reg / mod_k,
                       "ks": ks_reg / mod_k, "n": _THRESHOLD_N})
    # the output byte's saturation: ks = 0, so mix is KD D 2^P and the byte before its clamp RND(KD D / 2^FK),
    # made 254, 255 and 256 by the largest D that has a KD for it
    for t in (254, 255, 256):
        found = next(((kd, dd) for dd in range(255, 0, -1) for kd in range((t << fk) // dd - 1, (t << fk) // dd + 2)
                      if 0 <= kd <= 100 * mod_k and (kd * dd + (mod_k >> 1)) >> fk == t), None)
        if found is not None:
            groups.append({"kind": "corner", "quot": cand[:1, :2], "z": cand[:1, 2], "valid": np.ones(1, bool),
                           "diffuse": np.full((1, 3), found[1], np.int64), "light": light,
                           "kd": found[0] / mod_k, "ks": 0.0, "n": _THRESHOLD_N})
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
