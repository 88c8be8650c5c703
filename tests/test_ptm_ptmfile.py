"""`.ptm` reading and writing, against byte layouts built by hand from the format note."""

from __future__ import annotations

import io

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

import ptm
from tests.helpers import examples, random_ptm

HEAD = "PTM_1.2\nPTM_FORMAT_LRGB\n{w}\n{h}\n2.000000 2.000000 2.000000 2.000000 2.000000 2.000000\n160 160 160 127 127 0\n"


def _lrgb_12_bytes(coeffs_topdown, rgb_topdown):
    """The note's table, texel by texel: H + 6p + k, then H + 6wh + 3p + c, p = yf*w + x, yf = 0 bottom."""
    h, w = coeffs_topdown.shape[:2]
    out = bytearray(9 * w * h)
    for yf in range(h):
        y = h - 1 - yf
        for x in range(w):
            p = yf * w + x
            for k in range(6):
                out[6 * p + k] = coeffs_topdown[y, x, k]
            for c in range(3):
                out[6 * w * h + 3 * p + c] = rgb_topdown[y, x, c]
    return bytes(out)


def test_lrgb_12_layout_matches_the_note(rng):
    c = rng.integers(0, 256, (3, 4, 6), dtype=np.uint8)
    rgb = rng.integers(0, 256, (3, 4, 3), dtype=np.uint8)
    data = HEAD.format(w=4, h=3).encode() + _lrgb_12_bytes(c, rgb)
    p = ptm.parse_ptm(data)
    assert np.array_equal(p.coeffs, c) and np.array_equal(p.rgb, rgb)
    assert p.scale.tolist() == [2.0] * 6 and p.bias.tolist() == [160, 160, 160, 127, 127, 0]
    assert (p.format, p.version) == ("PTM_FORMAT_LRGB", "PTM_1.2")
    assert ptm.encode_ptm(p) == data  # byte for byte


def test_lrgb_11_interleaved_layout(rng):
    c = rng.integers(0, 256, (2, 3, 6), dtype=np.uint8)
    rgb = rng.integers(0, 256, (2, 3, 3), dtype=np.uint8)
    body = bytearray()
    for yf in range(2):
        for x in range(3):
            body += bytes(c[1 - yf, x]) + bytes(rgb[1 - yf, x])
    for version in ("PTM_1.1", "PTM_1.0"):
        data = HEAD.format(w=3, h=2).replace("PTM_1.2", version).encode() + bytes(body)
        p = ptm.parse_ptm(data)
        assert np.array_equal(p.coeffs, c) and np.array_equal(p.rgb, rgb)
        assert ptm.encode_ptm(p, version=version) == data


def test_rgb_layout_colour_major(rng):
    c = rng.integers(0, 256, (2, 3, 3, 6), dtype=np.uint8)
    h, w = 2, 3
    body = bytearray(18 * w * h)
    for ch in range(3):
        for yf in range(h):
            for x in range(w):
                p = yf * w + x
                for k in range(6):
                    body[ch * 6 * w * h + 6 * p + k] = c[h - 1 - yf, x, ch, k]
    data = HEAD.format(w=w, h=h).replace("LRGB", "RGB").encode() + bytes(body)
    p = ptm.parse_ptm(data)
    assert p.kind == "RGB" and p.rgb is None and np.array_equal(p.coeffs, c)
    assert ptm.encode_ptm(p) == data


@pytest.mark.parametrize("fmt, version", [("LRGB", "PTM_1.2"), ("LRGB", "PTM_1.1"), ("RGB", "PTM_1.2")])
def test_raw_round_trip_is_byte_identical(rng, tmp_path, fmt, version):
    p = random_ptm(rng, 6, 9, kind="RGB" if fmt == "RGB" else "LRGB")
    path = tmp_path / "x.ptm"
    ptm.write_ptm(p, path, fmt, version)
    q = ptm.read_ptm(path)
    assert q.equal(p)
    assert ptm.encode_ptm(q, fmt, version) == path.read_bytes()


