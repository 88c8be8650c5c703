"""Reading and writing HP `.ptm` files.

Follows ``shared/notes/ptm-file-format.md`` (HPL-2001-104 v1.2 as real files
and open readers have it). Payload rows are stored bottom-up; the flip to
ptmsim's top-down arrays happens here and nowhere else.
"""

from __future__ import annotations

import dataclasses
import io
import re
from pathlib import Path

import numpy as np

from ._atomic import atomic_write_bytes, check_output
from ._container import N_COEFFS, Ptm
from ._errors import PtmError

__all__ = [
    "VERSIONS",
    "READABLE_FORMATS",
    "WRITABLE_FORMATS",
    "PtmHeader",
    "JpegHeader",
    "read_ptm",
    "parse_ptm",
    "max_texels",
    "DEFAULT_MAX_TEXELS",
    "read_ptm_header",
    "write_ptm",
    "encode_ptm",
    "canonical_format",
]

VERSIONS = ("PTM_1.0", "PTM_1.1", "PTM_1.2")
LRGB = "PTM_FORMAT_LRGB"
RGB = "PTM_FORMAT_RGB"
JPEG_LRGB = "PTM_FORMAT_JPEG_LRGB"
JPEG_RGB = "PTM_FORMAT_JPEG_RGB"
#: The JPEG formats' structure (plane order, reference planes, side information) with JPEG-LS
#: streams (CharLS through imagecodecs); the compression parameter line holds NEAR, the largest
#: error JPEG-LS allows per byte (0: lossless). docs/formats.md.
JPEGLS_LRGB = "PTM_FORMAT_JPEGLS_LRGB"
JPEGLS_RGB = "PTM_FORMAT_JPEGLS_RGB"
#: One polynomial and no colour. Its layout is ptmsim's reading of the note (no public reader or
#: sample): a0..a5 per texel, rows bottom-up, the LRGB 1.2 coefficient block alone (docs/formats.md).
#: In memory it is an LRGB PTM with white colour (255, 255, 255), so every engine renders L itself.
LUM = "PTM_FORMAT_LUM"
#: Palettes (ptm.palettise). The note names them without a byte layout; ptmsim's (docs/formats.md):
#: a seventh header line holding the entry count K (1..256), then the table (K entries of a0..a5,
#: with C_LUT also R, G, B), then one index byte per texel (rows bottom-up), then for PTM_LUT the
#: LRGB 1.2 colour block. An RGB PTM's palette says ``K RGB``: its LUT table holds polynomials and
#: each texel three indices (R, G, B), its C_LUT table whole texels (R, G, B's a0..a5) and each
#: texel one index.
PTM_LUT = "PTM_FORMAT_PTM_LUT"
PTM_C_LUT = "PTM_FORMAT_PTM_C_LUT"
_PALETTES = (PTM_LUT, PTM_C_LUT)
READABLE_FORMATS = (LRGB, RGB, LUM, PTM_LUT, PTM_C_LUT, JPEG_LRGB, JPEG_RGB, JPEGLS_LRGB, JPEGLS_RGB)
WRITABLE_FORMATS = READABLE_FORMATS
_PLANES = {JPEG_LRGB: 9, JPEG_RGB: 18, JPEGLS_LRGB: 9, JPEGLS_RGB: 18}
_JPEGLS = (JPEGLS_LRGB, JPEGLS_RGB)
# Guards against absurd headers before any payload is touched.
_MAX_DIM = 1 << 20
_MAX_HEADER_LINE = 1 << 16
#: Header lines a reader looks at before it trusts the file's size (a JPEG header is nine lines).
_MAX_HEADER_BYTES = 16 * _MAX_HEADER_LINE
#: Digits an integer field may have: every field fits 64 bits (Python's int() itself stops at 4300).
_MAX_INT_DIGITS = 19
#: The largest PTM read by default, in texels (width x height): 2^27, 134 million texels, a 1.2 GB
#: LRGB or 2.4 GB RGB PTM in memory. `read_ptm(max_texels=...)`, `ptmsim --max-texels N` or the
#: environment variable PTMSIM_MAX_TEXELS raise it.
DEFAULT_MAX_TEXELS = 1 << 27
_INT_RE = re.compile(r"^[+-]?[0-9]+$")
_FLOAT_RE = re.compile(r"^[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?$")


@dataclasses.dataclass(frozen=True)
class JpegHeader:
    """The eight extra header lines of the JPEG formats (one entry per plane)."""

    quality: int
    transforms: tuple[int, ...]
    motion_x: tuple[int, ...]
    motion_y: tuple[int, ...]
    order: tuple[int, ...]
    refs: tuple[int, ...]
    sizes: tuple[int, ...]
    side_sizes: tuple[int, ...]


