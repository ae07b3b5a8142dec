"""The 16z depth codecs of the .oni format (fourcc ``16zP`` and ``16zT``), vectorised with numpy.

16z codes each pixel by its difference ``d = previous - current`` from the pixel before it
(reference §14.2):

* the first value is stored as a little-endian uint16;
* a small difference (-6 <= d <= 6) is the nibble ``d + 6``; two nibbles share a byte, the first
  in the high half; a byte of two zero differences (0x66) is run-length coded as ``0xE0 + n`` for
  ``n`` such bytes (n <= 15, a longer run is split);
* a larger difference is escaped: by the low nibble 0xF of a byte whose high nibble is still
  pending, or by a whole 0xFF byte, then either one byte ``d + 192`` (-63 <= d <= 63) or the new
  absolute value as a big-endian 15-bit uint16;
* a nibble left over at the end is padded with 0xD.

``16zT`` (what OpenNI2's own recorder writes) first stores a table: uint16 N and the N distinct
values present (ascending); the 16z stream then codes indices into that table instead of depths,
so the differences stay small across depth edges.

The decoders are plain Python (sequential by nature); they exist to check files without OpenNI2
and to test the encoders independently of the C library.
"""

from __future__ import annotations

import numpy as np

MAX_ABSOLUTE_VALUE = 0x7FFF  # an escaped absolute value has 15 bits

_ZERO_PAIR = 0x66
_RUN_BASE = 0xE0
_MAX_RUN = 15
_ESCAPE_BYTE = 0xFF
_ESCAPE_NIBBLE = 0x0F
_PAD_NIBBLE = 0x0D


class DepthCodecError(ValueError):
    """A frame cannot be encoded, or a payload cannot be decoded (the message says why)."""


def encode_16z(values: np.ndarray) -> bytes:
    """Encode a frame's pixels (any shape, row-major) as a 16zP payload.

    Args:
        values: uint16 pixel values, each at most 0x7FFF.

    Returns:
        The payload bytes.

    Raises:
        DepthCodecError: a value above 0x7FFF (16z cannot escape it) or an empty frame.
    """
    flat = np.ascontiguousarray(values, dtype=np.uint16).ravel()
    if flat.size == 0:
        raise DepthCodecError("cannot encode an empty frame")
    if int(flat.max()) > MAX_ABSOLUTE_VALUE:
        raise DepthCodecError(
            f"16z stores values up to {MAX_ABSOLUTE_VALUE}; the frame holds {int(flat.max())}"
        )
    return _encode_stream(flat)


def encode_16z_table(values: np.ndarray) -> bytes:
    """Encode a frame's pixels as a 16zT payload (distinct-value table + 16z over indices).

    Args:
        values: uint16 pixel values (any shape, row-major).

    Returns:
        The payload bytes.

    Raises:
        DepthCodecError: an empty frame.
    """
    flat = np.ascontiguousarray(values, dtype=np.uint16).ravel()
    if flat.size == 0:
        raise DepthCodecError("cannot encode an empty frame")
    # The distinct values, ascending, and each pixel's index among them (a lookup, not a sort).
    present = np.bincount(flat, minlength=1 << 16) > 0
    table = np.flatnonzero(present)
    if table.size > 0xFFFF:
        raise DepthCodecError("16zT cannot tabulate all 65536 distinct values in one frame")
    index_of = (np.cumsum(present) - 1).astype(np.uint16)
    header = np.concatenate(([table.size], table)).astype("<u2").tobytes()
    return header + _encode_stream(index_of[flat])


def _encode_stream(flat: np.ndarray) -> bytes:
    first = int(flat[0]).to_bytes(2, "little")
    if flat.size == 1:
        return first
    current = flat[1:].astype(np.int32)
    diff = flat[:-1].astype(np.int32) - current
    n = diff.size
    small = (diff >= -6) & (diff <= 6)
    escape = ~small
    # Runs of small differences are cut by escapes; a nibble's position inside its run decides
    # whether it opens a byte (even) or closes one (odd).
    index = np.arange(n, dtype=np.int32)
    last_escape = np.maximum.accumulate(np.where(escape, index, -1))
    even = ((index - last_escape - 1) & 1) == 0
    small_even = small & even
    opens_pair = np.zeros(n, bool)
    opens_pair[:-1] = small_even[:-1] & small[1:]
    # A nibble left alone before an escape rides in the escape byte; at the very end it is padded.
    escape_takes_nibble = np.zeros(n, bool)
    escape_takes_nibble[1:] = escape[1:] & small_even[:-1]
    lone_tail = bool(small_even[-1])

    nibble = (diff + 6).astype(np.uint8)  # meaningful where small
    next_nibble = np.zeros(n, np.uint8)
    next_nibble[:-1] = nibble[1:]
    prev_nibble = np.zeros(n, np.uint8)
    prev_nibble[1:] = nibble[:-1]
    near = (diff >= -63) & (diff <= 63)

    # Each difference emits 0..3 bytes: row i of `emitted` holds them, `count[i]` says how many.
    lead = np.where(
        opens_pair,
        (nibble << 4) | next_nibble,
        np.where(escape_takes_nibble, (prev_nibble << 4) | _ESCAPE_NIBBLE, _ESCAPE_BYTE),
    )
    emitted = np.empty((n, 3), np.uint8)
    emitted[:, 0] = lead
    emitted[:, 1] = np.where(near, diff + 192, current >> 8)
    emitted[:, 2] = current & 0xFF
    count = np.where(escape, np.where(near, 2, 3), opens_pair).astype(np.int8)
    if lone_tail:
        count[-1] = 1
        emitted[-1, 0] = (int(nibble[-1]) << 4) | _PAD_NIBBLE

    keep = np.arange(3, dtype=np.int8)[None, :] < count[:, None]
    stream = emitted[keep]
    # Zero-pair bytes are the pair bytes equal to 0x66 (a payload byte may equal 0x66 too).
    is_zero_pair = np.zeros((n, 3), bool)
    is_zero_pair[:, 0] = opens_pair & (lead == _ZERO_PAIR)
    return first + _run_length(stream, is_zero_pair[keep]).tobytes()