def test_lum_layout_and_round_trip(rng, tmp_path):
    """PTM_FORMAT_LUM (ptmsim's layout, docs/formats.md): the LRGB 1.2 coefficient block alone; in memory an
    LRGB PTM with white colour, written back byte for byte, in every version."""
    c = rng.integers(0, 256, (3, 4, 6), dtype=np.uint8)
    white = np.full((3, 4, 3), 255, np.uint8)
    data = HEAD.format(w=4, h=3).replace("LRGB", "LUM").encode() + _lrgb_12_bytes(c, white)[:6 * 12]
    p = ptm.parse_ptm(data)
    assert np.array_equal(p.coeffs, c) and np.array_equal(p.rgb, white) and p.format == "PTM_FORMAT_LUM"
    assert ptm.encode_ptm(p, "LUM") == data
    for version in ptm.VERSIONS:
        path = tmp_path / f"{version}.ptm"
        ptm.write_ptm(p, path, "LUM", version)
        assert ptm.read_ptm(path).equal(p)
    hd = ptm.read_ptm_header(tmp_path / "PTM_1.2.ptm")
    assert hd.layout() == [("coefficients a0..a5 (6 bytes/texel), no colour", hd.payload_offset, 72)]
    # every engine renders L itself: the reference's image is L rounded, on all three channels
    r = ptm.relight(p, (0.3, -0.2))
    assert np.array_equal(r.image[..., 0], np.clip(np.floor(r.luminance + 0.5), 0, 255).astype(np.uint8))


def test_fit_lum_is_the_grey_levels_polynomial(synthetic):
    capture, _ = synthetic
    f = ptm.fit(capture.images, capture.lights, "LUM")
    rgb = ptm.fit(capture.images, capture.lights, "RGB")
    assert np.allclose(f.coeffs, rgb.coeffs.mean(axis=2)) and np.all(f.rgb == 255)
    p = ptm.fit_ptm(capture, "LUM")
    assert ptm.parse_ptm(ptm.encode_ptm(p, "LUM")).equal(p)


def test_non_dyadic_scale_survives_exactly(rng):
    p = random_ptm(rng).replace(scale=np.array([1 / 75, 0.1, 1e-7, 3.0, 2.5e5, 2.0]))
    assert ptm.parse_ptm(ptm.encode_ptm(p)).equal(p)


@pytest.mark.parametrize("variant", ["space", "one_line_dims", "twelve_tokens", "crlf"])
def test_header_tolerance(rng, variant):
    c = rng.integers(0, 256, (2, 2, 6), dtype=np.uint8)
    rgb = rng.integers(0, 256, (2, 2, 3), dtype=np.uint8)
    # Payload bytes that a whitespace-skipping reader would eat: 0x20, 0x0A, 0x09, 0x0D.
    c[1, 0, :4] = [0x20, 0x0A, 0x09, 0x0D]
    lines = ["PTM_1.2", "PTM_FORMAT_LRGB", "2", "2", "2.000000 " * 5 + "2.000000", "160 160 160 127 127 0"]
    if variant == "one_line_dims":
        lines[2:4] = ["2 2"]
    if variant == "twelve_tokens":
        lines[4:6] = [lines[4] + " " + lines[5]]
    end = {"space": " \n", "crlf": "\r\n"}.get(variant, "\n")
    data = "".join(line + end for line in lines).encode() + _lrgb_12_bytes(c, rgb)
    p = ptm.parse_ptm(data)
    assert np.array_equal(p.coeffs, c) and np.array_equal(p.rgb, rgb)


# -- JPEG ---------------------------------------------------------------------
def _jpeg(plane_bottom_up, quality=95):
    buf = io.BytesIO()
    Image.fromarray(plane_bottom_up, "L").save(buf, "JPEG", quality=quality)
    return buf.getvalue()


def _decode(stream):
    return np.array(Image.open(io.BytesIO(stream)))


