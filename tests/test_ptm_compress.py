"""ptm.smallest_encoding / ptmsim compress: the bound holds, the choice is the smallest that keeps it."""

from __future__ import annotations

import numpy as np
import pytest

import ptm
from ptmsim.cli import main


@pytest.mark.parametrize("bound", [0, 3, 8])
def test_the_bound_holds_and_the_choice_is_smallest(fitted, bound):
    p = fitted["LRGB"]
    data, best, tried = ptm.smallest_encoding(p, bound)
    q = ptm.parse_ptm(data)
    worst = max(int(np.abs(ptm.relight(q, l).image.astype(int) - ptm.relight(p, l).image).max())
                for l in ptm.compression_lights())  # measured again, here
    assert worst <= bound and best["relit_max"] == worst and best["bytes"] == len(data)
    assert len(data) == min(r["bytes"] for r in tried if r["within"])
    for r in tried:
        if r["bytes"] is None:  # abandoned once larger than a qualifying candidate: it could not win
            assert not r["within"] and r["larger_than"] >= len(data)
        elif not r["within"]:
            assert r["relit_max"] > bound
    if bound == 0:
        assert q.equal(p.replace(format=q.format, version=q.version))  # lossless
    if bound == 8:  # on this PTM NEAR 2 keeps 8 (measured 6): a loss worth taking
        assert len(data) < len(ptm.encode_ptm(p, "JPEGLS_LRGB", near=0))


def test_rgb_ptms_take_the_rgb_forms(fitted):
    data, best, tried = ptm.smallest_encoding(fitted["RGB"], 4)
    assert best["format"] in ("PTM_FORMAT_JPEGLS_RGB", "PTM_FORMAT_JPEG_RGB")
    assert ptm.parse_ptm(data).kind == "RGB"
    # an RGB PTM's palettes are candidates too; at a loose bound the smallest that qualifies wins
    assert any(t["format"] == "PTM_FORMAT_PTM_C_LUT" for t in tried)
    data, best, tried = ptm.smallest_encoding(fitted["RGB"], 255)
    q = ptm.parse_ptm(data)
    assert best["format"] == "PTM_FORMAT_PTM_C_LUT" and q.kind == "RGB" and q.palette.colour_in_table
    assert len(data) == min(t["bytes"] for t in tried if t.get("bytes") and t["relit_max"] <= 255)


def test_command_line(tmp_path, fitted, capsys):
    src = tmp_path / "p.ptm"
    ptm.write_ptm(fitted["LRGB"], src)
    assert main(["compress", str(src), "-o", str(tmp_path / "c.ptm"), "--max-error", "4"]) == 0
    said = capsys.readouterr().out
    assert "bits per texel" in said and "relit error at most" in said
    data, best, _ = ptm.smallest_encoding(fitted["LRGB"], 4)
    assert (tmp_path / "c.ptm").read_bytes() == data
    with pytest.raises(SystemExit) as e:
        main(["compress", str(src), "-o", str(tmp_path / "d.ptm"), "--max-error", "300"])
    assert e.value.code == 2 and not (tmp_path / "d.ptm").exists()
    with pytest.raises(ptm.PtmError, match="0..255"):
        ptm.smallest_encoding(fitted["LRGB"], -1)


