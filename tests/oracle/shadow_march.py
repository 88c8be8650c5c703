"""The synthetic capture's shadow test as it was first written: every step of every march,
over the whole image (cost H x W x max(H, W) per light). `ptm.shadow_mask` prunes the marches
and must give the same mask, bit for bit; this is the definition it is checked against."""

from __future__ import annotations

import numpy as np


def shadow_mask_every_step(hmap: np.ndarray, light: np.ndarray) -> np.ndarray:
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