def test_jpeg_lrgb_decoding_by_hand(rng):
    """Plane prediction, inversion, the -128 offset mod 256 and side records, built without the writer."""
    h, w, n = 8, 8, 9
    streams = [_jpeg(rng.integers(100, 156, (h, w), dtype=np.uint8)) for _ in range(n)]
    refs = [-1, 0, -1, -1, 2, -1, -1, -1, 6]
    transforms = [0, 0, 0, 0, 1, 0, 0, 0, 0]
    order = [0, 1, 2, 3, 4, 5, 6, 7, 8]
    order[0], order[1] = 1, 0  # plane 0 decoded second ... plane 1 cannot refer to it then
    refs[1] = -1
    refs[0] = 1  # plane 0 refers to plane 1, decoded first
    sides = [b""] * n
    sides[4] = bytes([0, 0, 0, 3, 77, 0, 0, 0, 63, 200])  # texels 3 and 63 (stream order)
    lines = ["PTM_1.2", "PTM_FORMAT_JPEG_LRGB", str(w), str(h), "1 1 1 1 1 1", "0 0 0 0 0 0", "95",
             " ".join(map(str, transforms)), " ".join(["0"] * n), " ".join(["0"] * n), " ".join(map(str, order)),
             " ".join(map(str, refs)), " ".join(str(len(s)) for s in streams), " ".join(str(len(s)) for s in sides)]
    data = ("\n".join(lines) + "\n").encode() + b"".join(s + sd for s, sd in zip(streams, sides))
    dec = [_decode(s).astype(int) for s in streams]
    want = [None] * n
    for k in (1, 0, 2, 3, 4, 5, 6, 7, 8):
        p = dec[k]
        if refs[k] >= 0:
            r = want[refs[k]]
            r = 255 - r if transforms[k] == 1 else r
            p = (r + p - 128) % 256
        if k == 4:
            p = p.copy().reshape(-1)
            p[3], p[63] = 77, 200
            p = p.reshape(h, w)
        want[k] = p
    got = ptm.parse_ptm(data)
    for k in range(6):
        assert np.array_equal(got.coeffs[..., k], want[k][::-1]), k
    for c in range(3):
        assert np.array_equal(got.rgb[..., c], want[6 + c][::-1])


@pytest.mark.parametrize("kind", ["LRGB", "RGB"])
@pytest.mark.parametrize("near", [0, 1, 3])
def test_jpegls_round_trip_is_within_near(fitted, kind, near):
    """JPEG-LS (CharLS through imagecodecs) in the JPEG formats' structure: NEAR 0 is lossless, NEAR k
    keeps every byte within k (with no side records at all: max_error 255), and side records bring it
    to max_error; the stream itself decodes with imagecodecs to what the reader decoded."""
    p = fitted[kind]
    fmt = f"JPEGLS_{kind}"
    data = ptm.encode_ptm(p, fmt, near=near, max_error=255)
    q = ptm.parse_ptm(data)
    assert q.format == f"PTM_FORMAT_JPEGLS_{kind}" and q.scale.tolist() == p.scale.tolist()
    err = np.abs(q.coeffs.astype(int) - p.coeffs).max()
    if kind == "LRGB":
        err = max(err, np.abs(q.rgb.astype(int) - p.rgb).max())
    assert err <= near and (near > 0 or q.equal(p.replace(format=q.format, version=q.version)))
    exact = ptm.parse_ptm(ptm.encode_ptm(p, fmt, near=near, max_error=0))
    assert np.array_equal(exact.coeffs, p.coeffs)
    if near:
        assert len(ptm.encode_ptm(p, fmt, near=near)) < len(ptm.encode_ptm(p, fmt, near=0))


def _jpegls_file(w=6, h=5, seed=0) -> bytes:
    return ptm.encode_ptm(random_ptm(np.random.default_rng(seed), h, w), "JPEGLS_LRGB", near=0, predict=False)


def test_jpegls_streams_are_checked_before_decoding():
    data = _jpegls_file()
    hd_len = data.index(b"\xff\xd8")  # the first plane's stream starts the payload
    i = data.index(b"\xff\xf7", hd_len)
    bigger = data[:i + 5] + (60000).to_bytes(2, "big") + data[i + 7:]  # the frame claims 60000 rows
    with pytest.raises(ptm.PtmError, match="expected one 8-bit component of 6x5") as e:
        ptm.parse_ptm(bigger)
    assert e.value.field == "plane" and e.value.offset == hd_len
    broken = data[:hd_len + 30] + bytes(8) + data[hd_len + 38:]
    with pytest.raises(ptm.PtmError, match="plane 0") as e:
        ptm.parse_ptm(broken)
    assert e.value.field == "plane"
    with pytest.raises(ptm.PtmError, match="near") as e:
        ptm.encode_ptm(random_ptm(np.random.default_rng(0)), "JPEGLS_LRGB", near=33)
    assert e.value.field == "near"


