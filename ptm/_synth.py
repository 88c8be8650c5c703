"""A synthetic RTI capture: the embedded default that needs no download.

A procedural clay tablet with cuneiform-like wedge impressions, albedo
variation, cast shadows and a little specular, photographed under a dome of
lights in rings down to grazing, as real domes are built. Everything is
seeded; the same seed gives the same bytes.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import os
from pathlib import Path

import numpy as np

from ._atomic import atomic_directory, write_png
from ._memory import require_memory
from ._errors import PtmError
from ._fit import Capture
from ._lp import LightSet, write_lp

__all__ = ["SYNTH_SIZES", "SYNTH_EXPOSURE", "Surface", "dome_lights", "synth_surface", "shadow_mask", "specular_term", "render_capture", "synth_capture", "write_capture"]

#: The sides a synthetic capture may have (its wedge impressions need 8 texels).
SYNTH_SIZES = (8, 8192)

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


def _stamp_wedge(depth_map: np.ndarray, x: float, py: float, d: np.ndarray, length: float, half_width: float,
                 depth: float) -> None:
    """One wedge into ``depth_map`` (in place): a triangle deepest at its head (x, py), pointing
    along d. Its profile is zero outside 0 <= s <= length, |t| <= half_width, so it is evaluated
    on a window around that rectangle only (the arithmetic per texel is unchanged: the same
    bytes as over the whole image, at a cost that no longer grows with the image)."""
    h, w = depth_map.shape
    reach = length + half_width + 2
    r0, r1 = max(0, int(np.floor(py - reach))), min(h, int(np.ceil(py + reach)) + 1)
    c0, c1 = max(0, int(np.floor(x - reach))), min(w, int(np.ceil(x + reach)) + 1)
    if r0 >= r1 or c0 >= c1:
        return
    yy = np.arange(r0, r1, dtype=np.float64)[:, None]
    xx = np.arange(c0, c1, dtype=np.float64)[None, :]
    s = (xx - x) * d[0] + (yy - py) * d[1]
    t = -(xx - x) * d[1] + (yy - py) * d[0]
    frac = np.clip(1 - s / length, 0, 1) * (s >= 0)
    profile = np.clip(1 - np.abs(t) / (half_width * frac + 1e-9), 0, 1) * frac
    window = depth_map[r0:r1, c0:c1]
    np.maximum(window, depth * profile, out=window)


def synth_surface(width: int = 256, height: int = 192, seed: int = 0) -> Surface:
    """A clay tablet: gentle curvature, rows of wedge impressions, mottled colour."""
    lo, hi = SYNTH_SIZES
    if not (lo <= width <= hi and lo <= height <= hi):
        raise PtmError(f"size {width}x{height} is outside {lo}..{hi}", field="size")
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
            _stamp_wedge(depth_map, x, py, np.array([np.cos(angle), np.sin(angle)]), length, half_width, depth)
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


def _dilate1(a: np.ndarray) -> np.ndarray:
    """The maximum over each texel's 3 x 3 neighbourhood (edges clamped)."""
    t = np.empty_like(a)
    t[-1] = a[-1]
    np.maximum(a[:-1], a[1:], out=t[:-1])  # t[i] = max(a[i], a[i + 1])
    np.maximum(t[1:], a[:-1], out=t[1:])  # and a[i - 1]
    u = np.empty_like(a)
    u[:, -1] = t[:, -1]
    np.maximum(t[:, :-1], t[:, 1:], out=u[:, :-1])
    np.maximum(u[:, 1:], t[:, :-1], out=u[:, 1:])
    return u


def _shift_columns(dst: np.ndarray, src: np.ndarray, dc: int, combine) -> None:
    """dst[:, c] = src[:, clip(c + dc)] (``combine`` None), or combine(dst, that) in place;
    |dc| <= the width."""
    w = src.shape[1]
    if dc >= 0:
        pairs = ((dst[:, :w - dc], src[:, dc:]), (dst[:, w - dc:], src[:, w - 1:w]))
    else:
        pairs = ((dst[:, -dc:], src[:, :w + dc]), (dst[:, :-dc], src[:, 0:1]))
    for d, s in pairs:
        if d.size == 0:
            continue
        if combine is None:
            d[...] = s
        else:
            combine(d, s, out=d)


