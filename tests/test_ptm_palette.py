"""Palettes (ptm.palettise) and the PTM_LUT / PTM_C_LUT formats, against layouts built by hand from
docs/formats.md."""

from __future__ import annotations

import numpy as np
import pytest

import ptm
from tests.helpers import random_ptm

HEAD = "PTM_1.2\n{fmt}\n{w}\n{h}\n2.000000 2.000000 2.000000 2.000000 2.000000 2.000000\n160 160 160 127 127 0\n{k}\n"


def _palette_file(table, colour, index_topdown, rgb_topdown, fmt="PTM_FORMAT_PTM_LUT"):
    """docs/formats.md byte by byte: the entry count line, K entries of a0..a5 (C_LUT: then R, G, B), the index of
    texel p = yf w + x (yf = 0 the bottom row), then (LUT) R, G, B of texel p."""
    h, w = index_topdown.shape
    k = table.shape[0]
    out = bytearray(HEAD.format(fmt=fmt, w=w, h=h, k=k).encode())
    for e in range(k):
        out += bytes(int(v) for v in table[e])
        if colour is not None:
            out += bytes(int(v) for v in colour[e])
    for yf in range(h):
        for x in range(w):
            out.append(int(index_topdown[h - 1 - yf, x]))
    if colour is None:
        for yf in range(h):
            for x in range(w):
                out += bytes(int(v) for v in rgb_topdown[h - 1 - yf, x])
    return bytes(out)


def test_lut_layout_by_hand(rng):
    table = rng.integers(0, 256, (5, 6), dtype=np.uint8)
    index = rng.integers(0, 5, (3, 4), dtype=np.uint8)
    rgb = rng.integers(0, 256, (3, 4, 3), dtype=np.uint8)
    data = _palette_file(table, None, index, rgb)
    p = ptm.parse_ptm(data)
    assert p.format == "PTM_FORMAT_PTM_LUT" and p.palette.entries == 5 and not p.palette.colour_in_table
    assert np.array_equal(p.coeffs, table[index]) and np.array_equal(p.rgb, rgb)
    assert np.array_equal(p.palette.index, index) and np.array_equal(p.palette.table, table)
    assert ptm.encode_ptm(p, "PTM_LUT") == data
    names = [n for n, _, _ in ptm._ptmfile._parse_header(data).layout()]
    assert names == ["palette: 5 entries of a0..a5 (6 bytes each)", "index (1 byte/texel)", "R,G,B (3 bytes/texel)"]


def test_c_lut_layout_by_hand(rng):
    table = rng.integers(0, 256, (7, 6), dtype=np.uint8)
    colour = rng.integers(0, 256, (7, 3), dtype=np.uint8)
    index = rng.integers(0, 7, (2, 5), dtype=np.uint8)
    data = _palette_file(table, colour, index, None, "PTM_FORMAT_PTM_C_LUT")
    p = ptm.parse_ptm(data)
    assert p.palette.colour_in_table and np.array_equal(p.rgb, colour[index])
    assert np.array_equal(p.coeffs, table[index])
    assert ptm.encode_ptm(p, "PTM_C_LUT") == data
    # the same palette written as LUT keeps the colour per texel; as LRGB it is expanded
    q = ptm.parse_ptm(ptm.encode_ptm(p, "PTM_LUT"))
    assert not q.palette.colour_in_table and np.array_equal(q.rgb, p.rgb) and np.array_equal(q.coeffs, p.coeffs)
    r = ptm.parse_ptm(ptm.encode_ptm(p, "LRGB"))
    assert r.palette is None and np.array_equal(r.coeffs, p.coeffs) and np.array_equal(r.rgb, p.rgb)


@pytest.mark.parametrize("version", ptm.VERSIONS)
@pytest.mark.parametrize("fmt, in_table", [("PTM_LUT", False), ("PTM_C_LUT", True)])
def test_round_trip_every_version(rng, tmp_path, fmt, in_table, version):
    p = ptm.palettise(random_ptm(rng, 6, 9), 12, colour_in_table=in_table)
    path = tmp_path / "x.ptm"
    ptm.write_ptm(p, path, fmt, version)
    q = ptm.read_ptm(path)
    assert q.equal(p) and q.version == version
    assert ptm.encode_ptm(q, fmt, version) == path.read_bytes()