@pytest.mark.parametrize("kind", ["LRGB", "RGB"])
@pytest.mark.parametrize("predict", [True, False])
def test_jpeg_round_trip_honours_max_error_and_quality(fitted, kind, predict):
    """Properties, not a measured mean: no coefficient or colour is further off than max_error (the
    side records correct the rest), max_error 0 is lossless, scale and bias travel exactly; and
    with no side records (max_error 255) a higher quality loses less and costs more bytes. (With
    side records the mean is not monotone: a low quality sends more texels exactly.)"""
    p = fitted[kind]
    fmt = f"JPEG_{kind}"

    def coded(quality, max_error):
        data = ptm.encode_ptm(p, fmt, quality=quality, predict=predict, max_error=max_error)
        q = ptm.parse_ptm(data)
        assert np.array_equal(q.scale, p.scale) and np.array_equal(q.bias, p.bias)
        err = [np.abs(q.coeffs.astype(int) - p.coeffs)]
        if kind == "LRGB":
            err.append(np.abs(q.rgb.astype(int) - p.rgb))
        return data, err

    for quality in (50, 95):
        _, err = coded(quality, 6)
        assert max(e.max() for e in err) <= 6
        _, err = coded(quality, 0)
        assert max(e.max() for e in err) == 0
    mean_err, sizes = [], []
    for quality in (50, 75, 95):
        data, err = coded(quality, 255)
        mean_err.append(err[0].mean())
        sizes.append(len(data))
    assert mean_err[0] > mean_err[1] > mean_err[2] > 0, mean_err
    assert sizes[0] < sizes[1] < sizes[2], sizes


def test_jpeg_prediction_finds_identical_channels(fitted):
    """An RGB PTM whose three channels are the same: each G and B plane equals the R plane of its
    coefficient, so predicting it leaves a constant residual of 128 that costs almost nothing.
    The encoder must find that (a reference to the same coefficient in another channel for every
    plane of channels 1 and 2), the file must lose most of those two thirds (under 60% of the
    unpredicted size), and decoding must still honour max_error."""
    c = fitted["RGB"].coeffs.copy()
    c[..., 1, :] = c[..., 0, :]
    c[..., 2, :] = c[..., 0, :]
    p = ptm.Ptm(c, None, fitted["RGB"].scale, fitted["RGB"].bias)
    with_pred = ptm.encode_ptm(p, "JPEG_RGB", predict=True, max_error=4)
    without = ptm.encode_ptm(p, "JPEG_RGB", predict=False, max_error=4)
    refs = ptm._ptmfile._parse_header(with_pred).jpeg.refs
    assert all(refs[plane] >= 0 and refs[plane] % 6 == plane % 6 for plane in range(6, 18)), refs
    assert all(r == -1 for r in ptm._ptmfile._parse_header(without).jpeg.refs)
    assert len(with_pred) < 0.6 * len(without), (len(with_pred), len(without))
    assert np.abs(ptm.parse_ptm(with_pred).coeffs.astype(int) - c).max() <= 4


def test_jpeg_sizes_must_add_up(fitted):
    data = ptm.encode_ptm(fitted["LRGB"], "JPEG_LRGB")
    with pytest.raises(ptm.PtmError, match="add|bytes") as e:
        ptm.parse_ptm(data + b"\0")
    assert e.value.field == "sizes"
    with pytest.raises(ptm.PtmError):
        ptm.parse_ptm(data[:-1])


# -- refusals -------------------------------------------------------------------
def _lrgb_file(w=2, h=2, head=None):
    return (head or HEAD.format(w=w, h=h)).encode() + bytes(9 * w * h)