def _shift_into(dst: np.ndarray, a: np.ndarray, dr: int, dc: int, combine=None) -> None:
    """dst[r, c] = a[clip(r + dr), clip(c + dc)], or combine(dst, that) in place (np.maximum):
    slices of ``a``, the clamped edges broadcast from its border rows and columns, no copy."""
    h, w = a.shape
    dr, dc = max(-h, min(h, dr)), max(-w, min(w, dc))
    if dr >= 0:
        _shift_columns(dst[:h - dr], a[dr:], dc, combine)
        if dr:
            _shift_columns(dst[h - dr:], np.broadcast_to(a[h - 1:h], (dr, w)), dc, combine)
    else:
        _shift_columns(dst[-dr:], a[:h + dr], dc, combine)
        _shift_columns(dst[:-dr], np.broadcast_to(a[0:1], (-dr, w)), dc, combine)


def _shift_clamped(a: np.ndarray, dr: int, dc: int) -> np.ndarray:
    """out[r, c] = a[clip(r + dr), clip(c + dc)]."""
    out = np.empty_like(a)
    _shift_into(out, a, dr, dc)
    return out


def _horizon_bound(hmap: np.ndarray, dy: float, dx: float, steps: int, rise: float) -> np.ndarray:
    """F with F(s) >= hmap(sample i) - i * rise for every march whose current sample is s and
    every i >= 0 further steps. By induction over spans S = 1, 2, 4, ...: if F covers i < S from
    any march position, then the 3 x 3 maximum of F at clip(s + rint(S d)) covers S <= i < 2S,
    because a march's sample S steps on, clip(rint(x + S d)), is within one texel per axis of
    clip(rint(x) + rint(S d)) and clip moves no point further than its input (each axis moves
    one way). The start needs only F = hmap (i = 0); the 7 x 7 maximum there is extra slack."""
    # In float32 (half the memory traffic), rounded up from the heights; each level's subtraction
    # may round down by half an ulp, which the caller's margin (_BOUND_MARGIN) covers many times.
    h32 = hmap.astype(np.float32)
    h32 = np.where(h32 < hmap, np.nextafter(h32, np.float32(np.inf)), h32)
    f = _dilate1(_dilate1(_dilate1(h32)))
    relief = float(hmap.max() - hmap.min())
    span = 1
    while span <= steps and span * rise < relief:  # past the relief no span can raise F
        g = _dilate1(f)
        g -= np.float32(span * rise)  # before the shift: the same values, moved
        _shift_into(f, g, int(np.rint(span * dy)), int(np.rint(span * dx)), np.maximum)
        span *= 2
    return f


#: The bound's safety margin, relative to the largest height and climb.
_BOUND_MARGIN = 1e-5
#: zlib level of the capture's PNGs (see `write_capture`).
_PNG_LEVEL = 1
#: Steps of every march taken for the whole image at once (shifts, not gathers) before the
#: bound is consulted.
_WHOLE_IMAGE_STEPS = 8