def _lut(k=3, w=2, h=2, index=None):
    table = np.arange(6 * k, dtype=np.uint8).reshape(k, 6)
    index = np.zeros((h, w), np.uint8) if index is None else index
    return _palette_file(table, None, index, np.zeros((h, w, 3), np.uint8))


@pytest.mark.parametrize("data, field, text", [
    (_lut().replace(b"\n3\n", b"\n0\n", 1), "entries", "outside 1..256"),
    (_lut().replace(b"\n3\n", b"\n257\n", 1), "entries", "outside 1..256"),
    (_lut().replace(b"\n3\n", b"\nx\n", 1), "entries", "not an integer"),
    (_lut()[:-1], "payload", "truncated"),
    (_lut() + b"\0", "payload", "unexpected"),
    (_lut().replace(b"\n3\n", b"\n2\n", 1), "payload", "unexpected"),  # a smaller table leaves 6 bytes over
])
def test_refusals_name_field_and_offset(data, field, text):
    with pytest.raises(ptm.PtmError, match=text) as e:
        ptm.parse_ptm(data)
    assert e.value.field == field and e.value.offset is not None


def test_an_index_outside_the_table_is_refused_at_its_byte():
    index = np.zeros((2, 2), np.uint8)
    index[0, 1] = 3  # top row, column 1: stored texel p = 1 * 2 + 1 = 3
    data = _lut(k=3, index=index)
    with pytest.raises(ptm.PtmError, match="index 3, outside the table's 0..2") as e:
        ptm.parse_ptm(data)
    start = data.index(b"\n3\n") + 3 + 18  # after the entry line and the 3 x 6 table bytes
    assert e.value.field == "index" and e.value.offset == start + 3


def test_writers_refuse_what_the_format_cannot_hold(rng):
    p = random_ptm(rng)
    with pytest.raises(ptm.PtmError, match="palettise it first") as e:
        ptm.encode_ptm(p, "PTM_LUT")
    assert e.value.field == "palette"
    with pytest.raises(ptm.PtmError, match="keeps the colour in the table"):
        ptm.encode_ptm(ptm.palettise(p, 4), "PTM_C_LUT")
    with pytest.raises(ptm.PtmError, match="palettise it first"):
        ptm.encode_ptm(random_ptm(rng, kind="RGB"), "PTM_LUT")
    with pytest.raises(ptm.PtmError, match="write PTM_C_LUT") as e:  # an RGB palette of whole texels
        ptm.encode_ptm(ptm.palettise(random_ptm(rng, kind="RGB"), 4, colour_in_table=True), "PTM_LUT")
    assert e.value.field == "palette"


def test_palettise_is_deterministic_nearest_and_sorted(rng):
    p = random_ptm(rng, 20, 30)
    a, b = ptm.palettise(p, 16, seed=3), ptm.palettise(p, 16, seed=3)
    assert a.equal(b)
    pal = a.palette
    assert pal.entries <= 16 and np.array_equal(a.coeffs, pal.table[pal.index]) and np.array_equal(a.rgb, p.rgb)
    # the table is sorted and free of duplicates (np.unique's order)
    assert np.array_equal(pal.table, np.unique(pal.table, axis=0))
    # every texel takes its nearest entry in the scaled coefficient space
    feats = p.coeffs.reshape(-1, 6) * p.scale
    cent = pal.table.astype(np.float64) * p.scale
    d = ((feats[:, None, :] - cent[None, :, :]) ** 2).sum(-1)
    chosen = d[np.arange(d.shape[0]), pal.index.reshape(-1)]
    assert np.all(chosen <= d.min(axis=1) * (1 + 1e-6) + 1e-6)