def _run_length(stream: np.ndarray, zero_pair: np.ndarray) -> np.ndarray:
    """Replace each run of m zero-pair bytes by (m // 15) x 0xEF and one 0xE0 + m % 15."""
    if not zero_pair.any():
        return stream
    edges = np.diff(np.concatenate(([0], zero_pair.astype(np.int8), [0])))
    run_starts = np.flatnonzero(edges == 1)
    run_lengths = np.flatnonzero(edges == -1) - run_starts
    # Keep every byte outside runs; a run collapses onto its first byte.
    keep = ~zero_pair
    keep[run_starts] = True
    emit = keep.astype(np.int64)
    full, rest = np.divmod(run_lengths, _MAX_RUN)
    emit[run_starts] = full + (rest > 0)
    kept = np.flatnonzero(emit)
    counts = emit[kept]
    starts = np.cumsum(counts) - counts
    total = int(counts.sum())
    offset = np.arange(total) - np.repeat(starts, counts)
    owner = np.repeat(kept, counts)
    out = stream[owner]
    is_run = zero_pair[owner]
    run_index = np.searchsorted(run_starts, owner[is_run])
    out[is_run] = np.where(
        offset[is_run] < full[run_index], _RUN_BASE + _MAX_RUN, _RUN_BASE + rest[run_index]
    )
    return out


def decode_16z(payload: bytes, count: int) -> np.ndarray:
    """Decode a 16zP payload into ``count`` uint16 values.

    Args:
        payload: the encoded bytes.
        count: the number of pixels the frame holds.

    Returns:
        A flat uint16 array.

    Raises:
        DepthCodecError: the payload is cut short, overflows ``count`` or decodes to fewer values.
    """
    if len(payload) < 2:
        raise DepthCodecError(f"16z payload of {len(payload)} bytes is too short")
    return _decode_stream(payload, 0, count)


def decode_16z_table(payload: bytes, count: int) -> np.ndarray:
    """Decode a 16zT payload into ``count`` uint16 values (see :func:`decode_16z`)."""
    if len(payload) < 2:
        raise DepthCodecError(f"16zT payload of {len(payload)} bytes is too short")
    size = int.from_bytes(payload[:2], "little")
    table_end = 2 + 2 * size
    if len(payload) < table_end + 2:
        raise DepthCodecError(f"16zT table of {size} entries does not fit in {len(payload)} bytes")
    table = np.frombuffer(payload[2:table_end], "<u2")
    indices = _decode_stream(payload, table_end, count)
    if indices.size and int(indices.max()) >= size:
        raise DepthCodecError(f"16zT index {int(indices.max())} beyond a table of {size}")
    return table[indices].astype(np.uint16)


def _decode_stream(payload: bytes, start: int, count: int) -> np.ndarray:
    out = np.empty(count, np.uint16)
    value = int.from_bytes(payload[start : start + 2], "little")
    out[0] = value
    written = 1
    i = start + 2
    end = len(payload)

    def put(v: int) -> None:
        nonlocal written
        if written >= count:
            raise DepthCodecError(f"16z payload decodes to more than {count} values (byte {i})")
        out[written] = v & 0xFFFF
        written += 1

    def escaped() -> int:
        nonlocal i
        if i >= end:
            raise DepthCodecError(f"16z payload cut short inside an escape at byte {i}")
        b = payload[i]
        if b & 0x80:
            i += 1
            return value - (b - 192)
        if i + 1 >= end:
            raise DepthCodecError(f"16z payload cut short inside an absolute value at byte {i}")
        absolute = (b << 8) | payload[i + 1]
        i += 2
        return absolute

    while i < end:
        byte = payload[i]
        if byte < _RUN_BASE:
            value -= (byte >> 4) - 6
            put(value)
            low = byte & 0x0F
            i += 1
            if low == _ESCAPE_NIBBLE:
                value = escaped()
                put(value)
            elif low != _PAD_NIBBLE:
                value -= low - 6
                put(value)
        elif byte == _ESCAPE_BYTE:
            i += 1
            value = escaped()
            put(value)
        else:
            for _ in range(2 * (byte - _RUN_BASE)):
                put(value)
            i += 1
    if written != count:
        raise DepthCodecError(f"16z payload decodes to {written} values, the frame holds {count}")
    return out
