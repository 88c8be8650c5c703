"""Hostile .ptm and .lp files: one clear refusal each, bounded work, bounded memory, no warning printed."""

from __future__ import annotations

import contextlib
import io
import os
import threading
import time
import tracemalloc
import warnings

import numpy as np
import pytest
from PIL import Image

import ptm
from ptmsim.cli import main
from tests.helpers import random_ptm


def _cli(capsys, *argv):
    code = main(list(argv))
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def test_an_integer_field_of_thousands_of_digits_is_one_line(tmp_path, capsys):
    f = tmp_path / "digits.ptm"
    f.write_bytes(b"PTM_1.2\nPTM_FORMAT_LRGB\n" + b"9" * 5000 + b"\n2\n1 1 1 1 1 1\n0 0 0 0 0 0\n")
    for argv in (["info", str(f)], ["relight", str(f), "--light", "0", "0", "-o", str(tmp_path / "x.png")],
                 ["report", "--ptm", str(f), "--quick", "--no-synthetic", "--out", str(tmp_path / "r")]):
        code, _, err = _cli(capsys, *argv)
        assert code == 1 and err.count("\n") == 1 and "5000 digits" in err and "Traceback" not in err


def test_an_lp_count_of_thousands_of_digits_is_one_line(tmp_path):
    f = tmp_path / "c.lp"
    f.write_text("9" * 5000 + "\n0 0 1\n")
    with pytest.raises(ptm.PtmError, match="digits") as e:
        ptm.read_lp(f)
    assert e.value.line == 1 and e.value.file == str(f)


def test_a_device_is_refused_without_reading_it(capsys):
    t0 = time.perf_counter()
    code, _, err = _cli(capsys, "info", "/dev/zero")
    assert code == 1 and "not a regular file" in err and time.perf_counter() - t0 < 5


def test_a_file_larger_than_its_header_says_is_refused_before_it_is_read(tmp_path):
    p = random_ptm(np.random.default_rng(0), 2, 2)
    f = tmp_path / "sparse.ptm"
    ptm.write_ptm(p, f, "LRGB")
    with open(f, "r+b") as fh:
        fh.truncate(10**10)  # sparse: 10 GB the header cannot account for
    t0 = time.perf_counter()
    with pytest.raises(ptm.PtmError, match="unexpected bytes") as e:
        ptm.read_ptm(f)
    assert time.perf_counter() - t0 < 5 and e.value.file == str(f)


def _jpeg_lrgb(w: int, h: int, app2: bytes = b"") -> bytes:
    """A JPEG_LRGB file of constant planes (tiny streams however large the image)."""
    buf = io.BytesIO()
    Image.fromarray(np.full((h, w), 100, np.uint8), mode="L").save(buf, format="JPEG", quality=50)
    stream = buf.getvalue()
    stream = stream[:2] + app2 + stream[2:]
    head = ["PTM_1.2", "PTM_FORMAT_JPEG_LRGB", str(w), str(h), "1 1 1 1 1 1", "0 0 0 0 0 0", "50",
            " ".join(["0"] * 9), " ".join(["0"] * 9), " ".join(["0"] * 9), " ".join(map(str, range(9))),
            " ".join(["-1"] * 9), " ".join([str(len(stream))] * 9), " ".join(["0"] * 9)]
    return ("\n".join(head) + "\n").encode() + stream * 9


def test_a_decompression_bomb_is_refused_by_the_texel_limit(tmp_path, capsys, monkeypatch):
    f = tmp_path / "bomb.ptm"
    f.write_bytes(_jpeg_lrgb(4000, 4000))  # small on disk, 16 million texels decoded
    monkeypatch.setenv("PTMSIM_MAX_TEXELS", str(10**6))
    t0 = time.perf_counter()
    code, _, err = _cli(capsys, "info", str(f))
    assert code == 1 and "above the limit of 1000000" in err and "--max-texels" in err
    assert time.perf_counter() - t0 < 5
    assert _cli(capsys, "--max-texels", str(20 * 10**6), "info", str(f))[0] == 0  # the option raises it


