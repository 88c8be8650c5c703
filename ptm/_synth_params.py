"""Parametric captures the project makes itself (docs/parametric.md): a focus stack over (focus,
aperture) and a short image sequence over time, deterministic from a seed, each with held-out frames
between the fitted ones to measure how well six terms model them.

Focus stack: three textured layers at depths 1.0 (a background), 0.6 and 0.35 (two shapes), rendered
through a thin lens. Focus u in -1..1 puts the plane of focus at depth 0.3 + 0.35 (u + 1) (0.3..1.0),
aperture v in -1..1 gives a lens diameter of A = 1.5 + 1.25 (v + 1) pixels-at-unit-depth (1.5..4);
a layer at depth d is blurred by a disc of radius ``A |1/d - 1/f| f`` pixels (the circle of confusion
of a thin lens focused at f, in the image of the focal plane), layers composited back to front over
their premultiplied alpha (which is blurred alike: edges spread as real defocus does).

Time sequence: the same background under a light whose highlight (a Gaussian spot of 0.12 of the
image) travels from the left to the right as t goes from -1 to 1, while the whole scene brightens by
20%; one parameter (the fit uses u^2, u, 1).
"""

from __future__ import annotations

import concurrent.futures
import os
from pathlib import Path

import numpy as np

from ._atomic import atomic_directory, write_png
from ._errors import PtmError
from ._params import ParamSet, write_params

__all__ = ["PARAM_KINDS", "synth_params", "write_param_capture", "focus_radius"]

#: `synth_params` kinds: what the two parameters are.
PARAM_KINDS = {"focus": ("focus", "aperture"), "time": ("time", None)}
_DEPTHS = (1.0, 0.6, 0.35)
_PNG_LEVEL = 1


def focus_radius(depth: float, u: float, v: float) -> float:
    """The circle of confusion's radius in pixels of a layer at ``depth`` for focus u, aperture v."""
    f = 0.3 + 0.35 * (u + 1.0)
    aperture = 1.5 + 1.25 * (v + 1.0)
    return aperture * abs(1.0 / depth - 1.0 / f) * f


