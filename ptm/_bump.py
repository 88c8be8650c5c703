"""Bump maps as PTMs (the seed: "precompute N.V PTM LUT; convert normals to PTM using LUT; render
PTM"): for every quantised normal, the biquadratic that best fits its diffuse shading max(N.L, 0)
(optionally plus a Blinn highlight (N.H)^n) over a dense hemisphere of lights, built once as a
table over the normal-map bytes, then looked up per texel (docs/bumpmaps.md)."""

from __future__ import annotations

import functools
import math

import numpy as np

from ._container import Ptm
from ._errors import PtmError
from ._fit import FloatPtm, LightSolver, quantise
from ._fixed_order import dot3, unit3

__all__ = ["bump_lights", "normals_from_bytes", "normals_from_height", "bump_table", "bump_ptm", "shade",
           "bump_fit_error", "shading_fit_error", "read_bump_map", "table_normals"]

#: Lights the table is fitted over: rings of the hemisphere down to this elevation (degrees).
_MIN_ELEVATION = 5.0


@functools.lru_cache(maxsize=1)
def bump_lights(n_rings: int = 18) -> np.ndarray:
    """A dense hemisphere of unit lights (k, 3): rings of equal elevation steps, each with points
    in proportion to its circumference, and the zenith."""
    out = [(0.0, 0.0, 1.0)]
    for i in range(1, n_rings + 1):
        elev = math.radians(90.0 - i * (90.0 - _MIN_ELEVATION) / n_rings)
        r = math.cos(elev)
        k = max(6, int(round(6 * i)))
        for j in range(k):
            t = 2 * math.pi * (j + 0.5 * (i % 2)) / k
            out.append((r * math.cos(t), r * math.sin(t), math.sin(elev)))
    return np.array(out)


def normals_from_bytes(img: np.ndarray) -> np.ndarray:
    """Unit normals (H, W, 3) from a normal map's bytes (the common encoding: N = 2 b / 255 - 1; x right,
    y up, z toward the viewer); z below 0 is taken as 0 and each normal renormalised."""
    if img.ndim != 3 or img.shape[2] < 3 or img.dtype != np.uint8:
        raise PtmError(f"a normal map is an 8-bit RGB image, got {img.dtype} {img.shape}", field="normal map")
    n = img[..., :3].astype(np.float64) * (2.0 / 255.0) - 1.0
    n[..., 2] = np.clip(n[..., 2], 0.0, None)
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    return np.where(norm > 0, n / np.maximum(norm, 1e-300), np.array([0.0, 0.0, 1.0]))