def test_jpeg_planes_decode_into_the_final_arrays(tmp_path):
    """Peak memory (tracemalloc) at most the decoded PTM plus one plane, and no Pillow warning on stderr."""
    w = h = 1500
    data = _jpeg_lrgb(w, h)
    hd = ptm._ptmfile._parse_header(data)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any warning reaching Python would fail here
        tracemalloc.start()
        p = ptm.parse_ptm(data, hd)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    texels = w * h
    assert p.coeffs.shape == (h, w, 6) and int(p.coeffs[0, 0, 0]) == 100
    assert peak <= 9 * texels + texels, peak  # the PTM and at most one plane more


def test_a_plane_with_an_mpf_segment_reads_without_a_printed_warning(tmp_path, capsys):
    seg = b"MPF\x00II*\x00\x08\x00\x00\x00" + bytes(8)
    app2 = b"\xff\xe2" + (len(seg) + 2).to_bytes(2, "big") + seg
    f = tmp_path / "mpf.ptm"
    f.write_bytes(_jpeg_lrgb(16, 16, app2))
    code, out, err = _cli(capsys, "info", str(f))
    assert code == 0 and err == ""
    p = ptm.read_ptm(f)
    assert int(p.coeffs.min()) == int(p.coeffs.max()) == 100


@pytest.mark.parametrize("scale", [1e300, -1e300, 5e-324])
def test_extreme_header_scales_palettise_and_mip_or_are_refused_by_name(tmp_path, capsys, scale):
    """Scales a header may hold but float32 cannot (once scikit-learn's "Input X contains NaN" and
    "OverflowError: cannot convert float infinity to integer")."""
    p = random_ptm(np.random.default_rng(2), 9, 7).replace(scale=np.array([scale, 1.0, 2.0, scale, 0.5, 1.0]))
    f = tmp_path / "p.ptm"
    ptm.write_ptm(p, f)
    code, out, err = _cli(capsys, "palettise", str(f), "-o", str(tmp_path / "q.ptm"), "--entries", "4")
    assert code == 0 and err == "" and "4 entries" in out
    q = ptm.read_ptm(tmp_path / "q.ptm")
    assert q.palette.entries == 4 and np.array_equal(q.scale, p.scale)
    code, out, err = _cli(capsys, "mip", str(f), "-o", str(tmp_path / "m"), "--method", "bytes")
    assert code == 0 and err == ""
    code, out, err = _cli(capsys, "mip", str(f), "-o", str(tmp_path / "m2"))
    if abs(scale) < 1e-300:  # a level's step would be below float64's normal range: refused by name
        assert code == 1 and err.count("\n") == 1 and "quantisation step" in err and "Traceback" not in err
        assert not (tmp_path / "m2").exists()
    else:
        assert code == 0 and err == ""


@contextlib.contextmanager
def _unblocked_after(fifo, seconds: float = 10.0):
    """If a reader is stuck in open() on ``fifo`` (the bug), a writer appears after ``seconds`` and frees it,
    so the test fails on time instead of hanging the suite."""
    done = threading.Event()

    def writer():
        if not done.wait(seconds):
            with open(fifo, "wb"):
                pass

    t = threading.Thread(target=writer, daemon=True)
    t.start()
    try:
        yield
    finally:
        done.set()


