"""A synthetic RTI capture: the embedded default that needs no download.

A procedural clay tablet with cuneiform-like wedge impressions, albedo
variation, cast shadows and a little specular, photographed under a dome of
lights in rings down to grazing, as real domes are built. Everything is
seeded; the same seed gives the same bytes.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from ._atomic import atomic_directory, write_png
from ._errors import PtmError
from ._fit import Capture
from ._lp import LightSet, write_lp

__all__ = ["SYNTH_EXPOSURE", "Surface", "dome_lights", "synth_surface", "shadow_mask", "specular_term", "render_capture", "synth_capture", "write_capture"]

#: Grey levels per unit radiance: 255 * EXPOSURE puts lit clay at about 150..200.
SYNTH_EXPOSURE = 0.82
#: Elevations (degrees above the horizon) of the dome's rings, zenith first.
_RING_ELEVATIONS = (90.0, 68.0, 50.0, 34.0, 20.0, 9.0)


@dataclasses.dataclass(frozen=True, eq=False)
class Surface:
    """Ground truth of a synthetic object (top-down arrays).

    ``height`` (H, W) in pixel units; ``normals`` (H, W, 3) unit vectors with
    x toward the right of the image and y toward its top (so lu, lv light
    from those directions); ``albedo`` (H, W, 3) in 0..1; ``gloss`` (H, W)
    specular weight.
    """

    height: np.ndarray
    normals: np.ndarray
    albedo: np.ndarray
    gloss: np.ndarray


def dome_lights(n: int = 50, seed: int = 0) -> LightSet:
    """``n`` unit light directions: a zenith light and rings down to 9 degrees.

    Ring sizes follow the cosine of the elevation (a dome's even spread), and
    each ring is rotated by a seeded offset so azimuths do not line up.
    """
    if n < 6:
        raise PtmError(f"{n} lights cannot determine a PTM; use at least 6", field="lights")
    rng = np.random.default_rng(seed)
    rings = np.radians(_RING_ELEVATIONS[1:])
    weights = np.cos(rings)
    counts = np.floor(weights / weights.sum() * (n - 1)).astype(int)
    for i in np.argsort(-weights)[: (n - 1) - counts.sum()]:
        counts[i] += 1
    dirs = [(0.0, 0.0, 1.0)]
    for elev, k in zip(rings, counts):
        offset = rng.uniform(0, 2 * np.pi)
        for j in range(k):
            az = offset + 2 * np.pi * j / k
            dirs.append((np.cos(elev) * np.cos(az), np.cos(elev) * np.sin(az), np.sin(elev)))
    return LightSet(np.array(dirs), None)


def _smooth_noise(rng, h, w, cells) -> np.ndarray:
    """Band-limited noise in about -1..1: bicubic-ish upsampling of a coarse grid."""
    gh, gw = cells + 3, int(np.ceil(cells * w / h)) + 3
    grid = rng.uniform(-1, 1, (gh, gw))
    ys = np.linspace(1, gh - 2, h)
    xs = np.linspace(1, gw - 2, w)
    y0, x0 = np.floor(ys).astype(int), np.floor(xs).astype(int)
    fy, fx = ys - y0, xs - x0
    # Smoothstep weights give a C1 surface, enough for smooth normals.
    sy, sx = fy * fy * (3 - 2 * fy), fx * fx * (3 - 2 * fx)
    g00 = grid[np.ix_(y0, x0)]
    g01 = grid[np.ix_(y0, np.minimum(x0 + 1, gw - 1))]
    g10 = grid[np.ix_(np.minimum(y0 + 1, gh - 1), x0)]
    g11 = grid[np.ix_(np.minimum(y0 + 1, gh - 1), np.minimum(x0 + 1, gw - 1))]
    top = g00 + (g01 - g00) * sx[None, :]
    bot = g10 + (g11 - g10) * sx[None, :]
    return top + (bot - top) * sy[:, None]


def synth_surface(width: int = 256, height: int = 192, seed: int = 0) -> Surface:
    """A clay tablet: gentle curvature, rows of wedge impressions, mottled colour."""
    if not (8 <= width <= 8192 and 8 <= height <= 8192):
        raise PtmError(f"size {width}x{height} is outside 8..8192", field="size")
    rng = np.random.default_rng(seed)
    h, w = height, width
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    scale = min(w, h) / 192.0
    # Tablet body: a low dome plus undulation (pixel units of height).
    cx, cy = (w - 1) / 2, (h - 1) / 2
    body = -6.0 * scale * (((xx - cx) / w) ** 2 + ((yy - cy) / h) ** 2) * 4
    body += 1.5 * scale * _smooth_noise(rng, h, w, 4)
    # Wedges: triangular depressions, deepest at the head, in rows like script.
    depth_map = np.zeros((h, w))
    row_step = 22 * scale
    for row_y in np.arange(14 * scale, h - 8 * scale, row_step):
        x = 10 * scale + rng.uniform(0, 8 * scale)
        while x < w - 12 * scale:
            length = rng.uniform(9, 15) * scale
            half_width = rng.uniform(2.8, 4.2) * scale
            angle = rng.choice([0.0, 0.0, np.pi / 2, np.pi / 4, -np.pi / 4, np.pi]) + rng.normal(0, 0.08)
            depth = rng.uniform(3.0, 5.0) * scale
            py = row_y + rng.uniform(-3, 3) * scale
            d = np.array([np.cos(angle), np.sin(angle)])
            s = (xx - x) * d[0] + (yy - py) * d[1]
            t = -(xx - x) * d[1] + (yy - py) * d[0]
            frac = np.clip(1 - s / length, 0, 1) * (s >= 0)
            profile = np.clip(1 - np.abs(t) / (half_width * frac + 1e-9), 0, 1) * frac
            depth_map = np.maximum(depth_map, depth * profile)
            x += rng.uniform(9, 16) * scale
    hmap = body - depth_map
    # Normals: x right, y up (row index grows downward, hence the sign).
    dhdx = np.gradient(hmap, axis=1)
    dhdy_up = -np.gradient(hmap, axis=0)
    n = np.stack([-dhdx, -dhdy_up, np.ones_like(hmap)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    # Albedo: fired clay, mottled, with darker and redder patches.
    base = np.array([0.78, 0.64, 0.50])
    mottle = 0.12 * _smooth_noise(rng, h, w, 6) + 0.05 * _smooth_noise(rng, h, w, 24)
    red = np.clip(_smooth_noise(rng, h, w, 3), 0, 1)
    albedo = base * (1 + mottle[..., None]) + red[..., None] * np.array([0.10, -0.08, -0.12])
    albedo *= 1 - 0.35 * np.clip(depth_map / (5 * scale), 0, 1)[..., None]  # dirt in the wedges
    albedo = np.clip(albedo, 0.05, 0.95)
    gloss = np.clip(0.5 + 0.5 * _smooth_noise(rng, h, w, 5), 0, 1)
    return Surface(hmap, n, albedo, gloss)


def shadow_mask(hmap: np.ndarray, light: np.ndarray) -> np.ndarray:
    """1 where the texel sees the light, 0 where the height field blocks it."""
    h, w = hmap.shape
    lx, ly, lz = light
    horiz = float(np.hypot(lx, ly))
    if horiz < 1e-6:
        return np.ones_like(hmap)
    dx, dy = lx / horiz, -ly / horiz  # toward the light, in (column, row) steps
    rise = lz / horiz
    lit = np.ones((h, w), dtype=bool)
    rows, cols = np.mgrid[0:h, 0:w]
    relief = float(hmap.max() - hmap.min())
    steps = int(min(max(h, w), np.ceil(relief / max(rise, 1e-3)))) + 1
    for k in range(1, steps + 1):
        r = np.clip(np.rint(rows + k * dy).astype(int), 0, h - 1)
        c = np.clip(np.rint(cols + k * dx).astype(int), 0, w - 1)
        lit &= hmap[r, c] <= hmap + k * rise
    return lit.astype(np.float64)


def specular_term(surface: Surface, light: np.ndarray) -> np.ndarray:
    """Blinn-Phong highlight (exponent 40, view straight down) in 0..1 radiance, before shadowing."""
    light = np.asarray(light, dtype=np.float64)
    half = (light + np.array([0.0, 0.0, 1.0]))
    half /= np.linalg.norm(half)
    ndotl = surface.normals @ light
    return 0.25 * surface.gloss * np.clip(surface.normals @ half, 0, None) ** 40 * (ndotl > 0)


def render_capture(surface: Surface, lights: LightSet, seed: int = 0, noise: float = 0.8) -> np.ndarray:
    """Photograph ``surface`` under each light: uint8 (N, H, W, 3).

    Lambert diffuse with cast shadows, Blinn-Phong specular (exponent 40) on
    the glossy parts, a little ambient light, and Gaussian sensor noise of
    ``noise`` grey levels; the exposure puts lit clay at about 150..200.
    """
    rng = np.random.default_rng(seed + 7919)
    n = surface.normals
    out = np.empty((len(lights),) + surface.height.shape + (3,), dtype=np.uint8)
    for i, l in enumerate(lights.directions):
        ndotl = np.clip(n @ l, 0, None)
        shadow = shadow_mask(surface.height, l)
        spec = specular_term(surface, l)
        radiance = surface.albedo * (0.06 + 0.94 * ndotl * shadow)[..., None] + (spec * shadow)[..., None]
        img = 255.0 * SYNTH_EXPOSURE * radiance + rng.normal(0, noise, radiance.shape)
        out[i] = np.clip(np.floor(img + 0.5), 0, 255).astype(np.uint8)
    return out


def synth_capture(width: int = 256, height: int = 192, n_lights: int = 50, seed: int = 0) -> tuple[Capture, Surface]:
    """The embedded default capture and its ground truth."""
    surface = synth_surface(width, height, seed)
    lights = dome_lights(n_lights, seed)
    return Capture(render_capture(surface, lights, seed), lights), surface


def write_capture(capture: Capture, directory: str | Path, stem: str = "synth", force: bool = False) -> Path:
    """Write PNG images and ``capture.lp`` into ``directory`` (atomically); return the `.lp` path.

    An existing ``directory`` is replaced only if it is empty or a previous ``synth`` output, or
    with ``force`` (see `atomic_directory`)."""
    directory = Path(directory)
    names = tuple(f"images/{stem}_{i:03d}.png" for i in range(len(capture.lights)))
    with atomic_directory(directory, "synth", force) as tmp:
        (tmp / "images").mkdir()
        for name, img in zip(names, capture.images):
            write_png(img, tmp / name)
        write_lp(LightSet(capture.lights.directions, names), tmp / "capture.lp")
    return directory / "capture.lp"