def normals_from_height(height: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """Unit normals (H, W, 3) of a height map (rows top-down, values in pixel units times ``scale``):
    central differences, one-sided at the edges; x right, y up (the image's top)."""
    h = np.asarray(height, dtype=np.float64) * scale
    if h.ndim != 2 or min(h.shape) < 2:
        raise PtmError(f"a height map is a 2-D image of at least 2x2, got {h.shape}", field="height map")
    dzdx = np.gradient(h, axis=1)
    dzdy = -np.gradient(h, axis=0)  # rows go down the image; y goes up
    n = np.stack([-dzdx, -dzdy, np.ones_like(h)], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def shade(n: np.ndarray, light: np.ndarray, specular: float | None = None) -> np.ndarray:
    """255 max(N.L, 0) (plus 255 (N.H)^specular where N.L > 0, H = normalize(L + V), V = z), float."""
    ndotl = dot3(n, light)  # not n @ light: BLAS's products differ by CPU in the last bit (ptm._fixed_order)
    out = 255.0 * np.clip(ndotl, 0.0, None)
    if specular:
        half = unit3(light + np.array([0.0, 0.0, 1.0]))
        out = out + 255.0 * np.clip(dot3(n, half), 0.0, None) ** specular * (ndotl > 0)
    return out


def table_normals(xb, yb) -> np.ndarray:
    """The unit normals (..., 3) a bump table holds for normal-map x and y bytes: N = 2 b / 255 - 1 for x
    and y, z = sqrt(1 - x^2 - y^2) (0 beyond the unit disk), normalised (the z byte is implied)."""
    nx, ny = np.asarray(xb) * (2.0 / 255.0) - 1.0, np.asarray(yb) * (2.0 / 255.0) - 1.0
    nz = np.sqrt(np.clip(1.0 - nx * nx - ny * ny, 0.0, None))
    n = np.stack([nx, ny, nz], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


@functools.lru_cache(maxsize=4)
def bump_table(specular: float | None = None) -> np.ndarray:
    """Float coefficients (256, 256, 6): the least-squares biquadratic of each normal's shading over
    `bump_lights`, indexed by the normal map's x and y bytes (z from them, as `normals_from_bytes`)."""
    lights = bump_lights()
    solver = LightSolver(lights[:, 0], lights[:, 1])
    b = np.arange(256, dtype=np.uint8)
    grid = np.stack(np.meshgrid(b, b, indexing="ij"), axis=-1)  # [x byte, y byte]
    n = table_normals(grid[..., 0], grid[..., 1])
    # matmul(pinv, shades) with the shading made light by light and added in at once: the same operations in
    # the same order (out + pinv[:, j] * shade_j, j ascending), without the (k, 256, 256) stack of shades
    # (540 MB, most of the table's time in page faults)
    out = np.zeros((6, 256 * 256))
    for j, l in enumerate(lights):
        out += solver.pinv[:, j:j + 1] * shade(n, l, specular).reshape(-1)
    return out.T.reshape(256, 256, 6)


def bump_ptm(normal_bytes: np.ndarray, specular: float | None = None) -> Ptm:
    """An LRGB PTM (white colour) whose luminance is each texel's table entry: looked up by its
    normal map's x and y bytes (the z byte is implied: a unit normal facing the viewer)."""
    if normal_bytes.ndim != 3 or normal_bytes.shape[2] < 3 or normal_bytes.dtype != np.uint8:
        raise PtmError(f"a normal map is an 8-bit RGB image, got {normal_bytes.dtype} {normal_bytes.shape}",
                       field="normal map")
    if specular is not None and not (math.isfinite(specular) and 0 < specular <= 1000):
        raise PtmError(f"the specular exponent must lie in 0 < n <= 1000, got {specular:g}", field="specular")
    table = bump_table(specular)
    coeffs = table[normal_bytes[..., 0], normal_bytes[..., 1]]
    h, w = normal_bytes.shape[:2]
    return quantise(FloatPtm(coeffs, np.full((h, w, 3), 255.0)))


def bump_fit_error(p: Ptm, normal_bytes: np.ndarray, specular: float | None = None) -> dict:
    """How far bump PTM ``p`` (from `bump_ptm`) relights from direct shading of its normal map, in grey
    levels of the unrounded luminance, over `bump_lights`: mean and max over every light, and over the
    lights 30 degrees and higher (where a biquadratic in (lu, lv) fits a clamped cosine best)."""
    return shading_fit_error(p, normal_bytes, lambda n, l: shade(n, l, specular))


def shading_fit_error(p: Ptm, normal_bytes: np.ndarray, shading) -> dict:
    """`bump_fit_error` for any ``shading(normals (..., 3), light (3,))`` in grey levels (a BRDF's too):
    |relit luminance - shading| over `bump_lights`, mean and max, and over the lights 30 degrees and up."""
    from ._relight import evaluate_polynomial, parse_light

    n = normals_from_bytes(normal_bytes)
    lights = bump_lights()
    # relight()'s luminance is evaluate_polynomial on the dequantised coefficients, elementwise (so the same
    # values, band or not); dequantised once here, not once per light as relight() would (two thirds of the
    # report's bump section). One row per light, in light order: the means are those of the concatenation.
    coeffs = p.dequantised()
    err = None
    for j, l in enumerate(lights):
        lu, lv, _ = parse_light(p, (float(l[0]), float(l[1])))
        e = np.abs(evaluate_polynomial(coeffs, lu, lv) - shading(n, l)).ravel()
        if err is None:
            err = np.empty((len(lights), e.size))
        err[j] = e
    high = err[lights[:, 2] >= 0.5]
    return {"lights": len(err), "mean": float(err.mean()), "max": float(err.max()), "lights_high": len(high),
            "mean_high": float(high.mean()), "max_high": float(high.max())}


def read_bump_map(path, height_scale: float = 1.0) -> tuple[np.ndarray, str]:
    """The normal-map bytes (H, W, 3) of an image file: an RGB image as a normal map, a grey one (8 or 16
    bits) as a height map in ``height_scale`` pixels per grey level (normals by central differences);
    and what it was, in words. An unreadable image is refused naming the file."""
    from PIL import Image, UnidentifiedImageError

    from ._files import open_regular
    from ._reflectance import normal_map_bytes

    try:
        with open_regular(path, "an image file") as f, Image.open(f) as im:
            im.load()
            mode = im.mode
            img = np.asarray(im.convert("RGB") if mode in ("RGB", "RGBA", "P") else im)
    except (OSError, UnidentifiedImageError) as e:
        raise PtmError(f"cannot read the image: {e}", file=str(path)) from None
    if img.ndim == 3:
        return img[..., :3].astype(np.uint8), "normal map"
    return normal_map_bytes(normals_from_height(img, height_scale)), f"height map ({mode}, scale {height_scale:g})"