@dataclasses.dataclass(frozen=True)
class PtmHeader:
    """Everything before the payload, plus where the payload's parts lie."""

    version: str
    format: str
    width: int
    height: int
    scale: tuple[float, ...]
    bias: tuple[int, ...]
    payload_offset: int
    file_size: int
    jpeg: JpegHeader | None = None
    #: The palette formats' table size K.
    entries: int | None = None
    #: A palette format holding an RGB PTM (line 7 ``K RGB``).
    palette_rgb: bool = False

    @property
    def kind(self) -> str:
        return "RGB" if self.format in (RGB, JPEG_RGB, JPEGLS_RGB) or self.palette_rgb else "LRGB"

    def layout(self) -> list[tuple[str, int, int]]:
        """(part name, byte offset, byte length) for every part of the payload."""
        h, w, off = self.height, self.width, self.payload_offset
        n = w * h
        if self.format == LRGB and self.version == "PTM_1.2":
            return [("coefficients a0..a5 (6 bytes/texel)", off, 6 * n), ("R,G,B (3 bytes/texel)", off + 6 * n, 3 * n)]
        if self.format == LUM:
            return [("coefficients a0..a5 (6 bytes/texel), no colour", off, 6 * n)]
        if self.format in _PALETTES:
            k, per = self.entries, _entry_bytes(self.format, self.palette_rgb)
            what = {6: "a0..a5", 9: "a0..a5,R,G,B", 18: "R, G, B's a0..a5"}[per]
            parts = [(f"palette: {k} entries of {what} ({per} bytes each)", off, per * k)]
            if self.palette_rgb and self.format == PTM_LUT:
                return parts + [("R, G, B channels' indices (3 bytes/texel)", off + per * k, 3 * n)]
            parts.append(("index (1 byte/texel)", off + per * k, n))
            if self.format == PTM_LUT:
                parts.append(("R,G,B (3 bytes/texel)", off + per * k + n, 3 * n))
            return parts
        if self.format == LRGB:
            return [("a0..a5,R,G,B interleaved (9 bytes/texel)", off, 9 * n)]
        if self.format == RGB:
            return [(f"{c} coefficients a0..a5 (6 bytes/texel)", off + i * 6 * n, 6 * n) for i, c in enumerate("RGB")]
        parts = []
        names = _plane_names(self.format)
        for k, name in enumerate(names):
            parts.append((f"plane {k} {name} {'JPEG-LS' if self.format in _JPEGLS else 'JPEG'}", off,
                          self.jpeg.sizes[k]))
            off += self.jpeg.sizes[k]
            if self.jpeg.side_sizes[k]:
                parts.append((f"plane {k} {name} side records", off, self.jpeg.side_sizes[k]))
            off += self.jpeg.side_sizes[k]
        return parts


def _plane_names(fmt: str) -> list[str]:
    coeffs = [f"a{i}" for i in range(N_COEFFS)]
    if fmt in (JPEG_LRGB, JPEGLS_LRGB):
        return coeffs + ["R", "G", "B"]
    return [f"{c}.{a}" for c in "RGB" for a in coeffs]


def canonical_format(name: str) -> str:
    """Accept ``LRGB`` or ``PTM_FORMAT_LRGB`` (any case); return the file's spelling."""
    upper = str(name).upper()
    full = upper if upper.startswith("PTM_FORMAT_") else f"PTM_FORMAT_{upper}"
    if full in READABLE_FORMATS:
        return full
    raise PtmError(f"unknown format {name!r}; choose one of {', '.join(READABLE_FORMATS)}", field="format")


# ---------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------
class _Lines:
    """Header lines of a byte string, consuming exactly one newline per line."""

    def __init__(self, data: bytes) -> None:
        self.data = data
        self.pos = 0
        self.lineno = 0

    def next(self, field: str) -> tuple[list[str], int]:
        start = self.pos
        end = self.data.find(b"\n", start, start + _MAX_HEADER_LINE)
        self.lineno += 1
        if end < 0:
            raise PtmError("header ends before this line is complete (truncated file?)",
                           field=field, offset=start, line=self.lineno)
        raw = self.data[start:end]
        self.pos = end + 1
        try:
            text = raw.decode("ascii")
        except UnicodeDecodeError:
            raise PtmError("header line is not ASCII text", field=field, offset=start, line=self.lineno) from None
        # The note allows one optional space before each newline and CRLF endings.
        return text.split(), start


def _parse_ints(tokens, count, field, offset, line) -> tuple[int, ...]:
    if len(tokens) != count:
        raise PtmError(f"expected {count} integer(s), found {len(tokens)} token(s): {' '.join(tokens)[:80]!r}",
                       field=field, offset=offset, line=line)
    out = []
    for t in tokens:
        if len(t.lstrip("+-")) > _MAX_INT_DIGITS:
            raise PtmError(f"{t[:20]}... has {len(t.lstrip('+-'))} digits; this field's values fit 64 bits",
                           field=field, offset=offset, line=line)
        if _INT_RE.match(t):
            out.append(int(t))
        elif _FLOAT_RE.match(t) and float(t).is_integer():
            out.append(int(float(t)))  # some writers print integral biases as floats
        else:
            raise PtmError(f"{t[:40]!r} is not an integer", field=field, offset=offset, line=line)
    return tuple(out)


def _parse_floats(tokens, count, field, offset, line) -> tuple[float, ...]:
    if len(tokens) != count:
        raise PtmError(f"expected {count} numbers, found {len(tokens)} token(s)", field=field, offset=offset, line=line)
    out = []
    for t in tokens:
        if not _FLOAT_RE.match(t):
            raise PtmError(f"{t[:40]!r} is not a finite number", field=field, offset=offset, line=line)
        v = float(t)
        if not np.isfinite(v):
            raise PtmError(f"{t[:40]!r} is not finite", field=field, offset=offset, line=line)
        out.append(v)
    return tuple(out)


def max_texels() -> int:
    """The texel limit in force: PTMSIM_MAX_TEXELS, else `DEFAULT_MAX_TEXELS`."""
    import os

    v = os.environ.get("PTMSIM_MAX_TEXELS")
    if v is None:
        return DEFAULT_MAX_TEXELS
    # refused as --max-texels refuses it: a typo is never a silent default
    if not (v.isascii() and v.isdigit() and 0 < len(v) <= 13 and 1 <= int(v) <= 1 << 40):
        raise PtmError(f"{v[:30]!r} is not an integer in 1..{1 << 40}", field="PTMSIM_MAX_TEXELS")
    return int(v)