def _texture(rng: np.random.Generator, h: int, w: int, base) -> np.ndarray:
    """A layer's colour: a smooth random field (sums of a few sinusoids) around ``base``, 0..1, (h, w, 3)."""
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    field = np.zeros((h, w))
    for _ in range(5):
        fx, fy, ph = rng.uniform(0.02, 0.25), rng.uniform(0.02, 0.25), rng.uniform(0, 2 * np.pi)
        field += np.sin(fx * xx + fy * yy + ph)
    field = field / 5.0
    checks = ((xx // max(4, w // 16) + yy // max(4, h // 12)) % 2) * 0.15
    out = np.asarray(base)[None, None, :] * (0.75 + 0.25 * field[..., None] + checks[..., None])
    return np.clip(out, 0.0, 1.0)


def _layers(h: int, w: int, seed: int) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """(colour (h, w, 3), alpha (h, w), depth) back to front."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    back = (_texture(rng, h, w, (0.55, 0.6, 0.7)), np.ones((h, w)), _DEPTHS[0])
    cx, cy, r = w * 0.35, h * 0.45, min(h, w) * 0.28
    disk = ((xx - cx) ** 2 + (yy - cy) ** 2 <= r * r).astype(np.float64)
    mid = (_texture(rng, h, w, (0.85, 0.55, 0.3)), disk, _DEPTHS[1])
    box = ((np.abs(xx - w * 0.68) <= w * 0.14) & (np.abs(yy - h * 0.62) <= h * 0.22)).astype(np.float64)
    near = (_texture(rng, h, w, (0.35, 0.75, 0.4)), box, _DEPTHS[2])
    return [back, mid, near]


def _disc_blur(img: np.ndarray, radius: float) -> np.ndarray:
    """``img`` (h, w, c) convolved with a normalised disc of ``radius`` pixels (edge pixels repeated),
    through numpy's FFT; radius below 0.5 leaves it as is."""
    if radius < 0.5:
        return img.copy()
    pad = int(np.ceil(radius)) + 1
    padded = np.pad(img, ((pad, pad), (pad, pad), (0, 0)), mode="edge")
    h, w = padded.shape[:2]
    yy, xx = np.mgrid[-pad:pad + 1, -pad:pad + 1]
    kernel = (xx * xx + yy * yy <= radius * radius).astype(np.float64)
    kernel /= kernel.sum()
    k = np.zeros((h, w))
    k[:kernel.shape[0], :kernel.shape[1]] = kernel
    k = np.roll(k, (-pad, -pad), axis=(0, 1))
    spectrum = np.fft.rfft2(k)
    out = np.fft.irfft2(np.fft.rfft2(padded, axes=(0, 1)) * spectrum[..., None], s=(h, w), axes=(0, 1))
    return out[pad:-pad, pad:-pad]


def _focus_frame(layers, u: float, v: float) -> np.ndarray:
    h, w = layers[0][1].shape
    out = np.zeros((h, w, 3))
    for colour, alpha, depth in layers:
        r = focus_radius(depth, u, v)
        blurred = _disc_blur(np.concatenate([colour * alpha[..., None], alpha[..., None]], axis=2), r)
        a = np.clip(blurred[..., 3:4], 0.0, 1.0)
        out = blurred[..., :3] + out * (1.0 - a)
    return out


def _time_frame(layers, t: float, w: int, h: int) -> np.ndarray:
    colour = layers[0][0]
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    sx, sy, s = w * (0.5 + 0.38 * t), h * 0.45, 0.12 * max(w, h)
    spot = np.exp(-((xx - sx) ** 2 + (yy - sy) ** 2) / (2 * s * s))
    return colour * (0.75 + 0.15 * t) + 0.45 * spot[..., None]


def _grid(kind: str, n: int, offset: float) -> np.ndarray:
    """``n`` points per parameter, evenly over -1..1 (``offset`` 0.5 gives the midpoints between them)."""
    ts = np.linspace(-1.0, 1.0, n) if offset == 0 else (np.linspace(-1.0, 1.0, n)[:-1] + 1.0 / (n - 1))
    if kind == "time":
        return np.stack([ts, np.zeros_like(ts)], axis=1)
    uu, vv = np.meshgrid(ts, ts)
    return np.stack([uu.reshape(-1), vv.reshape(-1)], axis=1)


def synth_params(kind: str, width: int = 256, height: int = 192, n: int | None = None, seed: int = 0,
                 held_out: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """The frames (k, H, W, 3) uint8 and their parameters (k, 2) of a ``kind`` capture: ``n`` points per
    parameter over -1..1 (default 7 for focus, 15 for time; focus is the n x n grid), or with
    ``held_out`` the midpoints between them (frames the fit never sees)."""
    if kind not in PARAM_KINDS:
        raise PtmError(f"unknown parametric kind {kind!r}; choose one of {', '.join(PARAM_KINDS)}", field="kind")
    n = n or (7 if kind == "focus" else 15)
    if not (3 <= n <= 64):
        raise PtmError(f"{n} points per parameter: 3..64", field="frames")
    if kind == "focus" and n * n < 6:
        raise PtmError("a focus stack needs at least 6 frames", field="frames")
    layers = _layers(height, width, seed)
    values = _grid(kind, n, 0.5 if held_out else 0.0)
    frames = np.empty((values.shape[0], height, width, 3), np.uint8)
    for i, (u, v) in enumerate(values):
        f = _focus_frame(layers, u, v) if kind == "focus" else _time_frame(layers, u, width, height)
        frames[i] = np.clip(np.floor(255.0 * f + 0.5), 0, 255).astype(np.uint8)
    return frames, values


def write_param_capture(kind: str, directory: str | Path, width: int = 256, height: int = 192, n: int | None = None,
                        seed: int = 0, force: bool = False, progress=None) -> Path:
    """Write ``params.lp`` and its frames, and ``heldout.lp`` with the midpoints' frames, into ``directory``
    (atomically); return the path of ``params.lp``."""
    names = PARAM_KINDS[kind] if kind in PARAM_KINDS else None
    if names is None:
        raise PtmError(f"unknown parametric kind {kind!r}; choose one of {', '.join(PARAM_KINDS)}", field="kind")
    directory = Path(directory)
    with atomic_directory(directory, "synth", force) as tmp:
        for stem, held in (("params", False), ("heldout", True)):
            frames, values = synth_params(kind, width, height, n, seed, held)
            (tmp / stem).mkdir()
            paths = tuple(f"{stem}/{kind}_{i:03d}.png" for i in range(len(frames)))
            with concurrent.futures.ThreadPoolExecutor(max(1, os.cpu_count() or 1)) as pool:
                jobs = [pool.submit(write_png, img, tmp / p, _PNG_LEVEL) for p, img in zip(paths, frames)]
                for done, job in enumerate(jobs, 1):
                    job.result()
                    if progress:
                        progress(f"writing {stem} frames", done, len(jobs))
            write_params(ParamSet(values, names, paths), tmp / f"{stem}.lp")
    return directory / "params.lp"
