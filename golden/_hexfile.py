"""`$readmemh` files: one fixed-width hex word per line, two's complement masked to the wire width."""

from __future__ import annotations

import numpy as np

__all__ = ["hex_digits", "encode_hex", "encode_hex_parts", "decode_hex"]

_HEX = np.frombuffer(b"0123456789abcdef", dtype=np.uint8)
# Two hex digits per byte value, as one little-endian uint16 per entry.
_PAIRS = np.frombuffer(b"".join(f"{i:02x}".encode() for i in range(256)), dtype="<u2")


def hex_digits(bits: int) -> int:
    return -(-bits // 4)


def encode_hex(values: np.ndarray, bits: int, header: list[str]) -> bytes:
    """The file's bytes: ``// `` header lines, then each value masked to ``bits`` as ceil(bits/4) hex digits."""
    head, body = encode_hex_parts(values, bits, header)
    return head + body.tobytes()


def encode_hex_parts(values: np.ndarray, bits: int, header: list[str]) -> tuple[bytes, np.ndarray]:
    """`encode_hex` as (header bytes, body uint8 array), so large files are written without copies."""
    v = np.asarray(values).reshape(-1)
    d = hex_digits(bits)
    nbytes = -(-d // 2)
    width = 1 if nbytes == 1 else 2 if nbytes == 2 else 4 if nbytes <= 4 else 8
    masked = (v.astype(np.int64) & ((1 << bits) - 1)).astype(f">u{width}")  # most significant byte first
    raw = masked.view(np.uint8).reshape(-1, width)[:, width - nbytes:]
    pairs = np.take(_PAIRS, raw)  # (n, nbytes) two-digit codes; np.take outruns fancy indexing
    body = np.empty((v.size, d + 1), dtype=np.uint8)
    body[:, :d] = pairs.view(np.uint8).reshape(v.size, 2 * nbytes)[:, 2 * nbytes - d:]  # odd d: drop a digit
    body[:, d] = ord("\n")
    head = "".join(f"// {line}\n" for line in header).encode("ascii")
    return head, body


def decode_hex(data: bytes, bits: int, signed: bool) -> np.ndarray:
    """Values of a hex file (comments skipped), sign-extended when ``signed``."""
    words = [ln.split("//")[0].strip() for ln in data.decode("ascii").splitlines()]
    words = [w for w in words if w]
    v = np.array([int(w, 16) for w in words], dtype=np.int64)
    if signed:
        v = np.where(v >= (1 << (bits - 1)), v - (1 << bits), v)
    return v
