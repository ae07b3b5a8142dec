"""Kobuki serial framing shared by both directions (fact sheet §2).

A frame is ``AA 55 <length> <payload> <checksum>``: ``length`` counts the payload bytes, the
payload is one or more sub-payloads ``<id> <len> <data>``, and the checksum is the XOR of the
length byte and every payload byte. Multi-byte fields are little-endian.
"""

from __future__ import annotations

import struct
from typing import ClassVar

HEADER = b"\xaa\x55"
MIN_PAYLOAD = 3
MAX_PAYLOAD = 255
BAUDRATE = 115200


def xor_checksum(data: bytes | bytearray | memoryview) -> int:
    """XOR of every byte of ``data``.

    Folds the bytes as one big integer (halving its width each step) instead of looping over
    bytes in Python: a frame costs ~7 big-integer operations rather than ~80 byte operations.

    Args:
        data: the bytes to combine.

    Returns:
        The XOR of all bytes, 0..255 (0 for empty input).
    """
    value = int.from_bytes(data, "little")
    width = len(data) * 8
    while width > 8:
        half = ((width // 8 + 1) // 2) * 8
        value = (value & ((1 << half) - 1)) ^ (value >> half)
        width = half
    return value


def build_frame(payload: bytes) -> bytes:
    """Wrap a payload (concatenated sub-payloads) into a complete frame.

    Args:
        payload: 1..255 bytes of sub-payloads.

    Returns:
        ``AA 55 len payload checksum``.

    Raises:
        ValueError: if the payload is empty or longer than 255 bytes.
    """
    if not 1 <= len(payload) <= MAX_PAYLOAD:
        raise ValueError(f"payload must be 1..{MAX_PAYLOAD} bytes, got {len(payload)}")
    body = bytes([len(payload)]) + payload
    return HEADER + body + bytes([xor_checksum(body)])


def sub_payload(identifier: int, data: bytes) -> bytes:
    """``<id> <len> <data>``.

    Raises:
        ValueError: if the id or the data length does not fit in one byte.
    """
    if not 0 <= identifier <= 255 or len(data) > 253:
        raise ValueError(f"sub-payload id {identifier} with {len(data)} data bytes does not fit")
    return bytes([identifier, len(data)]) + data


class Record:
    """Base of every typed sub-payload (feedback and command records).

    Subclasses are frozen dataclasses that set ``ID``, ``KEY`` (the JSON name), ``LENGTH`` (data
    bytes; ``None`` when variable) and ``LAYOUT`` (a :class:`struct.Struct` of the raw fields, in
    field order) and may override :meth:`from_data` / :meth:`data` when the layout is not flat.
    ``REPEATS`` is False for records that carry a per-frame counter (never the same bytes twice
    in a row), which the packet finder then does not try to look up in its cache.
    """

    ID: ClassVar[int]
    KEY: ClassVar[str]
    LENGTH: ClassVar[int | None]
    LAYOUT: ClassVar[struct.Struct]
    REPEATS: ClassVar[bool] = True

    @classmethod
    def accepts_length(cls, length: int) -> bool:
        """Whether ``length`` data bytes are a valid encoding of this record."""
        return length == cls.LENGTH

    @classmethod
    def from_data(cls, data: bytes | memoryview):
        """Decode the data part (without ``id`` and ``len``).

        Raises:
            ValueError: if the data length is not one this record accepts.
        """
        if not cls.accepts_length(len(data)):
            raise ValueError(f"{cls.KEY}: expected {cls.LENGTH} data bytes, got {len(data)}")
        return cls(*cls.LAYOUT.unpack_from(data))

    def data(self) -> bytes:
        """The data part, as the firmware (or the host) would send it."""
        return self.LAYOUT.pack(*self.__dict__.values())

    def encode(self) -> bytes:
        """The whole sub-payload: ``<id> <len> <data>``."""
        return sub_payload(self.ID, self.data())

    def to_json(self) -> dict:
        """The fields DESIGN.md §5 lists for ``vgpn kobuki decode`` (SI where it says so)."""
        return dict(self.__dict__)
