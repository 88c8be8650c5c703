"""The vectors of a golden set, in the issue's order: directed corners (with values one
LSB either side of each rounding tie and saturation threshold), seeded random texels
and lights, texels of a real or synthetic PTM."""

from __future__ import annotations

import dataclasses

import numpy as np

import ptm
import rtl_model
from rtl_model import ConfigError, DatapathConfig

__all__ = ["Group", "corner_groups", "random_groups", "ptm_groups", "threshold_groups"]


@dataclasses.dataclass
class Group:
    """Texels sharing one scale, bias and (for frame-light datapaths) one light."""

    kind: str
    scale: np.ndarray  # float64 (6,)
    bias: np.ndarray  # int64 (6,)
    coeffs: np.ndarray  # uint8 (k, 6)
    rgb: np.ndarray  # uint8 (k, 3)
    lu: np.ndarray  # float64 (k,): one value repeated for frame-light datapaths
    lv: np.ndarray

    def as_ptm(self) -> ptm.Ptm:
        k = self.coeffs.shape[0]
        return ptm.Ptm(self.coeffs.reshape(1, k, 6), self.rgb.reshape(1, k, 3), self.scale, self.bias)

    def light(self, cfg: DatapathConfig):
        if cfg.texel_light:
            return (self.lu.reshape(1, -1), self.lv.reshape(1, -1))
        return (float(self.lu[0]), float(self.lv[0]))

    def evaluable(self, cfg: DatapathConfig) -> bool:
        """Whether ``cfg`` accepts this group's scale, bias and light (its frame constants or registers)."""
        try:
            rtl_model.prepare(cfg, self.as_ptm(), self.light(cfg))
            return True
        except ConfigError:
            return False


def _light_range(cfg: DatapathConfig) -> float:
    """The largest |l| to use: 2 where the config covers extrapolation, else 1."""
    if cfg.texel_light:
        return 2.0 if cfg.light_fmt.real(cfg.light_fmt.max_raw).item() >= 2 else 1.0
    return 2.0


def _max_scale(cfg: DatapathConfig) -> float:
    if cfg.texel_light:
        return float(cfg.scale_fmt.real(cfg.scale_fmt.max_raw).item())
    return 4.0


def _frame(kind, scale, bias, coeffs, rgb, lu, lv) -> Group:
    k = len(coeffs)
    return Group(kind, np.asarray(scale, float), np.asarray(bias, np.int64), np.asarray(coeffs, np.uint8).reshape(k, 6),
                 np.asarray(rgb, np.uint8).reshape(k, 3), np.full(k, float(lu)), np.full(k, float(lv)))


def corner_groups(cfg: DatapathConfig) -> list[Group]:
    """Coefficients 0 and 255 against biases 0 and 255, extreme scales, lights at 0, +-1 and +-2."""
    r = _light_range(cfg)
    lights = [(0.0, 0.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0), (1.0, 1.0), (-1.0, -1.0)]
    if r >= 2:
        lights += [(2.0, 0.0), (0.0, -2.0), (2.0, 2.0), (-2.0, 2.0)]
    coeff_patterns = [[0] * 6, [255] * 6, [0, 255, 0, 255, 0, 255], [255, 0, 255, 0, 255, 0]]
    rgbs = [[0, 0, 0], [255, 255, 255], [255, 0, 128]]
    coeffs = [c for c in coeff_patterns for _ in rgbs]
    rgb = [x for _ in coeff_patterns for x in rgbs]
    biases = [[0] * 6, [255] * 6, [160, 160, 160, 127, 127, 0]]
    scales = [[2.0**-6] * 6, [1.0] * 6, [_max_scale(cfg) * 0.999] * 6, [2.0] * 6]
    groups = []
    for scale in scales:
        for bias in biases:
            for lu, lv in lights:
                g = _frame("corner", scale, bias, coeffs, rgb, lu, lv)
                if g.evaluable(cfg):
                    groups.append(g)
    return groups


def random_groups(cfg: DatapathConfig, rng: np.random.Generator, count: int, per_group: int = 1 << 16) -> list[Group]:
    """Seeded random texels, scales, biases and lights (a tenth of lights extrapolated)."""
    groups, made = [], 0
    r = _light_range(cfg)
    while made < count:
        k = min(per_group, count - made)
        scale = rng.uniform(0.05, min(4.0, _max_scale(cfg) * 0.999), 6)
        bias = rng.integers(0, 256, 6)
        radius = rng.uniform(0, 1) if rng.random() < 0.9 else rng.uniform(1, r)
        t = rng.uniform(0, 2 * np.pi)
        coeffs = rng.integers(0, 256, (k, 6))
        rgb = rng.integers(0, 256, (k, 3))
        g = _frame("random", scale, bias, coeffs, rgb, radius * np.cos(t), radius * np.sin(t))
        if cfg.texel_light:  # a light per texel
            rad = rng.uniform(0, r, k)
            th = rng.uniform(0, 2 * np.pi, k)
            g.lu, g.lv = rad * np.cos(th), rad * np.sin(th)
        if g.evaluable(cfg):
            groups.append(g)
            made += k
    return groups