def test_named_pipes_and_devices_are_refused_without_blocking(tmp_path, capsys, synthetic):
    """Every path ptmsim reads is checked before it blocks (issue 33): a FIFO as a .ptm, an .lp, a sweep
    spec, an image a capture names, a golden manifest; /dev/zero as an image (issue 28: 5.4 GB resident)."""
    cap = tmp_path / "cap"
    ptm.write_capture(synthetic[0], cap)
    fifo = tmp_path / "f.fifo"
    os.mkfifo(fifo)
    lp = cap / "capture.lp"
    lines = lp.read_text().splitlines()
    for image, name in ((str(fifo), "fifo_image.lp"), ("/dev/zero", "device_image.lp")):
        (cap / name).write_text("\n".join([lines[0], f"{image} {lines[1].split(maxsplit=1)[1]}"] + lines[2:]) + "\n")
    golden_dir = tmp_path / "g"
    golden_dir.mkdir()
    os.mkfifo(golden_dir / "manifest.json")
    cases = [(["info", str(fifo)], "named pipe"), (["relight", str(fifo), "--light", "0", "0", "-o", str(tmp_path / "x.png")],
                                                    "named pipe"),
             (["fit", str(fifo), "-o", str(tmp_path / "x.ptm")], "named pipe"),
             (["sweep", str(fifo), "--out", str(tmp_path / "s")], "named pipe"),
             (["fit", str(cap / "fifo_image.lp"), "-o", str(tmp_path / "y.ptm")], "named pipe"),
             (["fit", str(cap / "device_image.lp"), "-o", str(tmp_path / "z.ptm")], "a device"),
             (["golden", "check", str(golden_dir)], "named pipe"),
             (["bump2ptm", str(fifo), "-o", str(tmp_path / "b.ptm")], "named pipe")]
    for argv, says in cases:
        t0 = time.perf_counter()
        with _unblocked_after(fifo), _unblocked_after(golden_dir / "manifest.json"):
            code, _, err = _cli(capsys, *argv)
        assert time.perf_counter() - t0 < 5, argv
        assert code == 1 and says in err and err.count("\n") == 1 and "Traceback" not in err, (argv, err)
    assert not any((tmp_path / n).exists() for n in ("x.png", "x.ptm", "y.ptm", "z.ptm", "b.ptm", "s"))


@pytest.mark.parametrize("cut", [116, 175, 80, -3])
def test_a_truncated_jpegls_plane_is_refused_within_a_second(cut):
    """CharLS took 3-20 s of CPU on a cut stream before its refusal (issue 28): the end-of-image marker
    is checked first."""
    import imagecodecs

    from ptm._ptmfile import _decode_jpegls_stream

    cap, _ = ptm.synth_capture(96, 72, 20, 0)
    plane = np.ascontiguousarray(ptm.fit_ptm(cap).coeffs[..., 2])
    stream = bytes(imagecodecs.jpegls_encode(plane))
    dst = np.empty_like(plane)
    _decode_jpegls_stream(stream, 96, 72, 2, 0, dst)  # whole: decodes
    assert np.array_equal(dst, plane[::-1])
    t0 = time.perf_counter()
    with pytest.raises(ptm.PtmError, match="end-of-image marker") as e:
        _decode_jpegls_stream(stream[:cut], 96, 72, 2, 1234, dst)
    assert time.perf_counter() - t0 < 1 and e.value.offset == 1234 and "plane 2" in str(e.value)


def test_a_decompression_bomb_in_a_capture_is_refused_before_it_is_decoded(tmp_path, capsys, synthetic):
    """A capture image whose header claims 400 M pixels (a 50 kB file): refused by the texel limit from its
    header, one line, no ResourceWarning (issue 28: 1.6 GB resident, then an unclosed-file warning)."""
    cap = tmp_path / "cap"
    ptm.write_capture(synthetic[0], cap)
    lines = (cap / "capture.lp").read_text().splitlines()
    for size, says in (((20000, 20000), "too large to decode"), ((14000, 10000), "14000x10000 pixels, above the limit")):
        Image.new("1", size).save(cap / "bomb.png")
        (cap / "bomb.lp").write_text("\n".join([lines[0], "bomb.png " + lines[1].split(maxsplit=1)[1]] + lines[2:])
                                     + "\n")
        tracemalloc.start()
        code, _, err = _cli(capsys, "fit", str(cap / "bomb.lp"), "-o", str(tmp_path / "x.ptm"))
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert code == 1 and says in err and err.count("\n") == 1, err
        assert peak < 100 << 20


def test_a_capture_mapped_to_a_file_leaves_no_unclosed_file(tmp_path, synthetic):
    import gc

    cap = tmp_path / "cap"
    ptm.write_capture(synthetic[0], cap)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        c = ptm.load_capture(cap / "capture.lp", memmap_above=1)  # the image stack on a mapped temporary file
        assert isinstance(c.images, np.memmap) and np.array_equal(c.images, synthetic[0].images)
        del c
        gc.collect()
    assert not [w for w in caught if issubclass(w.category, ResourceWarning)]