def _parse_header(data: bytes, file_size: int | None = None, limit: int | None = None) -> PtmHeader:
    lines = _Lines(data)
    toks, off = lines.next("version")
    if len(toks) != 1 or toks[0] not in VERSIONS:
        raise PtmError(f"expected one of {', '.join(VERSIONS)}, found {' '.join(toks)[:40]!r}",
                       field="version", offset=off, line=lines.lineno)
    version = toks[0]
    toks, off = lines.next("format")
    if len(toks) != 1:
        raise PtmError(f"expected one format name, found {len(toks)} tokens", field="format", offset=off, line=lines.lineno)
    fmt = toks[0]
    if fmt not in READABLE_FORMATS:
        raise PtmError(f"unknown format {fmt[:40]!r}", field="format", offset=off, line=lines.lineno)

    toks, off = lines.next("width")
    if len(toks) == 2:  # the note allows "w h" on one line
        width, height = _parse_ints(toks, 2, "width height", off, lines.lineno)
    else:
        (width,) = _parse_ints(toks, 1, "width", off, lines.lineno)
        toks, off2 = lines.next("height")
        (height,) = _parse_ints(toks, 1, "height", off2, lines.lineno)
    for name, v in (("width", width), ("height", height)):
        if not 1 <= v <= _MAX_DIM:
            raise PtmError(f"{v} is outside the allowed range 1..{_MAX_DIM}", field=name, offset=off)
    limit = max_texels() if limit is None else limit
    if width * height > limit:
        raise PtmError(f"{width}x{height} = {width * height} texels is above the limit of {limit} (a guard against "
                       "files that claim more than memory holds); raise it with --max-texels N or PTMSIM_MAX_TEXELS",
                       field="width height", offset=off)

    toks, off = lines.next("scale")
    if len(toks) == 2 * N_COEFFS:  # some writers put scales and biases on one line
        scale = _parse_floats(toks[:N_COEFFS], N_COEFFS, "scale", off, lines.lineno)
        bias = _parse_ints(toks[N_COEFFS:], N_COEFFS, "bias", off, lines.lineno)
    else:
        scale = _parse_floats(toks, N_COEFFS, "scale", off, lines.lineno)
        toks, off = lines.next("bias")
        bias = _parse_ints(toks, N_COEFFS, "bias", off, lines.lineno)
    if any(abs(b) > 2**31 - 1 for b in bias):
        raise PtmError(f"values must fit in 32 bits, got {list(bias)}", field="bias", offset=off, line=lines.lineno)

    jpeg = entries = None
    palette_rgb = False
    if fmt in _PALETTES:
        toks, off = lines.next("entries")
        if len(toks) == 2 and toks[1] == "RGB":  # an RGB PTM's palette says so
            toks.pop()
            palette_rgb = True
        elif len(toks) == 2:
            raise PtmError(f"expected the entry count K, or 'K RGB' for an RGB PTM's palette; found "
                           f"{' '.join(toks)[:80]!r}", field="entries", offset=off, line=lines.lineno)
        (entries,) = _parse_ints(toks, 1, "entries", off, lines.lineno)
        if not 1 <= entries <= 256:
            raise PtmError(f"{entries} palette entries is outside 1..256 (an index is one byte)", field="entries",
                           offset=off, line=lines.lineno)
    if fmt in _PLANES:
        n = _PLANES[fmt]
        fields = {}
        toks, off = lines.next("compression parameter")
        (fields["quality"],) = _parse_ints(toks, 1, "compression parameter", off, lines.lineno)
        for name in ("transforms", "motion_x", "motion_y", "order", "refs", "sizes", "side_sizes"):
            label = name.replace("_", " ")
            toks, off = lines.next(label)
            fields[name] = _parse_ints(toks, n, label, off, lines.lineno)
            fields[name + "_offset"] = (off, lines.lineno)
        jpeg = _check_jpeg_header(fields, n)

    header = PtmHeader(version=version, format=fmt, width=width, height=height, scale=scale, bias=bias,
                       payload_offset=lines.pos, file_size=len(data) if file_size is None else file_size, jpeg=jpeg,
                       entries=entries, palette_rgb=palette_rgb)
    _check_payload_size(header)
    return header


def _check_jpeg_header(f: dict, n: int) -> JpegHeader:
    def err(name, msg):
        off, line = f[name + "_offset"]
        return PtmError(msg, field=name.replace("_", " "), offset=off, line=line)

    for k, t in enumerate(f["transforms"]):
        if t == 2:
            raise err("transforms", f"plane {k} uses motion compensation (transform 2), which no public decoder "
                                    "implements; refusing rather than decoding it wrongly")
        if t not in (0, 1):
            raise err("transforms", f"plane {k} has transform {t}; allowed: 0 (none), 1 (inversion), 2 (motion)")
    for name in ("motion_x", "motion_y"):
        for k, v in enumerate(f[name]):
            if v != 0:
                raise err(name, f"plane {k} has a non-zero motion vector ({v}); motion compensation is not supported")
    order = f["order"]
    if sorted(order) != list(range(n)):
        raise err("order", f"must be a permutation of 0..{n - 1}, got {list(order)}")
    for k, r in enumerate(f["refs"]):
        if r == -1:
            continue
        if not 0 <= r < n or r == k:
            raise err("refs", f"plane {k} refers to plane {r}; allowed: -1 or another plane 0..{n - 1}")
        if order[r] >= order[k]:
            raise err("refs", f"plane {k} refers to plane {r}, which is decoded after it (order {order[r]} >= {order[k]})")
    for k, s in enumerate(f["sizes"]):
        if s <= 0:
            raise err("sizes", f"plane {k} has compressed size {s}; it must be positive")
    for k, s in enumerate(f["side_sizes"]):
        if s < 0 or s % 5:
            raise err("side_sizes", f"plane {k} has side-information size {s}; it must be a non-negative multiple of 5")
    return JpegHeader(**{k: v for k, v in f.items() if not k.endswith("_offset")})