def _jpeg_header(transforms="0 0 0 0 0 0 0 0 0", mvx="0 0 0 0 0 0 0 0 0", size=8):
    lines = ["PTM_1.2", "PTM_FORMAT_JPEG_LRGB", str(size), str(size), "1 1 1 1 1 1", "0 0 0 0 0 0", "95", transforms, mvx,
             "0 0 0 0 0 0 0 0 0", "0 1 2 3 4 5 6 7 8", "-1 -1 -1 -1 -1 -1 -1 -1 -1", "100 " * 8 + "100",
             "0 0 0 0 0 0 0 0 0"]
    return ("\n".join(lines) + "\n").encode() + bytes(900)


@pytest.mark.parametrize(
    "data, field, text",
    [
        (_lrgb_file().replace(b"PTM_FORMAT_LRGB", b"PTM_FORMAT_LUM"), "payload", "unexpected"),  # 6 bytes/texel
        (_lrgb_file().replace(b"PTM_FORMAT_LRGB", b"PTM_FORMAT_LUM")[:-13], "payload", "truncated"),
        (_lrgb_file().replace(b"PTM_FORMAT_LRGB", b"PTM_FORMAT_PTM_LUT"), "entries", "truncated"),
        (_lrgb_file().replace(b"PTM_FORMAT_LRGB", b"PTM_FORMAT_PTM_C_LUT"), "entries", "truncated"),
        (_lrgb_file().replace(b"PTM_FORMAT_LRGB", b"PTM_FORMAT_JPEGLS_RGB"), "compression parameter", "truncated"),
        (_lrgb_file().replace(b"PTM_FORMAT_LRGB", b"PTM_FORMAT_BOGUS"), "format", "unknown"),
        (_lrgb_file().replace(b"PTM_1.2", b"PTM_2.0"), "version", "PTM_1"),
        (_lrgb_file()[:-1], "payload", "truncated"),
        (_lrgb_file() + b"x", "payload", "unexpected"),
        (_lrgb_file(head=HEAD.format(w=1000, h=1000)), "payload", "truncated"),
        (_lrgb_file(head=HEAD.format(w=100000, h=100000)), "width height", "above the limit"),
        (_lrgb_file(head=HEAD.format(w="9" * 5000, h=2)), "width", "5000 digits"),
        (_lrgb_file(head=HEAD.format(w=0, h=2)), "width", "range"),
        (_lrgb_file(head=HEAD.format(w="x", h=2)), "width", "integer"),
        (_lrgb_file(head=HEAD.format(w=2, h=2).replace("2.000000 2.000000\n", "2.000000 nan\n")), "scale", "finite"),
        (_lrgb_file(head=HEAD.format(w=2, h=2).replace("2.000000 2.000000\n", "2.000000 1e999\n")), "scale", "finite"),
        (_lrgb_file(head=HEAD.format(w=2, h=2).replace(" 0\n", "\n")), "bias", "expected 6"),
        (_lrgb_file(head=HEAD.format(w=2, h=2).replace("2.000000 2.000000\n", "2.000000\n")), "scale", "expected 6"),
        (b"PTM_1.2\nPTM_FORMAT_LRGB\n2\n", "height", "truncated"),
        (_jpeg_header(transforms="0 0 2 0 0 0 0 0 0"), "transforms", "motion compensation"),
        (_jpeg_header(mvx="0 0 0 0 0 0 0 3 0"), "motion x", "motion"),
        (_jpeg_header(size=6000), "sizes", "cannot hold"),
    ],
)
def test_refusals_name_field_and_offset(data, field, text):
    with pytest.raises(ptm.PtmError, match=text) as e:
        ptm.parse_ptm(data)
    assert e.value.field == field
    assert e.value.offset is not None


def test_read_names_the_file(tmp_path):
    path = tmp_path / "bad.ptm"
    path.write_bytes(_lrgb_file()[:-3])
    with pytest.raises(ptm.PtmError) as e:
        ptm.read_ptm(path)
    assert str(path) in str(e.value) and "byte" in str(e.value)
    with pytest.raises(ptm.PtmError, match="cannot read"):
        ptm.read_ptm(tmp_path / "missing.ptm")


