"""Telemetry frames: decoding what the generated C API (``NAME_frame``) and ``aofc::frame::write``
write, one frame per step, for a downlink or a flight recorder.

A frame is little-endian and fixed (``cpp/include/aofc/frame.hpp``): the magic ``b"AOFT"``, a
16-bit version (:data:`VERSION`), a 16-bit length (:data:`FRAME_BYTES`), the :data:`FIELDS` in
order (``u4``: uint32, ``f8``: float64 whatever the controller's scalar type), and a CRC-32 of every
byte before it (``zlib.crc32``).
"""
from __future__ import annotations

import functools
import zlib

import numpy as np

__all__ = ["FIELDS", "DTYPE", "FRAME_BYTES", "VERSION", "MAGIC", "FrameError", "decode"]

# The fields after the 8-byte header, in order: the list AOFC_FRAME of frame.hpp (a test compares).
FIELDS: tuple[tuple[str, str], ...] = (
    ("seq", "u4"), ("status", "u4"), ("e", "f8"), ("v_rm", "f8"), ("v_dc", "f8"), ("v_ad", "f8"), ("v_h", "f8"),
    ("u_cmd", "f8"), ("u_hat", "f8"), ("W_norm", "f8"), ("V_norm", "f8"), ("nn_gain", "f8"),
)
DTYPE = np.dtype([(n, "<" + t) for n, t in FIELDS])  # packed: the frame's layout after the header
MAGIC = b"AOFT"
VERSION = 1
_HEADER = np.dtype([("magic", "S4"), ("version", "<u2"), ("length", "<u2")])
FRAME_BYTES = _HEADER.itemsize + DTYPE.itemsize + 4


class FrameError(ValueError):
    """A frame that is truncated or corrupt. ``frames`` holds the good frames before it (a
    :data:`DTYPE` array), ``offset`` the byte where the bad one starts, ``index`` its number."""

    def __init__(self, message: str, frames: np.ndarray, offset: int, index: int):
        super().__init__(message)
        self.frames, self.offset, self.index = frames, offset, index


def decode(data) -> np.ndarray:
    """Decode a stream of frames into a structured array of :data:`DTYPE`, one record per frame.

    Parameters
    ----------
    data : bytes-like
        Frames back to back, as written by ``NAME_frame`` (a file read whole, a downlink buffer).

    Returns
    -------
    numpy.ndarray
        Fields ``seq``, ``status`` (uint32) and ``e``, ``v_rm``, ``v_dc``, ``v_ad``, ``v_h``,
        ``u_cmd``, ``u_hat``, ``W_norm``, ``V_norm``, ``nn_gain`` (float64).

    Raises
    ------
    FrameError
        (a ValueError) at the first frame that is truncated, has a wrong magic, version or length,
        or fails its CRC; the message says which frame and byte, and ``.frames`` keeps every good
        frame before it: ``except FrameError as e: frames = e.frames``.

    Examples
    --------
    >>> from aofc_rt import telemetry
    >>> frames = telemetry.decode(open("flight.bin", "rb").read())  # doctest: +SKIP
    >>> frames["u_cmd"], frames["status"]                            # doctest: +SKIP
    """
    buf = memoryview(data).cast("B")
    n_full = len(buf) // FRAME_BYTES
    good = np.zeros(n_full, dtype=DTYPE)
    for i in range(n_full + (1 if len(buf) % FRAME_BYTES else 0)):
        off = i * FRAME_BYTES
        chunk = bytes(buf[off:off + FRAME_BYTES])
        fail = functools.partial(_error, good, i, off)
        if chunk[:4] != MAGIC[:len(chunk[:4])]:
            raise fail(f"bad magic {chunk[:4]!r}, expected {MAGIC!r}")
        if len(chunk) >= _HEADER.itemsize:
            head = np.frombuffer(chunk, dtype=_HEADER, count=1)[0]
            if int(head["version"]) != VERSION:
                raise fail(f"version {int(head['version'])}, this decoder reads version {VERSION}")
            if int(head["length"]) != FRAME_BYTES:
                raise fail(f"length {int(head['length'])}, version {VERSION} frames are {FRAME_BYTES} bytes")
        if len(chunk) < FRAME_BYTES:
            raise fail(f"truncated: {len(chunk)} of {FRAME_BYTES} bytes")
        stored = int.from_bytes(chunk[-4:], "little")
        crc = zlib.crc32(chunk[:-4])
        if stored != crc:
            raise fail(f"CRC mismatch (stored 0x{stored:08x}, computed 0x{crc:08x}): corrupt")
        good[i] = np.frombuffer(chunk, dtype=DTYPE, count=1, offset=_HEADER.itemsize)[0]
    return good


def _error(good: np.ndarray, i: int, off: int, what: str) -> FrameError:
    message = f"telemetry frame {i} at byte {off}: {what}; {i} good frame(s) before it"
    return FrameError(message, good[:i].copy(), off, i)