def test_palettise_is_lossless_with_fewer_distinct_vectors_than_entries(rng):
    vectors = rng.integers(0, 256, (9, 6), dtype=np.uint8)
    colours = rng.integers(0, 256, (9, 3), dtype=np.uint8)
    pick = rng.integers(0, 9, (10, 12))
    p = ptm.Ptm(coeffs=vectors[pick], rgb=colours[pick], scale=np.full(6, 1.5), bias=np.zeros(6, np.int64))
    for in_table in (False, True):
        q = ptm.palettise(p, 16, colour_in_table=in_table)
        assert np.array_equal(q.coeffs, p.coeffs) and np.array_equal(q.rgb, p.rgb)
        rows = np.concatenate([p.coeffs, p.rgb], axis=-1) if in_table else p.coeffs
        assert q.palette.entries == len(np.unique(rows.reshape(-1, rows.shape[-1]), axis=0))


def test_colour_in_table_clusters_colour_too(fitted):
    p = fitted["LRGB"]
    q = ptm.palettise(p, 64, colour_in_table=True)
    assert q.palette.colour_in_table and np.array_equal(q.rgb, q.palette.colour[q.palette.index])
    # more entries, less error (the K-means objective on the same data)
    err = [np.abs(ptm.palettise(p, k).coeffs.astype(int) - p.coeffs).mean() for k in (4, 32, 256)]
    assert err[0] > err[1] > err[2]


def test_palettise_refusals(rng):
    for k in (1, 257, True, 2.5):
        with pytest.raises(ptm.PtmError, match="outside 2..256"):
            ptm.palettise(random_ptm(rng), k)


def test_a_palette_must_agree_with_the_arrays(rng):
    p = ptm.palettise(random_ptm(rng, 4, 5), 6)
    coeffs = p.coeffs.copy()
    coeffs[2, 3, 1] ^= 1
    with pytest.raises(ptm.PtmError, match=r"texel \(row 2, column 3\)") as e:
        ptm.Ptm(coeffs=coeffs, rgb=p.rgb, scale=p.scale, bias=p.bias, palette=p.palette)
    assert e.value.field == "palette"
    # new coefficients drop the palette; scale changes keep it (the bytes are unchanged)
    assert p.replace(coeffs=coeffs).palette is None
    assert p.replace(scale=p.scale * 2).palette is p.palette
    with pytest.raises(ptm.PtmError, match="outside the table"):
        ptm.Palette(table=np.zeros((2, 6), np.uint8), colour=None, index=np.full((2, 2), 2, np.uint8))
    with pytest.raises(ptm.PtmError, match="1..256"):
        ptm.Palette(table=np.zeros((257, 6), np.uint8), colour=None, index=np.zeros((2, 2), np.uint8))