def _entry_bytes(fmt: str, rgb: bool = False) -> int:
    """Bytes per palette entry: a0..a5, and R, G, B in an LRGB C_LUT table; an RGB C_LUT entry holds the three
    channels' a0..a5."""
    if fmt != PTM_C_LUT:
        return 6
    return 18 if rgb else 9


def _raw_payload_bytes(hd: "PtmHeader") -> int:
    n = hd.width * hd.height
    if hd.format in _PALETTES:
        table = _entry_bytes(hd.format, hd.palette_rgb) * hd.entries
        if hd.palette_rgb:
            return table + (3 * n if hd.format == PTM_LUT else n)  # three indices per texel, or one
        return table + n + (3 * n if hd.format == PTM_LUT else 0)
    return {LRGB: 9, LUM: 6}.get(hd.format, 18) * n


def _check_payload_size(hd: PtmHeader) -> None:
    """Refuse, before allocating, a payload the file cannot hold."""
    have = hd.file_size - hd.payload_offset
    if hd.jpeg is None:
        need = _raw_payload_bytes(hd)
        if have < need:
            raise PtmError(f"payload truncated: {hd.width}x{hd.height} {hd.format} needs {need} bytes after the "
                           f"header, the file has {have}", field="payload", offset=hd.file_size)
        if have > need:
            raise PtmError(f"{have - need} unexpected bytes after the {need}-byte payload",
                           field="payload", offset=hd.payload_offset + need)
        return
    total = hd.payload_offset + sum(hd.jpeg.sizes) + sum(hd.jpeg.side_sizes)
    if total != hd.file_size:
        raise PtmError(f"header length {hd.payload_offset} + compressed sizes {sum(hd.jpeg.sizes)} + side sizes "
                       f"{sum(hd.jpeg.side_sizes)} = {total} bytes, but the file has {hd.file_size}",
                       field="sizes", offset=min(total, hd.file_size))
    # A baseline JPEG spends at least two bits (DC difference and end of block)
    # on every 8x8 block, so a stream shorter than that cannot hold the plane.
    # JPEG-LS codes a constant plane in run mode in a few bytes: only its markers
    # (SOI, SOF55, SOS, EOI) bound it, each stream's header is checked when decoded.
    min_stream = (-(-((-(-hd.width // 8)) * (-(-hd.height // 8)) * 2) // 8) if hd.format not in _JPEGLS
                  else _MIN_JPEGLS_STREAM)
    off = hd.payload_offset
    for k, s in enumerate(hd.jpeg.sizes):
        if s < min_stream:
            raise PtmError(f"plane {k}: a {s}-byte stream cannot hold a {hd.width}x{hd.height} plane "
                           f"(at least {min_stream} bytes)", field="sizes", offset=off)
        off += s + hd.jpeg.side_sizes[k]


def read_ptm_header(path: str | Path, max_texels: int | None = None) -> PtmHeader:
    """Parse and check only the header of a `.ptm` file (and that the file's size is what it says)."""
    return _read_file(path, max_texels, whole=False)[0]


def read_ptm(path: str | Path, max_texels: int | None = None) -> Ptm:
    """Read a `.ptm` file into a top-down `Ptm`; any malformation raises `PtmError`. PTMs above
    ``max_texels`` (default `max_texels()`) are refused before anything is decoded."""
    hd, data = _read_file(path, max_texels, whole=True)
    try:
        return parse_ptm(data, hd)
    except PtmError as e:
        raise e.with_file(str(path)) from None


def _read_file(path, limit: int | None, whole: bool) -> tuple[PtmHeader, bytes | None]:
    """The header, checked against the file's size, and (``whole``) the file's bytes: a file that is
    not a regular file, or whose size its header does not account for, is refused before it is read."""
    import os

    from ._files import open_regular

    try:
        with open_regular(path, "a .ptm file") as f:
            st = os.fstat(f.fileno())
            head = f.read(min(st.st_size, _MAX_HEADER_BYTES))
            try:
                hd = _parse_header(head, st.st_size, limit)
            except PtmError as e:
                raise e.with_file(str(path)) from None
            if not whole:
                return hd, None
            f.seek(0)
            data = f.read(st.st_size + 1)
    except OSError as e:
        raise PtmError(f"cannot read: {e.strerror or e}", file=str(path)) from None
    if len(data) != st.st_size:
        raise PtmError(f"changed while being read ({st.st_size} bytes, then {len(data)})", file=str(path))
    return hd, data


def parse_ptm(data: bytes, header: PtmHeader | None = None, max_texels: int | None = None) -> Ptm:
    """Decode the bytes of a `.ptm` file."""
    hd = header if header is not None else _parse_header(data, None, max_texels)
    w, h, off = hd.width, hd.height, hd.payload_offset
    payload = np.frombuffer(data, dtype=np.uint8, offset=off)
    n = w * h
    if hd.format == LRGB and hd.version == "PTM_1.2":
        coeffs = payload[: 6 * n].reshape(h, w, 6)[::-1]
        rgb = payload[6 * n: 9 * n].reshape(h, w, 3)[::-1]
    elif hd.format == LUM:  # one polynomial: white colour, so that L itself is the image
        coeffs = payload[: 6 * n].reshape(h, w, 6)[::-1]
        rgb = np.full((h, w, 3), 255, np.uint8)
    elif hd.format == LRGB:  # 1.0 / 1.1: a0..a5, R, G, B interleaved per texel
        texels = payload[: 9 * n].reshape(h, w, 9)[::-1]
        coeffs, rgb = texels[..., :6], texels[..., 6:]
    elif hd.format == RGB:
        coeffs = payload[: 18 * n].reshape(3, h, w, 6)[:, ::-1].transpose(1, 2, 0, 3)
        rgb = None
    elif hd.format in _PALETTES:
        return _parse_palette(payload, hd)
    else:
        coeffs, rgb = _decode_jpeg_planes(data, hd)  # the final arrays, filled plane by plane
    return Ptm(
        coeffs=np.ascontiguousarray(coeffs),
        rgb=None if rgb is None else np.ascontiguousarray(rgb),
        scale=np.array(hd.scale),
        bias=np.array(hd.bias, dtype=np.int64),
        format=hd.format,
        version=hd.version,
    )


def _parse_palette(payload: np.ndarray, hd: PtmHeader) -> Ptm:
    from ._palette import Palette

    rgb_ptm = hd.palette_rgb
    w, h, n, k = hd.width, hd.height, hd.width * hd.height, hd.entries
    per = _entry_bytes(hd.format, rgb_ptm)
    entries = payload[: per * k].reshape(k, per)
    per_texel = 3 if rgb_ptm and hd.format == PTM_LUT else 1  # an RGB LUT texel has an index per channel
    stored = payload[per * k: per * k + per_texel * n]
    bad = np.flatnonzero(stored >= k)
    if bad.size:
        b = int(bad[0])
        p, c = divmod(b, per_texel)
        channel = f", channel {'RGB'[c]}" if per_texel == 3 else ""
        raise PtmError(f"texel {p} (stored order, row {p // w} from the bottom, column {p % w}{channel}) has index "
                       f"{int(stored[b])}, outside the table's 0..{k - 1}", field="index",
                       offset=hd.payload_offset + per * k + b)
    if rgb_ptm:
        shape = (h, w, 3) if per_texel == 3 else (h, w)
        table = entries.reshape(k, 6) if hd.format == PTM_LUT else entries.reshape(k, 3, 6)
        pal = Palette(table=np.ascontiguousarray(table), colour=None,
                      index=np.ascontiguousarray(stored.reshape(shape)[::-1]))
        return Ptm(coeffs=pal.coeffs(), rgb=None, scale=np.array(hd.scale), bias=np.array(hd.bias, dtype=np.int64),
                   format=hd.format, version=hd.version, palette=pal)
    index = np.ascontiguousarray(stored.reshape(h, w)[::-1])
    colour = np.ascontiguousarray(entries[:, 6:]) if per == 9 else None
    pal = Palette(table=np.ascontiguousarray(entries[:, :6]), colour=colour, index=index)
    if colour is None:
        rgb = np.ascontiguousarray(payload[per * k + n: per * k + 4 * n].reshape(h, w, 3)[::-1])
    else:
        rgb = pal.rgb()
    return Ptm(coeffs=pal.coeffs(), rgb=rgb, scale=np.array(hd.scale), bias=np.array(hd.bias, dtype=np.int64),
               format=hd.format, version=hd.version, palette=pal)


#: Pillow warnings a plane may raise while decoding, judged one by one. Harmless: an MPF (APP2)
#: segment some cameras' encoders add, which Pillow reads as a malformed MPO; and Pillow's own
#: pixel-count guard, which ptmsim replaces by its texel limit (checked before any decoding).
_HARMLESS_WARNINGS = ("malformed mpo", "decompressionbomb", "exceeds limit")


_BAND_ROWS = 256  # rows copied out of the decoder at a time


def _decode_jpeg_stream(stream: bytes, w: int, h: int, k: int, offset: int, dst: np.ndarray) -> None:
    """Decode one plane's JPEG stream into ``dst`` (h, w), flipping its stored bottom-up rows to
    top-down. Copied out of the decoder a band of rows at a time: Pillow's ``tobytes`` of a whole
    plane would hold it twice."""
    import warnings

    from PIL import Image

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        saved = Image.MAX_IMAGE_PIXELS
        try:
            Image.MAX_IMAGE_PIXELS = None  # the texel limit was checked from the header
            with Image.open(io.BytesIO(stream), formats=["JPEG"]) as im:
                # Checked from the stream's own header, before any pixel is decoded.
                if im.size != (w, h) or im.mode != "L":
                    raise PtmError(f"plane {k}: JPEG stream is {im.mode} {im.size[0]}x{im.size[1]}, "
                                   f"expected one-component (L) {w}x{h}", field="plane", offset=offset)
                im.load()
                for y0 in range(0, h, _BAND_ROWS):
                    y1 = min(h, y0 + _BAND_ROWS)
                    band = np.frombuffer(im.crop((0, y0, w, y1)).tobytes(), dtype=np.uint8).reshape(y1 - y0, w)
                    dst[h - y1: h - y0] = band[::-1]
        except PtmError:
            raise
        except Exception as e:  # Pillow reports corrupt streams with many exception types
            raise PtmError(f"plane {k}: JPEG stream does not decode ({type(e).__name__}: {e})",
                           field="plane", offset=offset) from None
        finally:
            Image.MAX_IMAGE_PIXELS = saved
    for wmsg in caught:
        text = f"{wmsg.category.__name__}: {wmsg.message}"
        if not any(h in text.lower() for h in _HARMLESS_WARNINGS):
            raise PtmError(f"plane {k}: the JPEG decoder warned ({text}); refusing a plane it may have "
                           "decoded wrongly", field="plane", offset=offset)


#: JPEG-LS's NEAR parameter: 0 (lossless) up to this (the report's study stops far below it).
_MAX_NEAR = 32
#: The shortest JPEG-LS stream: SOI (2) + SOF55 (13) + SOS (10) + EOI (2) bytes.
_MIN_JPEGLS_STREAM = 27


def _jpegls_frame(stream: bytes) -> tuple[int, int, int, int] | None:
    """(precision, height, width, components) from a JPEG-LS stream's SOF55 segment, read by walking
    its marker segments from SOI (so that nothing is decoded before the size is known), or None."""
    if stream[:2] != b"\xff\xd8":
        return None
    i = 2
    while i + 4 <= len(stream):
        if stream[i] != 0xFF:
            return None
        marker = stream[i + 1]
        if marker == 0xFF:  # fill byte
            i += 1
            continue
        length = int.from_bytes(stream[i + 2:i + 4], "big")
        if marker == 0xF7:
            seg = stream[i + 4:i + 2 + length]
            if len(seg) < 6:
                return None
            return seg[0], int.from_bytes(seg[1:3], "big"), int.from_bytes(seg[3:5], "big"), seg[5]
        if marker in (0xDA, 0xD9) or length < 2:  # a scan or the end before any frame header
            return None
        i += 2 + length
    return None


def _decode_jpegls_stream(stream: bytes, w: int, h: int, k: int, offset: int, dst: np.ndarray) -> None:
    """Decode one plane's JPEG-LS stream into ``dst`` (h, w), rows flipped to top-down; its frame
    header (8 bits, one component, the PTM's size) and its end-of-image marker are checked before
    anything is decoded."""
    frame = _jpegls_frame(bytes(stream[:4096]))
    if frame != (8, h, w, 1):
        what = "has no JPEG-LS frame header" if frame is None else (
            f"is {frame[3]}-component {frame[0]}-bit {frame[2]}x{frame[1]}")
        raise PtmError(f"plane {k}: the JPEG-LS stream {what}; expected one 8-bit component of {w}x{h}",
                       field="plane", offset=offset)
    if bytes(stream[-2:]) != b"\xff\xd9":  # CharLS spends seconds reading past a cut stream's end
        raise PtmError(f"plane {k}: the JPEG-LS stream does not end with its end-of-image marker (FF D9): it is "
                       "truncated", field="plane", offset=offset)
    import imagecodecs

    try:
        plane = imagecodecs.jpegls_decode(stream)
    except Exception as e:  # CharLS reports corrupt streams as its own error types
        raise PtmError(f"plane {k}: JPEG-LS stream does not decode ({type(e).__name__}: {e})",
                       field="plane", offset=offset) from None
    if plane.shape != (h, w) or plane.dtype != np.uint8:
        raise PtmError(f"plane {k}: the JPEG-LS stream decoded to {plane.dtype} {plane.shape}, expected uint8 "
                       f"({h}, {w})", field="plane", offset=offset)
    dst[:] = plane[::-1]


def _decode_jpeg_planes(data: bytes, hd: PtmHeader) -> tuple[np.ndarray, np.ndarray | None]:
    """The PTM's (coeffs, rgb) arrays, top-down, decoded one plane at a time straight into them, so the
    peak memory is the decoded PTM plus one plane (and the decoder's own)."""
    jp, w, h = hd.jpeg, hd.width, hd.height
    n = len(jp.sizes)
    if hd.format in (JPEG_LRGB, JPEGLS_LRGB):
        coeffs, rgb = np.empty((h, w, 6), np.uint8), np.empty((h, w, 3), np.uint8)
        planes = [coeffs[..., k] for k in range(6)] + [rgb[..., k] for k in range(3)]
    else:  # 18 planes: channel-major, six coefficients each
        coeffs, rgb = np.empty((h, w, 3, 6), np.uint8), None
        planes = [coeffs[..., c, i] for c in range(3) for i in range(6)]
    offsets = []
    off = hd.payload_offset
    for k in range(n):
        offsets.append(off)
        off += jp.sizes[k] + jp.side_sizes[k]
    for k in sorted(range(n), key=lambda k: jp.order[k]):
        start = offsets[k]
        dst = planes[k]  # a strided view of the final array, top-down
        decode = _decode_jpegls_stream if hd.format in _JPEGLS else _decode_jpeg_stream
        decode(data[start: start + jp.sizes[k]], w, h, k, start, dst)
        if jp.refs[k] >= 0:
            # (ref + p - 128) mod 256, or with inversion (255 - ref + p - 128): byte arithmetic wraps mod 256.
            ref = planes[jp.refs[k]]
            if jp.transforms[k] == 1:
                np.subtract(dst, ref, out=dst)
                np.add(dst, np.uint8(127), out=dst)
            else:
                np.add(dst, ref, out=dst)
                np.subtract(dst, np.uint8(128), out=dst)
        side_off = start + jp.sizes[k]
        if jp.side_sizes[k]:
            side = np.frombuffer(data, dtype=np.uint8, count=jp.side_sizes[k], offset=side_off).reshape(-1, 5)
            idx = (side[:, 0].astype(np.int64) << 24) | (side[:, 1].astype(np.int64) << 16) \
                | (side[:, 2].astype(np.int64) << 8) | side[:, 3].astype(np.int64)
            bad = np.flatnonzero(idx >= w * h)
            if bad.size:
                raise PtmError(f"plane {k}: side record {bad[0]} indexes texel {idx[bad[0]]}, beyond {w * h} texels",
                               field="side information", offset=side_off + 5 * int(bad[0]))
            # Texel indices count in stored (bottom-up) order.
            dst[h - 1 - idx // w, idx % w] = side[:, 4]
    return coeffs, rgb


# ---------------------------------------------------------------------------
# Writing
# ---------------------------------------------------------------------------
def _fmt_float(x: float) -> str:
    """HP's "2.000000" style when that is exact, else the shortest exact repr."""
    t = f"{x:f}"
    return t if float(t) == x else repr(float(x))


def _header_text(version, fmt, w, h, scale, bias) -> str:
    return (f"{version}\n{fmt}\n{w}\n{h}\n"
            + " ".join(_fmt_float(s) for s in scale) + "\n"
            + " ".join(str(int(b)) for b in bias) + "\n")


def encode_ptm(
    ptm: Ptm,
    format: str | None = None,
    version: str = "PTM_1.2",
    *,
    quality: int = 95,
    predict: bool = True,
    max_error: int = 8,
    near: int | tuple[int, ...] = 0,
    max_bytes: int | None = None,
) -> bytes | None:
    """The bytes of a `.ptm` file for `ptm`.

    ``format`` defaults to LRGB or RGB to match the PTM. For the JPEG formats,
    ``quality`` is the JPEG quality (1..100), ``predict`` lets each plane be
    coded as a residual against an earlier plane (optionally inverted) when
    that is smaller, and every texel whose decoded value is off by more than
    ``max_error`` (0..255) is corrected exactly by a side-information record,
    so the decoded error never exceeds it. For the JPEG-LS formats ``near``
    (0..32) is JPEG-LS's NEAR, and every decoded byte is within min(``near``,
    ``max_error``) of its value (0: lossless; a predicted plane's residual that
    wraps mod 256 is corrected by a side record); ``quality`` is not used. ``near`` may also be one
    value per plane (9 for JPEGLS_LRGB: a0..a5, R, G, B; 18 for JPEGLS_RGB: each channel's a0..a5):
    each stream is coded at its own NEAR (JPEG-LS records it in the stream) and the compression
    parameter line holds the largest.

    ``max_bytes``: for the JPEG and JPEG-LS formats, stop and return None as soon as the planes
    coded so far make the file longer than this (a search for the smallest encoding need not
    finish, or hold, a candidate that has already lost; its side records can outgrow the PTM).
    """
    fmt = canonical_format(format or ptm.kind)
    if version not in VERSIONS:
        raise PtmError(f"unknown version {version!r}; choose one of {', '.join(VERSIONS)}", field="version")
    want_kind = "RGB" if fmt in (RGB, JPEG_RGB, JPEGLS_RGB) else "LRGB"
    if want_kind != ptm.kind and fmt not in _PALETTES:  # a palette format holds either kind
        raise PtmError(f"cannot write an {ptm.kind} PTM as {fmt}", field="format")
    if fmt == LUM and not np.all(ptm.rgb == 255):
        raise PtmError(f"{LUM} stores no colour, and this PTM's is not white (255, 255, 255) everywhere: writing it "
                       "would lose the colour; write it as LRGB, or set its colour to white first", field="rgb")
    head = _header_text(version, fmt, ptm.width, ptm.height, ptm.scale, ptm.bias).encode("ascii")
    up = slice(None, None, -1)  # bottom-up rows in the file
    if fmt in _PALETTES:
        pal = ptm.palette
        if pal is None:
            raise PtmError(f"{fmt} stores a palette and this PTM has none: palettise it first (ptmsim palettise, "
                           "ptm.palettise)", field="palette")
        if fmt == PTM_C_LUT and not pal.colour_in_table:
            raise PtmError(f"{fmt} keeps the colour in the table and this palette keeps it per texel: palettise "
                           "with the colour in the table (--colour-in-table), or write PTM_LUT", field="palette")
        if ptm.kind == "RGB":
            if fmt == PTM_LUT and pal.colour_in_table:
                raise PtmError(f"{fmt} holds an RGB PTM's channels' indices and this palette's entries are whole "
                               "texels (three polynomials): write PTM_C_LUT, or palettise without "
                               "--colour-in-table", field="palette")
            return head + f"{pal.entries} RGB\n".encode("ascii") + pal.table.tobytes() + pal.index[up].tobytes()
        table = pal.table if fmt == PTM_LUT else np.concatenate([pal.table, pal.colour], axis=1)
        body = table.tobytes() + pal.index[up].tobytes() + (ptm.rgb[up].tobytes() if fmt == PTM_LUT else b"")
        return head + f"{pal.entries}\n".encode("ascii") + body
    if fmt == LRGB and version == "PTM_1.2":
        body = ptm.coeffs[up].tobytes() + ptm.rgb[up].tobytes()
    elif fmt == LUM:
        body = ptm.coeffs[up].tobytes()
    elif fmt == LRGB:
        body = np.concatenate([ptm.coeffs, ptm.rgb], axis=2)[up].tobytes()
    elif fmt == RGB:
        body = np.ascontiguousarray(ptm.coeffs[up].transpose(2, 0, 1, 3)).tobytes()
    else:
        jpegls = fmt in _JPEGLS
        n_planes = 9 if fmt in (JPEG_LRGB, JPEGLS_LRGB) else 18
        nears = tuple(int(v) for v in near) if isinstance(near, (tuple, list)) else (int(near),) * n_planes
        if jpegls and len(nears) != n_planes:
            raise PtmError(f"{len(nears)} NEAR values for {fmt}'s {n_planes} planes", field="near")
        if jpegls and not all(0 <= v <= _MAX_NEAR for v in nears):
            raise PtmError(f"{near} is outside 0..{_MAX_NEAR}", field="near")
        if not jpegls and not 1 <= int(quality) <= 100:
            raise PtmError(f"{quality} is outside 1..100", field="quality")
        if not 0 <= int(max_error) <= 255:
            raise PtmError(f"{max_error} is outside 0..255", field="max_error")
        if fmt in (JPEG_LRGB, JPEGLS_LRGB):
            planes = [ptm.coeffs[..., i] for i in range(6)] + [ptm.rgb[..., c] for c in range(3)]
        else:
            planes = [ptm.coeffs[:, :, c, i] for c in range(3) for i in range(6)]
        planes = [np.ascontiguousarray(p[up]) for p in planes]
        codecs = [("jpegls", v) for v in nears] if jpegls else [("jpeg", int(quality))] * n_planes
        # JPEG-LS keeps each stream's bytes within its NEAR; a residual against a reference plane wraps
        # mod 256, so a residual near 0 or 255 can decode to the other end: side records correct
        # every byte off by more than its plane's NEAR (and by more than max_error, where that is smaller).
        bounds = [min(int(max_error), v) for v in nears] if jpegls else [int(max_error)] * n_planes
        coded = _encode_jpeg_planes(planes, codecs, predict, bounds, None if max_bytes is None else max_bytes - len(head))
        if coded is None:
            return None
        extra, body = coded
        head = head + extra
        if max_bytes is not None and len(head) + len(body) > max_bytes:  # the plane lines tipped it over
            return None
    return head + body


def _jpeg_bytes(plane: np.ndarray, codec: tuple[str, int]) -> bytes:
    """One plane's stream: baseline JPEG at a quality (Pillow) or JPEG-LS at a NEAR (CharLS)."""
    name, param = codec
    if name == "jpegls":
        import imagecodecs

        # CharLS's default output buffer is the plane's size, too small for an incompressible plane (random
        # bytes, a noisy residual): it refuses with "destination buffer is too small". A JPEG-LS code word is at
        # most LIMIT = 32 bits for 8-bit samples, so four bytes per sample and the markers always suffice.
        return bytes(imagecodecs.jpegls_encode(np.ascontiguousarray(plane), level=param, out=4 * plane.size + 4096))
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(plane, mode="L").save(buf, format="JPEG", quality=param)
    return buf.getvalue()


def _decoded_stored_plane(stream: bytes, w: int, h: int, codec: tuple[str, int]) -> np.ndarray:
    """A stream decoded as the reader decodes it, in stored (bottom-up) row order."""
    dst = np.empty((h, w), np.uint8)
    (_decode_jpegls_stream if codec[0] == "jpegls" else _decode_jpeg_stream)(stream, w, h, -1, 0, dst)
    return dst[::-1]


def _code_plane(target: np.ndarray, ref: np.ndarray | None, codec: tuple[str, int], max_error: int):
    """Code one bottom-up plane; return (stream, side records, decoded plane)."""
    if ref is None:
        stream = _jpeg_bytes(target, codec)
        decoded = _decoded_stored_plane(stream, target.shape[1], target.shape[0], codec)
    else:
        residual = ((target.astype(np.int16) - ref + 128) % 256).astype(np.uint8)
        stream = _jpeg_bytes(residual, codec)
        dec = _decoded_stored_plane(stream, target.shape[1], target.shape[0], codec)
        decoded = ((ref.astype(np.int16) + dec - 128) % 256).astype(np.uint8)
    flat_t, flat_d = target.reshape(-1), decoded.reshape(-1).copy()
    fix = np.flatnonzero(np.abs(flat_t.astype(np.int16) - flat_d) > max_error)
    side = np.zeros((fix.size, 5), dtype=np.uint8)
    for byte in range(4):  # big-endian texel index, as decoders read it
        side[:, byte] = (fix >> (8 * (3 - byte))) & 0xFF
    side[:, 4] = flat_t[fix]
    flat_d[fix] = flat_t[fix]
    return stream, side.tobytes(), flat_d.reshape(target.shape)


def _encode_jpeg_planes(planes, codecs, predict, bounds, max_bytes=None):
    """(header lines, body), or None once the streams and side records exceed ``max_bytes``. Plane k is
    coded by ``codecs[k]`` with side records for bytes off by more than ``bounds[k]``."""
    n = len(planes)
    streams, sides, refs, transforms, decoded = [], [], [], [], []
    total = 0
    for k, target in enumerate(planes):
        best = None
        candidates = [(-1, 0)] + ([(j, t) for j in range(k) for t in (0, 1)] if predict else [])
        for j, t in candidates:
            ref = None if j < 0 else (255 - decoded[j].astype(np.int16) if t else decoded[j].astype(np.int16))
            stream, side, dec = _code_plane(target, ref, codecs[k], bounds[k])
            cost = len(stream) + len(side)
            if best is None or cost < best[0]:
                best = (cost, j, t, stream, side, dec)
        _, j, t, stream, side, dec = best
        total += len(stream) + len(side)
        if max_bytes is not None and total > max_bytes:
            return None
        streams.append(stream)
        sides.append(side)
        refs.append(j)
        transforms.append(t)
        decoded.append(dec)

    def line(vals):
        return " ".join(str(v) for v in vals) + "\n"

    extra = (f"{max(c[1] for c in codecs)}\n" + line(transforms) + line([0] * n) + line([0] * n) + line(range(n)) + line(refs)
             + line(len(s) for s in streams) + line(len(s) for s in sides)).encode("ascii")
    body = b"".join(s + side for s, side in zip(streams, sides))
    return extra, body


def write_ptm(ptm: Ptm, path: str | Path, format: str | None = None, version: str = "PTM_1.2", force: bool = False,
              **jpeg_options) -> None:
    """Write `ptm` to `path` atomically (see `encode_ptm` for the options), where `check_output` allows:
    over nothing or a .ptm file, never through a symbolic link (``force``: over a file of another kind,
    or the link itself)."""
    check_output(path, "ptm", force=force)
    atomic_write_bytes(path, encode_ptm(ptm, format, version, **jpeg_options))
