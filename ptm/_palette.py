"""Palettes (the seed: "Light space lookup table containing polynomials, constructed by K-means
clustering, 8-bit index, RGB in the LUT or in image space"; docs/palettes.md).

A palettised LRGB PTM keeps a table of at most 256 coefficient vectors (bytes under the PTM's own
scale and bias) and one 8-bit index per texel; its colour stays per texel (`PTM_FORMAT_PTM_LUT`)
or moves into the table (`PTM_FORMAT_PTM_C_LUT`: one index is the whole texel). An RGB PTM's
colour is its three polynomials: with the colour per texel each channel's polynomial has its own
index into one table of polynomials (three indices per texel); in the table, an entry is the
three polynomials of a texel (one index per texel). K-means is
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
_CHUNK = 1 << 16  # vectors per assignment chunk (float32 features: 2.4 MB of 9, 4.7 MB of 18)


@dataclasses.dataclass(frozen=True, eq=False)
class Palette:
    """The table and the indices of a palettised PTM (arrays top-down like `Ptm`'s), in one of four forms:

    | form | ``table`` | ``colour`` | ``index`` |
    |---|---|---|---|
    | LRGB, colour per texel (LUT) | (K, 6): a0..a5 | None | (H, W) |
    | LRGB, colour in the table (C_LUT) | (K, 6) | (K, 3): R, G, B | (H, W) |
    | RGB, colour per texel (LUT) | (K, 6): one polynomial | None | (H, W, 3): each channel's entry |
    | RGB, colour in the table (C_LUT) | (K, 3, 6): three polynomials | None | (H, W) |

    All uint8, 1 <= K <= 256, every index below K. In every form the expanded coefficients are
    ``table[index]``.
    """

    table: np.ndarray
    colour: np.ndarray | None
    index: np.ndarray

    def __post_init__(self) -> None:
        t, c, ix = self.table, self.colour, self.index
        if not isinstance(t, np.ndarray) or t.dtype != np.uint8 or t.shape[1:] not in ((6,), (3, 6)):
            raise PtmError(f"must be uint8 (K, 6), or (K, 3, 6) for an RGB PTM's texels, got {_describe(t)}",
                           field="palette table")
        k = t.shape[0]
        if not 1 <= k <= MAX_ENTRIES:
            raise PtmError(f"{k} entries is outside 1..{MAX_ENTRIES} (an index is one byte)", field="palette table")
        if c is not None and (not isinstance(c, np.ndarray) or c.dtype != np.uint8 or c.shape != (k, 3)
                              or t.ndim != 2):
            raise PtmError(f"must be uint8 ({k}, 3) beside a (K, 6) table, or None, got {_describe(c)}",
                           field="palette colour")
        shapes = "(H, W)" if t.ndim == 3 or c is not None else "(H, W), or (H, W, 3) for an RGB PTM's channels"
        if (not isinstance(ix, np.ndarray) or ix.dtype != np.uint8 or ix.ndim not in (2, 3) or min(ix.shape) < 1
                or (ix.ndim == 3 and (ix.shape[2] != 3 or t.ndim == 3 or c is not None))):
            raise PtmError(f"must be uint8 {shapes}, got {_describe(ix)}", field="palette index")
        top = int(ix.max())
        if top >= k:
            at = np.argwhere(ix == top)[0]
            channel = f", channel {'RGB'[at[2]]}" if ix.ndim == 3 else ""
            raise PtmError(f"texel (row {at[0]}, column {at[1]}{channel}) has index {top}, outside the table's "
                           f"0..{k - 1}", field="palette index")
        for a in (t, c, ix):
            if a is not None:
                a.setflags(write=False)

    @property
    def entries(self) -> int:
        return int(self.table.shape[0])

    @property
    def kind(self) -> str:
        """The PTM kind it palettises: ``"RGB"`` (three polynomials per texel) or ``"LRGB"``."""
        return "RGB" if self.table.ndim == 3 or self.index.ndim == 3 else "LRGB"

    @property
    def colour_in_table(self) -> bool:
        """Whether an index is the whole texel (C_LUT): the table holds the colour (LRGB) or the three
        channels' polynomials (RGB)."""
        return self.colour is not None or self.table.ndim == 3

    @property
    def polynomials(self) -> np.ndarray:
        """uint8 (K, 6), or (3K, 6) for an RGB C_LUT table (entry-major, channel-minor): the polynomials a
        lookup datapath evaluates once per frame."""
        return self.table.reshape(-1, 6)

    def coeffs(self) -> np.ndarray:
        """The expanded coefficients uint8 (H, W, 6), or (H, W, 3, 6) for an RGB PTM."""
        return self.table[self.index]

    def rgb(self) -> np.ndarray:
        """The expanded colour uint8 (H, W, 3) of an LRGB C_LUT palette."""
        if self.colour is None:
            raise PtmError("this palette keeps no colour table" + (" (an RGB PTM's colour is its polynomials)"
                           if self.kind == "RGB" else " (the colour is per texel)"), field="palette colour")
        return self.colour[self.index]

    def equal(self, other: "Palette") -> bool:
        return (np.array_equal(self.table, other.table) and np.array_equal(self.index, other.index)
                and (self.colour is None) == (other.colour is None)
                and (self.colour is None or np.array_equal(self.colour, other.colour)))

    def agrees_with(self, coeffs: np.ndarray, rgb: np.ndarray) -> tuple[int, int] | None:
        """The first texel (row, column) whose coefficients (or, in the table, colour) the palette does not
        give, or None; compared a band of rows at a time (no full-size copy)."""
        h, w = self.index.shape[:2]
        if coeffs.shape[:2] != (h, w):
            return (-1, -1)
        band = max(1, _CHUNK // w)
        for y0 in range(0, h, band):
            ix = self.index[y0: y0 + band]
            bad = (self.table[ix] != coeffs[y0: y0 + band]).reshape(ix.shape[0], w, -1).any(axis=-1)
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


def _vectors(p, colour_in_table: bool):
    """What one index names, as rows of bytes, and their weights: ``(get(s, e) -> uint8 (e - s, d), m, weight
    float32 (d,))``. LRGB: a texel's a0..a5 (and R, G, B in the table), m = H W; RGB with the colour per
    texel: one channel's a0..a5, m = 3 H W (texel-major, channel-minor); RGB in the table: a texel's three
    polynomials (18 bytes), m = H W."""
    w9 = _weights(p.scale)
    flat_c = p.coeffs.reshape(-1, 18 if p.kind == "RGB" and colour_in_table else 6)
    if p.kind == "RGB":
        return (lambda s, e: flat_c[s:e]), flat_c.shape[0], np.tile(w9[:6], flat_c.shape[1] // 6)
    if not colour_in_table:
        return (lambda s, e: flat_c[s:e]), flat_c.shape[0], w9[:6]
    flat_rgb = p.rgb.reshape(-1, 3)
    return (lambda s, e: np.concatenate([flat_c[s:e], flat_rgb[s:e]], axis=1)), flat_c.shape[0], w9


def palettise(p, entries: int, colour_in_table: bool = False, seed: int = 0, progress=None):
    """A palettised copy of PTM ``p``: ``p.replace(coeffs=..., rgb=..., palette=...)`` with at most ``entries``
    (2..256) table entries, in the form `Palette` names for ``p``'s kind and ``colour_in_table``.

    Distance is measured on the dequantised coefficients, ``(raw_i - bias_i) scale_i``, which is what a
    coefficient's error costs the luminance (a bias shifts every vector alike, so it drops out; a
    coefficient whose scale is 0 weighs 1e-6 so its centre still means a byte), and, for LRGB with
    ``colour_in_table``, the colour bytes at weight 1 (an error of one colour byte moves the output by
    at most one grey level, as one luminance unit does). An RGB PTM's vectors are its channels'
    polynomials (colour per texel) or its texels' three polynomials (in the table). K-means
    (scikit-learn, k-means++ and Lloyd, ``random_state=seed``) fits on the distinct vectors weighted by
    their counts, among all vectors up to `PALETTE_SAMPLE` and a seeded sample of that many beyond; the
    centres are rounded to bytes, duplicates merged, the table sorted by its bytes, and every vector
    takes its nearest entry. A PTM with no more distinct vectors than ``entries`` (in the sample) gets
    exactly those: lossless. ``progress(stage, done, total)`` is called as vectors are assigned.
    """
    from sklearn.cluster import KMeans
    from sklearn.metrics import pairwise_distances_argmin

    from ._container import Ptm

    if isinstance(entries, bool) or not isinstance(entries, (int, np.integer)) or not 2 <= entries <= MAX_ENTRIES:
        raise PtmError(f"{entries!r} is outside 2..{MAX_ENTRIES} (an index is one byte)", field="entries")
    h, w = p.height, p.width
    vectors, m, weight = _vectors(p, colour_in_table)
    pick = (np.arange(m) if m <= PALETTE_SAMPLE
            else np.sort(np.random.default_rng(seed).choice(m, PALETTE_SAMPLE, replace=False)))
    sample = _take(vectors, m, pick)
    distinct, counts = np.unique(sample, axis=0, return_counts=True)
    if distinct.shape[0] <= entries:
        table_bytes = distinct
    else:
        km = KMeans(n_clusters=int(entries), n_init=1, random_state=int(seed))
        km.fit(distinct.astype(np.float32) * weight, sample_weight=counts.astype(np.float64))
        centres = km.cluster_centers_.astype(np.float64) / weight
        table_bytes = np.unique(np.clip(np.rint(centres), 0, 255).astype(np.uint8), axis=0)
    centres = table_bytes.astype(np.float32) * weight
    index = np.empty(m, np.uint8)
    for k0 in range(0, m, _CHUNK):
        k1 = min(m, k0 + _CHUNK)
        index[k0:k1] = pairwise_distances_argmin(vectors(k0, k1).astype(np.float32) * weight, centres)
        if progress is not None:
            progress("assigning texels", k1, m)
    k = table_bytes.shape[0]
    if p.kind == "RGB":
        pal = Palette(table=np.ascontiguousarray(table_bytes.reshape((k, 3, 6) if colour_in_table else (k, 6))),
                      colour=None, index=index.reshape((h, w) if colour_in_table else (h, w, 3)))
        return Ptm(coeffs=pal.coeffs(), rgb=None, scale=p.scale, bias=p.bias, palette=pal)
    pal = Palette(table=np.ascontiguousarray(table_bytes[:, :6]),
                  colour=np.ascontiguousarray(table_bytes[:, 6:]) if colour_in_table else None,
                  index=index.reshape(h, w))
    rgb = pal.rgb() if colour_in_table else p.rgb
    return Ptm(coeffs=pal.coeffs(), rgb=np.ascontiguousarray(rgb), scale=p.scale, bias=p.bias, palette=pal)


def _take(vectors, m: int, pick: np.ndarray) -> np.ndarray:
    """The rows ``pick`` (sorted) of the m vectors, read a chunk at a time."""
    parts = []
    for k0 in range(0, m, _CHUNK):
        sel = pick[(pick >= k0) & (pick < k0 + _CHUNK)]
        if sel.size:
            parts.append(vectors(k0, min(m, k0 + _CHUNK))[sel - k0])
    return np.concatenate(parts)


def _describe(x) -> str:
    if isinstance(x, np.ndarray):
        return f"{x.dtype} array of shape {x.shape}"
    return type(x).__name__