def test_palettising_holds_a_few_copies_of_the_ptm_at_most():
    """Memory: palettising must not hold more than a few copies of the PTM (issue 11); measured on 1024^2
    by tracemalloc's peak over the PTM's own 9 bytes per texel."""
    import tracemalloc

    rng = np.random.default_rng(0)
    n = 1024
    base = random_ptm(rng, 16, 16)
    p = ptm.Ptm(coeffs=np.tile(base.coeffs, (n // 16, n // 16, 1)), rgb=np.tile(base.rgb, (n // 16, n // 16, 1)),
                scale=base.scale, bias=base.bias)
    ptm.palettise(base, 8)  # scikit-learn's import and first call are not the palettising's memory
    tracemalloc.start()
    q = ptm.palettise(p, 64)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert q.palette.entries <= 64
    assert peak < 4 * 9 * n * n, f"peak {peak / 2**20:.0f} MB for a {9 * n * n / 2**20:.0f} MB PTM"


# -- RGB PTMs' palettes (docs/formats.md: line 7 is "K RGB") ------------------------------------------------

def _rgb_palette_file(table, index_topdown, fmt="PTM_FORMAT_PTM_LUT"):
    """docs/formats.md byte by byte for an RGB PTM: "K RGB", then the K entries (LUT: a0..a5; C_LUT: R's a0..a5,
    G's, B's), then per texel p = yf w + x (yf = 0 the bottom row) its R, G, B channels' indices (LUT) or its one
    index (C_LUT)."""
    h, w = index_topdown.shape[:2]
    k = table.shape[0]
    out = bytearray(HEAD.format(fmt=fmt, w=w, h=h, k=f"{k} RGB").encode())
    for e in range(k):
        out += bytes(int(v) for v in table[e].reshape(-1))
    for yf in range(h):
        for x in range(w):
            out += bytes(int(v) for v in np.atleast_1d(index_topdown[h - 1 - yf, x]))
    return bytes(out)


def test_rgb_lut_layout_by_hand(rng):
    table = rng.integers(0, 256, (5, 6), dtype=np.uint8)
    index = rng.integers(0, 5, (3, 4, 3), dtype=np.uint8)
    data = _rgb_palette_file(table, index)
    p = ptm.parse_ptm(data)
    assert p.kind == "RGB" and p.rgb is None and p.palette.kind == "RGB" and not p.palette.colour_in_table
    assert np.array_equal(p.coeffs, table[index])  # (3, 4, 3, 6): channel c of texel (y, x) is table[index[y, x, c]]
    assert p.coeffs[1, 2, 1].tolist() == table[index[1, 2, 1]].tolist()
    assert ptm.encode_ptm(p, "PTM_LUT") == data
    names = [n for n, _, _ in ptm._ptmfile._parse_header(data).layout()]
    assert names == ["palette: 5 entries of a0..a5 (6 bytes each)", "R, G, B channels' indices (3 bytes/texel)"]
    # written as RGB it is its expansion
    r = ptm.parse_ptm(ptm.encode_ptm(p, "RGB"))
    assert r.palette is None and np.array_equal(r.coeffs, p.coeffs)


def test_rgb_c_lut_layout_by_hand(rng):
    table = rng.integers(0, 256, (7, 3, 6), dtype=np.uint8)
    index = rng.integers(0, 7, (2, 5), dtype=np.uint8)
    data = _rgb_palette_file(table, index, "PTM_FORMAT_PTM_C_LUT")
    p = ptm.parse_ptm(data)
    assert p.kind == "RGB" and p.palette.colour_in_table and p.palette.table.shape == (7, 3, 6)
    assert np.array_equal(p.coeffs, table[index])
    assert p.coeffs[0, 3, 2].tolist() == table[index[0, 3], 2].tolist()  # B's polynomial of the texel's entry
    assert ptm.encode_ptm(p, "PTM_C_LUT") == data
    assert [b for _, _, b in ptm._ptmfile._parse_header(data).layout()] == [7 * 18, 10]


@pytest.mark.parametrize("version", ptm.VERSIONS)
@pytest.mark.parametrize("fmt, in_table", [("PTM_LUT", False), ("PTM_C_LUT", True)])
def test_rgb_round_trip_every_version(rng, tmp_path, fmt, in_table, version):
    p = ptm.palettise(random_ptm(rng, 6, 9, kind="RGB"), 12, colour_in_table=in_table)
    path = tmp_path / "x.ptm"
    ptm.write_ptm(p, path, fmt, version)
    q = ptm.read_ptm(path)
    assert q.equal(p) and q.kind == "RGB" and q.version == version
    assert ptm.read_ptm_header(path).kind == "RGB"
    assert ptm.encode_ptm(q, fmt, version) == path.read_bytes()


def test_rgb_refusals_name_field_and_offset():
    table = np.zeros((3, 6), np.uint8)
    index = np.zeros((2, 2, 3), np.uint8)
    index[0, 1, 2] = 3  # top row, column 1, channel B: stored texel p = 3, byte 3 p + 2
    data = _rgb_palette_file(table, index)
    with pytest.raises(ptm.PtmError, match="channel B\\) has index 3, outside the table's 0..2") as e:
        ptm.parse_ptm(data)
    start = data.index(b"\n3 RGB\n") + 7 + 18
    assert e.value.field == "index" and e.value.offset == start + 3 * 3 + 2
    with pytest.raises(ptm.PtmError, match="'K RGB'") as e:
        ptm.parse_ptm(data.replace(b"\n3 RGB\n", b"\n3 RGBA\n"))
    assert e.value.field == "entries"
    with pytest.raises(ptm.PtmError, match="truncated") as e:
        ptm.parse_ptm(data[:-1])
    assert e.value.field == "payload"
    # an LRGB reading of the same bytes is a different size: refused, never misread
    with pytest.raises(ptm.PtmError, match="payload|truncated|unexpected"):
        ptm.parse_ptm(data.replace(b"\n3 RGB\n", b"\n3\n"))


def test_an_rgb_palette_must_fit_its_ptm(rng):
    lrgb = ptm.palettise(random_ptm(rng, 4, 5), 6)
    rgb = ptm.palettise(random_ptm(rng, 4, 5, kind="RGB"), 6)
    with pytest.raises(ptm.PtmError, match="an RGB PTM's and this PTM is LRGB") as e:
        ptm.Ptm(coeffs=lrgb.coeffs, rgb=lrgb.rgb, scale=lrgb.scale, bias=lrgb.bias, palette=rgb.palette)
    assert e.value.field == "palette"
    coeffs = rgb.coeffs.copy()
    coeffs[1, 2, 2, 0] ^= 1
    with pytest.raises(ptm.PtmError, match=r"texel \(row 1, column 2\)"):
        ptm.Ptm(coeffs=coeffs, rgb=None, scale=rgb.scale, bias=rgb.bias, palette=rgb.palette)
    with pytest.raises(ptm.PtmError, match="channel G"):
        index = np.zeros((2, 2, 3), np.uint8)
        index[1, 0, 1] = 2
        ptm.Palette(table=np.zeros((2, 6), np.uint8), colour=None, index=index)
    with pytest.raises(ptm.PtmError, match="beside a \\(K, 6\\) table"):  # whole-texel entries carry no colour
        ptm.Palette(table=np.zeros((2, 3, 6), np.uint8), colour=np.zeros((2, 3), np.uint8),
                    index=np.zeros((2, 2), np.uint8))
    with pytest.raises(ptm.PtmError, match="must be uint8 \\(H, W\\)"):  # whole-texel entries: one index
        ptm.Palette(table=np.zeros((2, 3, 6), np.uint8), colour=None, index=np.zeros((2, 2, 3), np.uint8))
    with pytest.raises(ptm.PtmError, match="no colour table") as e:
        rgb.palette.rgb()


@pytest.mark.parametrize("in_table", [False, True])
def test_rgb_palettise_is_deterministic_and_nearest(rng, in_table):
    p = random_ptm(rng, 20, 30, kind="RGB")
    a, b = ptm.palettise(p, 16, in_table, seed=3), ptm.palettise(p, 16, in_table, seed=3)
    assert a.equal(b) and a.kind == "RGB"
    pal = a.palette
    assert pal.entries <= 16 and np.array_equal(a.coeffs, pal.table[pal.index])
    assert np.array_equal(pal.polynomials, pal.table.reshape(-1, 6))
    # every vector (a channel's polynomial, or a texel's three) takes its nearest entry, scaled as for LRGB
    d_vec = 18 if in_table else 6
    feats = p.coeffs.reshape(-1, d_vec) * np.tile(p.scale, d_vec // 6)
    cent = pal.table.reshape(pal.entries, -1).astype(np.float64) * np.tile(p.scale, d_vec // 6)
    d = ((feats[:, None, :] - cent[None, :, :]) ** 2).sum(-1)
    chosen = d[np.arange(d.shape[0]), pal.index.reshape(-1)]
    assert np.all(chosen <= d.min(axis=1) * (1 + 1e-6) + 1e-6)


def test_rgb_palettise_is_lossless_with_fewer_distinct_polynomials_than_entries(rng):
    polys = rng.integers(0, 256, (7, 6), dtype=np.uint8)
    pick = rng.integers(0, 7, (10, 12, 3))
    p = ptm.Ptm(coeffs=polys[pick], rgb=None, scale=np.full(6, 1.5), bias=np.zeros(6, np.int64))
    q = ptm.palettise(p, 8)
    assert np.array_equal(q.coeffs, p.coeffs) and q.palette.entries == len(np.unique(pick))
    texels = polys[pick[:3, :3]]  # nine texels, at most nine distinct three-polynomial entries
    p9 = ptm.Ptm(coeffs=texels, rgb=None, scale=np.full(6, 1.5), bias=np.zeros(6, np.int64))
    q9 = ptm.palettise(p9, 16, colour_in_table=True)
    assert np.array_equal(q9.coeffs, p9.coeffs) and q9.palette.table.shape[1:] == (3, 6)
