"""Palettes (the seed: "Light space lookup table containing polynomials, constructed by K-means
clustering, 8-bit index, RGB in the LUT or in image space"; docs/palettes.md).

A palettised LRGB PTM keeps a table of at most 256 coefficient vectors (bytes under the PTM's own
scale and bias) and one 8-bit index per texel; its colour stays per texel (`PTM_FORMAT_PTM_LUT`)
or moves into the table (`PTM_FORMAT_PTM_C_LUT`: one index is the whole texel). K-means is
scikit-learn's (`KMeans`, k-means++ seeded by ``seed``); the nearest-entry assignment is its
`pairwise_distances_argmin`, in chunks so a 4096^2 PTM is never held as floats at once.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ._errors import PtmError

__all__ = ["Palette", "palettise", "MAX_ENTRIES", "PALETTE_SAMPLE"]

#: An index is one byte.
MAX_ENTRIES = 256
#: Texels K-means fits on: all of them up to this many, else a seeded sample of this many
#: (every texel is still assigned to its nearest entry).
PALETTE_SAMPLE = 1 << 16
_CHUNK = 1 << 16  # texels per assignment chunk (features float32: 2.4 MB)


@dataclasses.dataclass(frozen=True, eq=False)
class Palette:
    """The table and the indices of a palettised LRGB PTM (arrays top-down like `Ptm`'s).

    - ``table``: uint8 (K, 6), 1 <= K <= 256: each entry's coefficient bytes a0..a5.
    - ``colour``: uint8 (K, 3), each entry's R, G, B, when the colour is in the table
      (C_LUT); ``None`` when it stays in the image (LUT).
    - ``index``: uint8 (H, W): each texel's entry, below K.
    """

    table: np.ndarray
    colour: np.ndarray | None
    index: np.ndarray

    def __post_init__(self) -> None:
        t, c, ix = self.table, self.colour, self.index
        if not isinstance(t, np.ndarray) or t.dtype != np.uint8 or t.ndim != 2 or t.shape[1] != 6:
            raise PtmError(f"must be uint8 (K, 6), got {_describe(t)}", field="palette table")
        k = t.shape[0]
        if not 1 <= k <= MAX_ENTRIES:
            raise PtmError(f"{k} entries is outside 1..{MAX_ENTRIES} (an index is one byte)", field="palette table")
        if c is not None and (not isinstance(c, np.ndarray) or c.dtype != np.uint8 or c.shape != (k, 3)):
            raise PtmError(f"must be uint8 ({k}, 3) or None, got {_describe(c)}", field="palette colour")
        if not isinstance(ix, np.ndarray) or ix.dtype != np.uint8 or ix.ndim != 2 or min(ix.shape) < 1:
            raise PtmError(f"must be uint8 (H, W), got {_describe(ix)}", field="palette index")
        top = int(ix.max())
        if top >= k:
            y, x = np.argwhere(ix == top)[0]
            raise PtmError(f"texel (row {y}, column {x}) has index {top}, outside the table's 0..{k - 1}",
                           field="palette index")
        for a in (t, c, ix):
            if a is not None:
                a.setflags(write=False)

    @property
    def entries(self) -> int:
        return int(self.table.shape[0])

    @property
    def colour_in_table(self) -> bool:
        return self.colour is not None

    def coeffs(self) -> np.ndarray:
        """The expanded coefficients uint8 (H, W, 6)."""
        return self.table[self.index]

    def rgb(self) -> np.ndarray:
        """The expanded colour uint8 (H, W, 3) of a C_LUT palette."""
        if self.colour is None:
            raise PtmError("this palette keeps its colour in the image", field="palette colour")
        return self.colour[self.index]

    def equal(self, other: "Palette") -> bool:
        return (np.array_equal(self.table, other.table) and np.array_equal(self.index, other.index)
                and (self.colour is None) == (other.colour is None)
                and (self.colour is None or np.array_equal(self.colour, other.colour)))

    def agrees_with(self, coeffs: np.ndarray, rgb: np.ndarray) -> tuple[int, int] | None:
        """The first texel (row, column) whose coefficients (or, in the table, colour) the palette does not
        give, or None; compared a band of rows at a time (no full-size copy)."""
        h, w = self.index.shape
        if coeffs.shape[:2] != (h, w):
            return (-1, -1)
        band = max(1, _CHUNK // w)
        for y0 in range(0, h, band):
            ix = self.index[y0: y0 + band]
            bad = np.any(self.table[ix] != coeffs[y0: y0 + band], axis=-1)
            if self.colour is not None:
                bad |= np.any(self.colour[ix] != rgb[y0: y0 + band], axis=-1)
            if bad.any():
                y, x = np.argwhere(bad)[0]
                return int(y0 + y), int(x)
        return None


def _weights(scale) -> np.ndarray:
    """float32 (9,): |scale_i| (1e-6 for a zero scale) for the coefficients, 1 for the colour. Scales
    beyond float32's range (a header may hold 1e300 or 5e-324) are brought within it by a power of two,
    which K-means does not see (every distance scales alike, exactly); a weight still below 2^-60 of
    the largest, which float32 features could not hold, is raised to that: it counts for nothing."""
    w = np.concatenate([np.where(scale == 0, 1e-6, np.abs(scale)), np.ones(3)]).astype(np.float64)
    top = float(w.max())
    if not 2.0 ** -60 <= top <= 2.0 ** 60:  # 255 x weight must stay a finite, normal float32
        w = np.ldexp(w, -np.frexp(top)[1])
    return np.maximum(w, w.max() * 2.0 ** -60).astype(np.float32)


def _features(coeffs: np.ndarray, rgb: np.ndarray | None, weight: np.ndarray) -> np.ndarray:
    """float32 (k, 6 or 9): raw bytes times ``weight`` (|scale_i| for coefficients, 1 for colour)."""
    parts = coeffs.reshape(-1, 6).astype(np.float32) * weight[:6]
    if rgb is None:
        return parts
    return np.concatenate([parts, rgb.reshape(-1, 3).astype(np.float32) * weight[6:]], axis=1)


def palettise(p, entries: int, colour_in_table: bool = False, seed: int = 0, progress=None):
    """A palettised copy of LRGB PTM ``p``: ``p.replace(coeffs=..., rgb=..., palette=...)`` with at most
    ``entries`` (2..256) table entries.

    Distance is measured on the dequantised coefficients, ``(raw_i - bias_i) scale_i``, which is what a
    coefficient's error costs the luminance (a bias shifts every vector alike, so it drops out; a
    coefficient whose scale is 0 weighs 1e-6 so its centre still means a byte), and, with
    ``colour_in_table``, the colour bytes at weight 1 (an error of one colour byte moves the output by
    at most one grey level, as one luminance unit does). K-means (scikit-learn, k-means++ and Lloyd,
    ``random_state=seed``) fits on the PTM's distinct vectors weighted by their counts, among all texels
    up to `PALETTE_SAMPLE` and a seeded sample of that many beyond; the centres are rounded to bytes,
    duplicates merged, the table sorted by its bytes, and every texel takes its nearest entry. A PTM
    with no more distinct vectors than ``entries`` (in the sample) gets exactly those: lossless.
    ``progress(stage, done, total)`` is called as texels are assigned.
    """
    from sklearn.cluster import KMeans
    from sklearn.metrics import pairwise_distances_argmin

    from ._container import Ptm

    if p.kind != "LRGB":
        raise PtmError("palettes hold one polynomial per entry and apply to LRGB PTMs; this PTM is RGB (one "
                       "polynomial per channel)", field="kind")
    if isinstance(entries, bool) or not isinstance(entries, (int, np.integer)) or not 2 <= entries <= MAX_ENTRIES:
        raise PtmError(f"{entries!r} is outside 2..{MAX_ENTRIES} (an index is one byte)", field="entries")
    h, w = p.height, p.width
    n = h * w
    dims = 9 if colour_in_table else 6
    weight = _weights(p.scale)
    flat_c = p.coeffs.reshape(-1, 6)
    flat_rgb = p.rgb.reshape(-1, 3)
    pick = (np.arange(n) if n <= PALETTE_SAMPLE
            else np.sort(np.random.default_rng(seed).choice(n, PALETTE_SAMPLE, replace=False)))
    sample = flat_c[pick] if not colour_in_table else np.concatenate([flat_c[pick], flat_rgb[pick]], axis=1)
    distinct, counts = np.unique(sample, axis=0, return_counts=True)
    if distinct.shape[0] <= entries:
        table_bytes = distinct
    else:
        km = KMeans(n_clusters=int(entries), n_init=1, random_state=int(seed))
        feats = distinct.astype(np.float32) * weight[:dims]
        km.fit(feats, sample_weight=counts.astype(np.float64))
        centres = km.cluster_centers_.astype(np.float64) / weight[:dims]
        table_bytes = np.unique(np.clip(np.rint(centres), 0, 255).astype(np.uint8), axis=0)
    table = np.ascontiguousarray(table_bytes[:, :6])
    colour = np.ascontiguousarray(table_bytes[:, 6:]) if colour_in_table else None
    centres = _features(table, colour, weight)
    index = np.empty(n, np.uint8)
    for k0 in range(0, n, _CHUNK):
        k1 = min(n, k0 + _CHUNK)
        feats = _features(flat_c[k0:k1], flat_rgb[k0:k1] if colour_in_table else None, weight)
        index[k0:k1] = pairwise_distances_argmin(feats, centres)
        if progress is not None:
            progress("assigning texels", k1, n)
    index = index.reshape(h, w)
    pal = Palette(table=table, colour=colour, index=index)
    coeffs = pal.coeffs()
    rgb = pal.rgb() if colour_in_table else p.rgb
    return Ptm(coeffs=coeffs, rgb=np.ascontiguousarray(rgb), scale=p.scale, bias=p.bias, palette=pal)


def _describe(x) -> str:
    if isinstance(x, np.ndarray):
        return f"{x.dtype} array of shape {x.shape}"
    return type(x).__name__