def test_a_capped_encoding_stops_once_it_is_larger(fitted):
    p = fitted["LRGB"]
    full = ptm.encode_ptm(p, "JPEG_LRGB", quality=50, max_error=2)
    assert ptm.encode_ptm(p, "JPEG_LRGB", quality=50, max_error=2, max_bytes=len(full)) == full
    assert ptm.encode_ptm(p, "JPEG_LRGB", quality=50, max_error=2, max_bytes=len(full) - 1) is None
    near = ptm.encode_ptm(p, "JPEGLS_LRGB", near=1, max_error=1)
    assert ptm.encode_ptm(p, "JPEGLS_LRGB", near=1, max_error=1, max_bytes=len(near) // 2) is None


@pytest.mark.slow
def test_the_search_holds_a_few_copies_of_the_ptm_at_most():
    """Memory (issue 11): compressing must not hold more than a few copies of the PTM; tracemalloc's peak
    over a 512^2 PTM's own 9 bytes per texel, every candidate encoded, decoded and relit."""
    import tracemalloc

    import sklearn.cluster  # noqa: F401  (imported before measuring: its import is not the search's memory)

    b = ptm.fit_ptm(ptm.synth_capture(128, 128, 20, seed=0)[0])
    p = ptm.Ptm(coeffs=np.tile(b.coeffs, (4, 4, 1)), rgb=np.tile(b.rgb, (4, 4, 1)), scale=b.scale, bias=b.bias)
    ptm.palettise(b, 16)  # warm scikit-learn's first call
    tracemalloc.start()
    ptm.smallest_encoding(p, 4)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 6 * 9 * p.width * p.height, f"peak {peak / (9 * p.width * p.height):.1f} copies"


def test_jpeg_ls_at_a_near_per_plane(fitted):
    """Each plane within its own NEAR (JPEG-LS records it in the stream); the parameter line holds the largest;
    a count that is not the format's planes is refused."""
    p = fitted["LRGB"]
    nears = (0, 0, 1, 0, 2, 0, 3, 3, 5)
    q = ptm.parse_ptm(ptm.encode_ptm(p, "JPEGLS_LRGB", near=nears, max_error=32))
    planes_p = [p.coeffs[..., i] for i in range(6)] + [p.rgb[..., c] for c in range(3)]
    planes_q = [q.coeffs[..., i] for i in range(6)] + [q.rgb[..., c] for c in range(3)]
    worst = [int(np.abs(a.astype(int) - b).max()) for a, b in zip(planes_p, planes_q)]
    assert all(w <= n for w, n in zip(worst, nears)), worst
    assert worst[8] > 0  # the loss is used where it is allowed
    data = ptm.encode_ptm(p, "JPEGLS_LRGB", near=nears, max_error=32)
    assert b"\n5\n" in data[:400]  # the compression parameter line: the largest NEAR
    with pytest.raises(ptm.PtmError, match="9 planes") as e:
        ptm.encode_ptm(p, "JPEGLS_LRGB", near=(1, 2))
    assert e.value.field == "near"


def test_the_search_proposes_nears_per_plane_group(fitted):
    labels = [c[0] for c in ptm.candidate_encodings(fitted["LRGB"], 4)]
    assert any(lb.startswith("JPEG-LS NEAR a0..a5 0, RGB 4") for lb in labels)
    assert any("by scale" in lb for lb in labels)
    assert not any("a0..a5" in c[0] for c in ptm.candidate_encodings(fitted["LRGB"], 0))  # lossless: none


def test_the_lossless_routes_example_runs(tmp_path, fitted):
    """docs/examples/lossless_routes.py, the measurement behind docs/formats.md's routes against JPEG XL,
    stays runnable: every route's streams round-trip (it checks) and each is printed."""
    import subprocess
    import sys

    from tests.helpers import REPO

    p = fitted["LRGB"]
    small = ptm.Ptm(coeffs=p.coeffs[:48, :64], rgb=p.rgb[:48, :64], scale=p.scale, bias=p.bias)
    (tmp_path / "small.ptm").write_bytes(ptm.encode_ptm(small, "LRGB"))
    run = subprocess.run([sys.executable, str(REPO / "docs" / "examples" / "lossless_routes.py"),
                          str(tmp_path / "small.ptm"), "--effort", "3"], capture_output=True, text=True, cwd=REPO)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert lines[0].startswith(f"{tmp_path / 'small.ptm'} (64x48)") and len(lines) == 9
    bits = [float(line.split()[0]) for line in lines[1:]]
    assert all(0 < b < 72 for b in bits) and "ptmsim JPEGLS_LRGB NEAR 0" in lines[-1]