def shadow_mask(hmap: np.ndarray, light: np.ndarray) -> np.ndarray:
    """1 where the texel sees the light, 0 where the height field blocks it.

    The test is a march toward the light: texel p is lit when, at every step k = 1 .. K, the
    height at clip(rint(p + k d)) is at most hmap(p) + k rise (d the light's horizontal
    direction in texels, rise its climb per texel, K enough steps to clear the relief). Each
    march stops as soon as it fails, or as soon as a bound on everything still ahead of it
    (`_horizon_bound`, with a margin far above float rounding) shows that no later step can
    fail: the same result as every step taken, in about linear time per light."""
    h, w = hmap.shape
    if not np.isfinite(hmap).all():
        raise PtmError("the height field has non-finite values (NaN or infinity): shadows are undefined there",
                       field="height")
    if not np.isfinite(np.asarray(light, dtype=np.float64)).all():
        raise PtmError(f"light direction {tuple(light)} has non-finite components", field="light")
    lx, ly, lz = light
    horiz = float(np.hypot(lx, ly))
    if horiz < 1e-6:
        return np.ones_like(hmap)
    dx, dy = lx / horiz, -ly / horiz  # toward the light, in (column, row) steps
    rise = lz / horiz  # negative for a light below the horizon: the same test
    relief = float(hmap.max() - hmap.min())
    steps = int(min(max(h, w), np.ceil(relief / max(rise, 1e-3)))) + 1
    bound = _horizon_bound(hmap, dy, dx, steps, rise).reshape(-1)
    # Far above the bound's float32 rounding (half an ulp of |h| + steps |rise| per level, at most
    # 14 levels) and the float64 rounding of the thresholds, whatever the sign of the climb: it
    # prunes no march that could still fail (found by review: with steps x rise, a light below
    # the horizon made it negative).
    margin = _BOUND_MARGIN * (float(np.abs(hmap).max()) + steps * abs(rise) + 1)
    flat = hmap.reshape(-1)
    # The first steps for every texel at once, as whole-image shifts: exact while each step's
    # sample row (column) is the texel's row (column) plus one offset for the whole image,
    # which holds unless r + k dy lands on a rounding tie; checked per step.
    lit2 = np.ones((h, w), dtype=bool)
    k0 = 0
    ar_h, ar_w = np.arange(h), np.arange(w)
    while k0 < min(steps, _WHOLE_IMAGE_STEPS):
        k = k0 + 1
        a, b = int(np.rint(k * dy)), int(np.rint(k * dx))
        if not (np.array_equal(np.rint(ar_h + k * dy).astype(int), ar_h + a)
                and np.array_equal(np.rint(ar_w + k * dx).astype(int), ar_w + b)):
            break
        lit2 &= _shift_clamped(hmap, a, b) <= hmap + k * rise
        k0 = k
    lit = lit2.reshape(-1)
    # Marches that need not go on: everything after step k0 is below the texel's threshold,
    # by the bound at step k0's position (the texel itself when k0 = 0).
    ahead = _shift_clamped(bound.reshape(h, w), int(np.rint(k0 * dy)), int(np.rint(k0 * dx))).reshape(-1)
    # The marches still running: texel index, row, column, own height.
    idx = np.flatnonzero(lit & (ahead + margin >= flat + k0 * rise))
    rows, cols = np.divmod(idx, w)
    base = flat[idx]
    for k in range(k0 + 1, steps + 1):
        if idx.size == 0:
            break
        r = np.clip(np.rint(rows + k * dy).astype(int), 0, h - 1)
        c = np.clip(np.rint(cols + k * dx).astype(int), 0, w - 1)
        at = r * w + c
        thr = base + k * rise
        ok = flat[at] <= thr
        if not ok.all():
            lit[idx[~ok]] = False
        going = ok & (bound[at] + margin >= thr)
        if not going.all():
            idx, rows, cols, base = idx[going], rows[going], cols[going], base[going]
    return lit.reshape(h, w).astype(np.float64)


def specular_term(surface: Surface, light: np.ndarray) -> np.ndarray:
    """Blinn-Phong highlight (exponent 40, view straight down) in 0..1 radiance, before shadowing."""
    light = np.asarray(light, dtype=np.float64)
    return _specular(surface, light, surface.normals @ light)


def _specular(surface: Surface, light: np.ndarray, ndotl: np.ndarray) -> np.ndarray:
    """`specular_term` given N.L (unclamped), in a new array."""
    half = (light + np.array([0.0, 0.0, 1.0]))
    half /= np.linalg.norm(half)
    spec = 0.25 * surface.gloss
    ndoth = surface.normals @ half
    np.clip(ndoth, 0, None, out=ndoth)
    spec *= ndoth ** 40
    spec *= ndotl > 0
    return spec


def _exposed(surface: Surface, light: np.ndarray) -> np.ndarray:
    """The noiseless image (H, W, 3) of ``surface`` under one light, in grey levels, unrounded.
    Every operation in place where it can be, in the order of
    255 E (albedo (0.06 + 0.94 max(N.L, 0) shadow) + specular shadow): the same values as that
    expression evaluated with temporaries, at a third of its memory traffic."""
    ndotl = surface.normals @ light
    spec = _specular(surface, light, ndotl)
    shadow = shadow_mask(surface.height, light)
    diffuse = np.clip(ndotl, 0, None, out=ndotl)
    diffuse *= 0.94
    diffuse *= shadow
    diffuse += 0.06
    spec *= shadow
    radiance = surface.albedo * diffuse[..., None]
    radiance += spec[..., None]
    radiance *= 255.0 * SYNTH_EXPOSURE
    return radiance


def _develop(out: np.ndarray, exposed: np.ndarray, noise: np.ndarray) -> None:
    """Add the sensor noise and round to bytes, into ``out`` (``exposed`` is used up)."""
    exposed += noise
    exposed += 0.5
    np.floor(exposed, out=exposed)
    np.clip(exposed, 0, 255, out=exposed)
    out[...] = exposed  # whole numbers in 0..255: exact