def test_writer_refuses_kind_mismatch(rng):
    with pytest.raises(ptm.PtmError, match="format"):
        ptm.encode_ptm(random_ptm(rng), "RGB")
    with pytest.raises(ptm.PtmError, match="LUM stores no colour") as e:
        ptm.encode_ptm(random_ptm(rng), "LUM")  # coloured: writing LUM would lose it
    assert e.value.field == "rgb"
    with pytest.raises(ptm.PtmError, match="format"):
        ptm.encode_ptm(random_ptm(rng, kind="RGB"), "LUM")


def test_failed_write_leaves_nothing(rng, tmp_path):
    path = tmp_path / "out.ptm"
    path.write_bytes(b"previous")
    with pytest.raises(ptm.PtmError):
        ptm.write_ptm(random_ptm(rng), path, "RGB")
    assert path.read_bytes() == b"previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.ptm"]


# -- fuzzing -------------------------------------------------------------------
_SEEDS = {
    "lrgb": ptm.encode_ptm(random_ptm(np.random.default_rng(5), 3, 4)),
    "rgb": ptm.encode_ptm(random_ptm(np.random.default_rng(6), 3, 4, "RGB")),
    "jpeg": ptm.encode_ptm(random_ptm(np.random.default_rng(7), 8, 8), "JPEG_LRGB", max_error=4),
    "jpegls": ptm.encode_ptm(random_ptm(np.random.default_rng(9), 8, 8), "JPEGLS_LRGB", near=1, max_error=0),
    "lum": ptm.encode_ptm(random_ptm(np.random.default_rng(8), 3, 4).replace(rgb=np.full((3, 4, 3), 255, np.uint8)),
                          "LUM"),
    "lut": ptm.encode_ptm(ptm.palettise(random_ptm(np.random.default_rng(10), 3, 4), 5), "PTM_LUT"),
    "c_lut": ptm.encode_ptm(ptm.palettise(random_ptm(np.random.default_rng(11), 3, 4), 5, colour_in_table=True),
                            "PTM_C_LUT"),
}


def _parse_or_ptmerror(data: bytes) -> None:
    try:
        p = ptm.parse_ptm(data)
    except ptm.PtmError:
        return
    # What parses is a valid PTM no larger than the file could hold.
    assert p.coeffs.size <= 18 * len(data) * 64


@settings(max_examples=examples(300), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.sampled_from(sorted(_SEEDS)), edits=st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 255)), max_size=6),
       cut=st.one_of(st.none(), st.integers(0, 10**6)))
def test_fuzz_mutated_files_raise_only_ptmerror(seed, edits, cut):
    data = bytearray(_SEEDS[seed])
    for pos, val in edits:
        data[pos % len(data)] = val
    if cut is not None:
        data = data[: cut % (len(data) + 1)]
    _parse_or_ptmerror(bytes(data))


@settings(max_examples=examples(200), deadline=None)
@given(st.binary(max_size=400))
def test_fuzz_random_bytes(data):
    _parse_or_ptmerror(data)


@settings(max_examples=examples(200), deadline=None)
@given(header=st.lists(st.text(alphabet="PTM_FORMAT_LRGBJPE0123456789.-+e \r", max_size=30), min_size=1, max_size=16))
def test_fuzz_header_text(header):
    _parse_or_ptmerror(("\n".join(header) + "\n").encode() + bytes(64))


def test_jpegls_codes_an_incompressible_plane(rng):
    """Random bytes code longer than the plane itself: CharLS's default buffer refused them (a real failure
    of `ptmsim bench` and of fitting noisy captures to JPEG-LS)."""
    p = random_ptm(rng, 128, 128)
    for near in (0, 2):
        q = ptm.parse_ptm(ptm.encode_ptm(p, "JPEGLS_LRGB", near=near, max_error=near))
        assert np.abs(q.coeffs.astype(int) - p.coeffs).max() <= near and np.abs(q.rgb.astype(int) - p.rgb).max() <= near
    assert ptm.parse_ptm(ptm.encode_ptm(p, "JPEGLS_LRGB", near=0)).equal(p.replace(format="PTM_FORMAT_JPEGLS_LRGB",
                                                                                   version="PTM_1.2"))
