"""CRC32C (Castagnoli), the checksum of TFRecord framing.

Uses the ``google-crc32c`` C extension when it is installed; otherwise a numpy implementation: the data is
cut into ``M`` equal chunks whose CRCs are computed side by side (one table look-up per byte, vectorised over
the chunks), then combined pairwise with the GF(2) "append n zero bytes" operator. CRC is linear, so
``crc(A || B) = shift_len(B)(crc(A)) ^ crc(B)`` for a zero initial register, and a buffer can be left-padded
with zeros without changing its zero-init CRC. About 10 ms per MiB; short inputs use a plain table loop.
"""

from __future__ import annotations

from typing import Final

import numpy as np

POLY_REFLECTED: Final = 0x82F63B78
MASK_DELTA: Final = 0xA282EAD8
_SMALL_BYTES: Final = 4096
_CHUNK_BYTES: Final = 1024


def _table() -> np.ndarray:
    """(256,) uint32: the CRC of each byte value, reflected polynomial."""
    crc = np.arange(256, dtype=np.uint32)
    for _ in range(8):
        crc = np.where(crc & 1, (crc >> 1) ^ np.uint32(POLY_REFLECTED), crc >> 1).astype(np.uint32)
    return crc


TABLE: Final = _table()
_TABLE_LIST: Final = [int(x) for x in TABLE]


def crc32c_table(data: bytes, crc: int = 0) -> int:
    """CRC32C of ``data`` continuing from ``crc``, one byte at a time (for short inputs and as reference)."""
    reg = crc ^ 0xFFFFFFFF
    table = _TABLE_LIST
    for byte in data:
        reg = table[(reg ^ byte) & 0xFF] ^ (reg >> 8)
    return reg ^ 0xFFFFFFFF


def _apply(cols: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Apply the GF(2) 32x32 matrix with columns ``cols`` (32,) uint32 to ``values`` (K,) uint32."""
    bits = (values[:, None] >> np.arange(32, dtype=np.uint32)) & np.uint32(1)  # (K, 32)
    return np.bitwise_xor.reduce(bits * cols[None, :], axis=1).astype(np.uint32)


def _shift_one_byte() -> np.ndarray:
    """(32,) uint32 columns of the operator "feed one zero byte into a zero-init register"."""
    e = (np.uint32(1) << np.arange(32, dtype=np.uint32)).astype(np.uint32)
    return (TABLE[e & np.uint32(0xFF)] ^ (e >> np.uint32(8))).astype(np.uint32)


def _shift(n_bytes: int) -> np.ndarray:
    """(32,) uint32 columns of the operator "feed ``n_bytes`` zero bytes", by repeated squaring."""
    result = (np.uint32(1) << np.arange(32, dtype=np.uint32)).astype(np.uint32)  # identity
    power = _shift_one_byte()
    while n_bytes:
        if n_bytes & 1:
            result = _apply(power, result)
        power = _apply(power, power)
        n_bytes >>= 1
    return result


def crc32c_numpy(data: bytes) -> int:
    """CRC32C of ``data`` with numpy (see the module docstring)."""
    n = len(data)
    if n < _SMALL_BYTES:
        return crc32c_table(data)
    lanes = 1 << max(0, (n // _CHUNK_BYTES).bit_length() - 1)  # power of two
    chunk = -(-n // lanes)
    buf = np.zeros(lanes * chunk, dtype=np.uint8)
    buf[lanes * chunk - n :] = np.frombuffer(data, dtype=np.uint8)
    # The initial register 0xFFFFFFFF equals xoring 0xFF into the first 4 message bytes with a zero register.
    buf[lanes * chunk - n : lanes * chunk - n + 4] ^= 0xFF
    columns = np.ascontiguousarray(buf.reshape(lanes, chunk).T)  # (chunk, lanes)
    reg = np.zeros(lanes, dtype=np.uint32)
    for row in columns:
        reg = TABLE[(reg ^ row) & 0xFF] ^ (reg >> np.uint32(8))
    op = _shift(chunk)
    while reg.size > 1:
        pairs = reg.reshape(-1, 2)
        reg = _apply(op, pairs[:, 0]) ^ pairs[:, 1]
        op = _apply(op, op)
    return int(reg[0]) ^ 0xFFFFFFFF


try:
    import google_crc32c as _google_crc32c

    _HAVE_C = _google_crc32c.implementation == "c"
except ImportError:  # optional accelerator
    _HAVE_C = False

IMPLEMENTATION: Final = "google-crc32c" if _HAVE_C else "numpy"


def crc32c(data: bytes) -> int:
    """CRC32C of ``data`` (``crc32c(b"123456789") == 0xE3069283``)."""
    if _HAVE_C:
        return int(_google_crc32c.value(data))
    return crc32c_numpy(data)


def masked_crc32c(data: bytes) -> int:
    """The TFRecord form: the CRC rotated right by 15 bits plus ``0xa282ead8``, modulo 2**32."""
    crc = crc32c(data)
    return ((((crc >> 15) | (crc << 17)) & 0xFFFFFFFF) + MASK_DELTA) & 0xFFFFFFFF