def render_capture(surface: Surface, lights: LightSet, seed: int = 0, noise: float = 0.8, progress=None) -> np.ndarray:
    """Photograph ``surface`` under each light: uint8 (N, H, W, 3).

    Lambert diffuse with cast shadows, Blinn-Phong specular (exponent 40) on
    the glossy parts, a little ambient light, and Gaussian sensor noise of
    ``noise`` grey levels; the exposure puts lit clay at about 150..200.
    The images are computed on every core (threads: numpy works outside the
    GIL) and only the noise is drawn here, in light order from one seeded
    generator, so the bytes do not depend on the number of cores.
    ``progress(stage, done, total)`` is called as each image is finished.
    """
    rng = np.random.default_rng(seed + 7919)
    dirs = lights.directions
    out = np.empty((len(dirs),) + surface.height.shape + (3,), dtype=np.uint8)
    workers = max(1, os.cpu_count() or 1)
    with concurrent.futures.ThreadPoolExecutor(workers) as pool:
        exposing: dict[int, concurrent.futures.Future] = {}
        developing = []
        ahead = 0
        for i in range(len(dirs)):
            while ahead < len(dirs) and ahead < i + 2 * workers:  # a bounded number of images in flight
                exposing[ahead] = pool.submit(_exposed, surface, dirs[ahead])
                ahead += 1
            grain = rng.normal(0, noise, out.shape[1:])  # in light order, whatever finishes first
            developing.append(pool.submit(_develop, out[i], exposing.pop(i).result(), grain))
            for f in [f for f in developing if f.done()]:
                f.result()  # raises what the thread raised
            developing = [f for f in developing if not f.done()]
            if progress:
                progress("rendering the synthetic capture", i + 1, len(dirs))
        for f in developing:
            f.result()
    return out


def synth_capture(width: int = 256, height: int = 192, n_lights: int = 50, seed: int = 0,
                  progress=None) -> tuple[Capture, Surface]:
    """The embedded default capture and its ground truth."""
    # the images (uint8 RGB each) and the surface's float64 planes (290 bytes per texel at the peak of
    # rendering, measured with tracemalloc at 1024x768), judged before anything is made
    require_memory(int(width) * int(height) * (3 * int(n_lights) + 290),
                   f"a {width}x{height} synthetic capture of {n_lights} images", field="size")
    surface = synth_surface(width, height, seed)
    lights = dome_lights(n_lights, seed)
    return Capture(render_capture(surface, lights, seed, progress=progress), lights), surface


def write_capture(capture: Capture, directory: str | Path, stem: str = "synth", force: bool = False,
                  progress=None, normals: np.ndarray | None = None) -> Path:
    """Write PNG images and ``capture.lp`` into ``directory`` (atomically); return the `.lp` path.
    With ``normals`` (the surface's ground truth, (H, W, 3)), also ``normals.npy`` (float32) and
    ``normals.png`` (the common 8-bit normal-map encoding, docs/reflectance.md).

    An existing ``directory`` is replaced only if it is empty or a previous ``synth`` output, or
    with ``force`` (see `atomic_directory`). The PNGs are encoded on every core (Pillow's zlib
    runs outside the GIL) at zlib level 1: a 2048^2 capture image took 2.9 s at Pillow's
    default level 6 and 0.6 s at level 1, for a file 15% larger; the pixels are the same."""
    directory = Path(directory)
    names = tuple(f"images/{stem}_{i:03d}.png" for i in range(len(capture.lights)))
    with atomic_directory(directory, "synth", force) as tmp:
        (tmp / "images").mkdir()
        with concurrent.futures.ThreadPoolExecutor(max(1, os.cpu_count() or 1)) as pool:
            jobs = [pool.submit(write_png, img, tmp / name, _PNG_LEVEL) for name, img in zip(names, capture.images)]
            for done, job in enumerate(jobs, 1):
                job.result()  # in order: the first failure is raised, the directory is not kept
                if progress:
                    progress("writing images", done, len(jobs))
        write_lp(LightSet(capture.lights.directions, names), tmp / "capture.lp")
        if normals is not None:
            from ._reflectance import normal_map_bytes

            np.save(tmp / "normals.npy", np.asarray(normals, dtype=np.float32))
            write_png(normal_map_bytes(normals), tmp / "normals.png")
    return directory / "capture.lp"
