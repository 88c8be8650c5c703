"""Lossless routes against JPEG XL on a PTM's nine byte planes (docs/formats.md, "Lossless against
JPEG XL"): bits per texel of each way of giving the planes to a library coder, every one a round trip
that is checked, and ptmsim's own lossless form beside them.

    python docs/examples/lossless_routes.py P.ptm [P2.ptm ...] [--effort 7]

Each route removes correlation between planes before libjxl codes them, in one of the ways the seed
names or a library offers: a reference plane per plane (the .ptm note's prediction, chosen greedily
by the coded size), a linear prediction from every earlier plane (a lifting step, 9-bit residual),
libjxl's own reversible colour transforms over three planes at a time, all nine planes as one
multi-channel image, and the planes interleaved so that libjxl's neighbours are another plane's
same texel. An LRGB PTM only."""

from __future__ import annotations

import argparse
import itertools

import imagecodecs
import numpy as np

import ptm


def _planes(path: str) -> np.ndarray:
    p = ptm.read_ptm(path)
    if p.kind != "LRGB":
        raise SystemExit(f"{path}: an LRGB PTM is needed, this one is {p.kind}")
    return np.concatenate([p.coeffs, p.rgb], axis=2)


def _jxl(image: np.ndarray, effort: int, bits: int = 8, planar: bool = False) -> int:
    """Coded bytes, after checking that the stream decodes to ``image``."""
    image = np.ascontiguousarray(image, np.uint16 if bits > 8 else np.uint8)
    opts = {"bitspersample": bits} if bits > 8 else {}
    stream = imagecodecs.jpegxl_encode(image, lossless=True, effort=effort, planar=planar or None, **opts)
    if not np.array_equal(imagecodecs.jpegxl_decode(stream).reshape(image.shape), image):
        raise SystemExit("libjxl's lossless round trip changed an image")
    return len(stream)


def _reference_greedy(x: np.ndarray, effort: int) -> int:
    """The .ptm note's prediction, (P - R + 128) mod 256 against one earlier plane R or 255 - R, each
    plane taking the choice libjxl codes smallest (decode order 0..8)."""
    total = 0
    for k in range(9):
        best = _jxl(x[:, :, k], effort)
        for j, inv in itertools.product(range(k), (0, 1)):
            r = 255 - x[:, :, j].astype(np.int32) if inv else x[:, :, j].astype(np.int32)
            best = min(best, _jxl((x[:, :, k].astype(np.int32) - r + 128) % 256, effort))
        total += best
    return total


def _linear(x: np.ndarray, effort: int) -> int:
    """Plane k less a least-squares combination of planes 0..k-1 (weights in 1/64, rounded), a 9-bit
    residual, or the plane itself where that is smaller."""
    h, w, _ = x.shape
    flat = x.reshape(h * w, 9).astype(np.float64)
    total = _jxl(x[:, :, 0], effort)
    for k in range(1, 9):
        a = np.column_stack([flat[:, :k], np.ones(h * w)])
        c = np.round(np.linalg.lstsq(a, flat[:, k], rcond=None)[0] * 64) / 64
        res = flat[:, k].astype(np.int32) - np.clip(np.round(a @ c), 0, 255).astype(np.int32)
        total += min(_jxl(x[:, :, k], effort), _jxl((res + 256).reshape(h, w), effort, bits=9))
    return total


def routes(x: np.ndarray, effort: int) -> dict[str, int]:
    """Bytes of each route on the (h, w, 9) planes."""
    h, w, _ = x.shape
    single = [_jxl(x[:, :, k], effort) for k in range(9)]
    rgb = _jxl(x[:, :, 6:9], effort)
    triples = min(_jxl(x[:, :, list(t)], effort) + _jxl(x[:, :, [k for k in range(6) if k not in t]], effort)
                  for t in itertools.combinations(range(6), 3) if 0 in t)
    return {
        "JPEG XL per plane": sum(single),
        "JPEG XL, colour as one RGB image": sum(single[:6]) + rgb,
        "JPEG XL, coefficients as two RGB images (best split), colour as one": triples + rgb,
        "JPEG XL, nine planes as one multi-channel image": _jxl(np.moveaxis(x, 2, 0), effort, planar=True),
        "JPEG XL, coefficient planes interleaved by row, colour as one": _jxl(np.moveaxis(x[:, :, :6], 2, 1).reshape(6 * h, w), effort) + rgb,
        "reference plane per plane (greedy), JPEG XL": _reference_greedy(x, effort),
        "linear prediction from earlier planes, JPEG XL": _linear(x, effort),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("ptm", nargs="+")
    ap.add_argument("--effort", type=int, default=7, help="libjxl effort, 1..10 (default 7)")
    args = ap.parse_args()
    for path in args.ptm:
        x = _planes(path)
        texels = x.shape[0] * x.shape[1]
        ours = len(ptm.encode_ptm(ptm.read_ptm(path), "JPEGLS_LRGB", near=0, max_error=0))
        print(f"{path} ({x.shape[1]}x{x.shape[0]}), bits per texel, libjxl effort {args.effort}:")
        for label, size in {**routes(x, args.effort), "ptmsim JPEGLS_LRGB NEAR 0 (the file)": ours}.items():
            print(f"  {8 * size / texels:6.2f}  {label}")


if __name__ == "__main__":
    main()