def ptm_groups(cfg: DatapathConfig, p: ptm.Ptm, rng: np.random.Generator, count: int, per_group: int = 1 << 16):
    """Texels of ``p`` (LRGB) under seeded random lights in the unit disk."""
    if p.kind != "LRGB":
        raise ptm.PtmError("golden vectors cover LRGB PTMs; this PTM is RGB", field="ptm")
    flat_c = p.coeffs.reshape(-1, 6)
    flat_rgb = p.rgb.reshape(-1, 3)
    groups, made = [], 0
    while made < count:
        k = min(per_group, count - made)
        idx = rng.integers(0, flat_c.shape[0], k)
        radius, t = rng.uniform(0, 1), rng.uniform(0, 2 * np.pi)
        g = _frame("ptm", p.scale, p.bias, flat_c[idx], flat_rgb[idx], radius * np.cos(t), radius * np.sin(t))
        if g.evaluable(cfg):
            groups.append(g)
            made += k
        else:
            raise ConfigError(f"{cfg.name} cannot evaluate this PTM (scale {p.scale.tolist()}, bias {p.bias.tolist()})")
    return groups


def _thresholds(cfg: DatapathConfig, ev: rtl_model.Evaluation) -> dict:
    """For every rounding tie and saturation threshold of ``cfg`` (its architecture names them),
    the values one LSB either side of it (and on it), as `_PointMasks` over the traced stage values."""
    return {name: _PointMasks(values, points) for name, (values, points)
            in rtl_model.architecture(cfg).thresholds(cfg, ev).items()}


class _PointMasks:
    """The texels whose value ``x`` (from a (1, k) or (1, k, 3) stage) equals each point."""

    def __init__(self, x, points):
        self.x = np.asarray(x)
        self.points = [int(p) for p in points]

    def masks(self):
        for p in self.points:
            m = self.x == p
            yield p, m.reshape(m.shape[1], -1).any(axis=-1)  # any colour channel


def _expand(thresholds: dict) -> dict[str, np.ndarray]:
    """One mask per side of each threshold: ``"name: value"``."""
    return {f"{name}: {p}": m for name, pm in thresholds.items() for p, m in pm.masks()}


def threshold_groups(cfg: DatapathConfig, rng: np.random.Generator, frames: list[Group], per_threshold: int = 4,
                     pool: int = 65536) -> tuple[list[Group], dict[str, int]]:
    """Search a seeded pool of texels under the corner ``frames`` for each threshold; keep a few of each.

    Returns the groups and, per threshold, how many vectors were found (0: not reachable
    in the pool, which the manifest records)."""
    found: dict[str, int] = {}
    picked: list[Group] = []
    step = max(1, len(frames) // 12)
    # Corner frames have weights that are multiples of large powers of two; frames with
    # random scales and lights reach the residues next to each rounding step too.
    search = frames[::step] + random_groups(cfg, rng, 6, per_group=1)
    for g0 in search:
        coeffs = rng.integers(0, 256, (pool // len(search), 6)).astype(np.uint8)
        rgb = rng.integers(0, 256, (pool // len(search), 3)).astype(np.uint8)
        g = _frame("threshold", g0.scale, g0.bias, coeffs, rgb, g0.lu[0], g0.lv[0])
        if cfg.texel_light:
            g.lu = rng.uniform(-1, 1, len(coeffs))
            g.lv = rng.uniform(-1, 1, len(coeffs))
        try:
            _, ev = rtl_model.evaluate(g.as_ptm(), g.light(cfg), cfg, trace=True)
        except ConfigError:
            continue
        for name, mask in _expand(_thresholds(cfg, ev)).items():
            found.setdefault(name, 0)
            idx = np.flatnonzero(mask.reshape(-1))[: max(0, per_threshold - found[name])]
            if idx.size:
                found[name] += idx.size
                sub = Group("threshold", g.scale, g.bias, coeffs[idx], rgb[idx], g.lu[idx] if cfg.texel_light
                            else np.full(idx.size, g.lu[0]), g.lv[idx] if cfg.texel_light else np.full(idx.size, g.lv[0]))
                picked.append(sub)
    return picked, found
