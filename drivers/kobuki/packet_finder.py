"""Stream parser: arbitrary chunks of bytes in, checked frames of typed records out.

Differences from kobuki_core's packet finder (fact sheet §2.2), on purpose:

* when a candidate frame is rejected (bad checksum, impossible length, or a payload whose
  sub-payloads do not tile it exactly), only its first header byte is dropped and the rest is
  searched again, so a spurious ``AA 55`` in noise cannot swallow a real frame;
* a known sub-payload with the wrong ``len`` is skipped by the ``len`` it carries and counted as
  malformed, so the rest of the frame still decodes.

It never raises: whatever the input, the worst outcome is counted bytes discarded.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field

from drivers.kobuki.feedback import FEEDBACK_RECORDS
from drivers.kobuki.protocol import HEADER, MIN_PAYLOAD, Record, xor_checksum

_COMPACT_AT = 4096
_CACHE_SIZE = 512


@dataclass(frozen=True)
class UnknownSubPayload:
    """A sub-payload whose id the record table does not know (skipped by its own ``len``)."""

    id: int
    data: bytes

    @property
    def key(self) -> str:
        return f"unknown_{self.id}"

    def to_json(self) -> dict:
        return {"hex": self.data.hex()}


@dataclass(frozen=True)
class MalformedSubPayload:
    """A known id whose ``len`` (or content) is not a valid encoding of its record."""

    id: int
    data: bytes
    reason: str

    @property
    def key(self) -> str:
        return f"malformed_{self.id}"

    def to_json(self) -> dict:
        return {"hex": self.data.hex(), "reason": self.reason}


@dataclass(frozen=True)
class Frame:
    """One checked frame: its decoded records, in order, and what could not be decoded."""

    records: tuple[Record, ...]
    unknown: tuple[UnknownSubPayload, ...] = ()
    malformed: tuple[MalformedSubPayload, ...] = ()

    def get(self, record_type: type[Record]) -> Record | None:
        """The first record of ``record_type`` in this frame, or None."""
        for record in self.records:
            if type(record) is record_type:
                return record
        return None

    def to_json(self) -> dict:
        """``{key: fields}`` for every sub-payload, the shape ``vgpn kobuki decode`` prints."""
        out: dict[str, dict] = {}
        for item in (*self.records, *self.unknown, *self.malformed):
            key = item.KEY if isinstance(item, Record) else item.key
            out[key] = item.to_json()
        return out


@dataclass
class FinderStats:
    """Counters since the finder was made (plain ints; read them, do not write them)."""

    frames: int = 0
    checksum_errors: int = 0
    bytes_discarded: int = 0
    unknown: int = 0
    malformed: int = 0
    bytes_in: int = 0

    def to_json(self) -> dict:
        return dict(self.__dict__)


@dataclass
class PacketFinder:
    """Incremental frame finder.

    Args:
        records: sub-payload id -> record type (default: the feedback records, robot -> host;
            the fake firmware passes the command records).

    Use :meth:`feed` with every chunk read from the port; :meth:`flush` at the end of a finite
    stream releases frames that were held back behind an incomplete spurious header.
    """

    records: Mapping[int, type[Record]] = field(default_factory=lambda: FEEDBACK_RECORDS)
    stats: FinderStats = field(default_factory=FinderStats)

    def __post_init__(self) -> None:
        self._buffer = bytearray()
        self._pos = 0
        # The firmware repeats many sub-payloads byte for byte (docking IR, currents, inputs,
        # versions); records are immutable, so recent encodings map straight to their record.
        self._cache: dict[bytes, Record] = {}
        self._cacheable = {identifier for identifier, r in self.records.items() if r.REPEATS}
        # Records with a flat fixed layout decode straight from the payload, without slicing,
        # and are filled through __dict__: a frozen dataclass __init__ goes through
        # object.__setattr__ per field, twice as slow, and these records have no __post_init__,
        # so the objects are identical. This is the parser's hot path (50 frames/s x 7 records).
        self._flat = {
            identifier: (
                record.LENGTH,
                record.LAYOUT.unpack_from,
                record,
                tuple(f.name for f in dataclasses.fields(record)),
            )
            for identifier, record in self.records.items()
            if record.from_data.__func__ is Record.from_data.__func__
            and record.accepts_length.__func__ is Record.accepts_length.__func__
        }

    def feed(self, chunk: bytes | bytearray | memoryview) -> list[Frame]:
        """Add bytes; return every frame they complete, oldest first."""
        self.stats.bytes_in += len(chunk)
        self._buffer += chunk
        return list(self._scan(final=False))

    def flush(self) -> list[Frame]:
        """End of input: give up on an incomplete candidate, rescan what follows, drop the rest."""
        frames = list(self._scan(final=True))
        self.stats.bytes_discarded += len(self._buffer) - self._pos
        self._buffer.clear()
        self._pos = 0
        return frames

    @property
    def pending(self) -> int:
        """Bytes held, waiting for the rest of a frame."""
        return len(self._buffer) - self._pos

    def _scan(self, *, final: bool) -> Iterator[Frame]:
        buffer = self._buffer
        stats = self.stats
        pos = self._pos
        while True:
            start = buffer.find(HEADER, pos)
            if start < 0:
                # Keep a trailing 0xAA: it may be the first half of a header.
                keep = 1 if buffer and buffer[-1] == HEADER[0] else 0
                end = max(pos, len(buffer) - keep)
                stats.bytes_discarded += end - pos
                pos = end
                break
            stats.bytes_discarded += start - pos
            pos = start
            if len(buffer) - start < 3:
                break
            length = buffer[start + 2]
            end = start + 4 + length
            if length < MIN_PAYLOAD:
                stats.bytes_discarded += 1
                pos = start + 1
                continue
            if len(buffer) < end:
                if not final:
                    break
                stats.bytes_discarded += 1
                pos = start + 1
                continue
            body = bytes(buffer[start + 2 : end])
            if xor_checksum(body) != 0:
                stats.checksum_errors += 1
                stats.bytes_discarded += 1
                pos = start + 1
                continue
            frame = self._decode(body, 1, end - start - 4)
            if frame is None:
                stats.malformed += 1
                stats.bytes_discarded += 1
                pos = start + 1
                continue
            stats.frames += 1
            stats.unknown += len(frame.unknown)
            stats.malformed += len(frame.malformed)
            pos = end
            yield frame
        if pos >= _COMPACT_AT or pos == len(buffer):
            del buffer[:pos]
            pos = 0
        self._pos = pos

    def _decode(self, payload: bytes, offset: int, size: int) -> Frame | None:
        """Walk the ``size`` payload bytes from ``offset``; None if the sub-payloads do not tile
        them exactly."""
        records: list[Record] = []
        unknown: list[UnknownSubPayload] = []
        malformed: list[MalformedSubPayload] = []
        flat, table, cache, cacheable = self._flat, self.records, self._cache, self._cacheable
        new = object.__new__
        size += offset
        while offset < size:
            if offset + 2 > size:
                return None
            identifier, length = payload[offset], payload[offset + 1]
            start = offset + 2
            offset = start + length
            if offset > size:
                return None
            encoded = payload[start - 2 : offset] if identifier in cacheable else None
            record = cache.get(encoded) if encoded is not None else None
            if record is None:
                fast = flat.get(identifier)
                if fast is not None and fast[0] == length:
                    record = new(fast[2])
                    record.__dict__.update(zip(fast[3], fast[1](payload, start)))  # noqa: B905
                else:
                    record_type = table.get(identifier)
                    data = payload[start:offset]
                    if record_type is None:
                        unknown.append(UnknownSubPayload(identifier, data))
                        continue
                    try:
                        record = record_type.from_data(data)
                    except (ValueError, TypeError) as error:
                        malformed.append(MalformedSubPayload(identifier, data, str(error)))
                        continue
                if encoded is not None:
                    if len(cache) >= _CACHE_SIZE:
                        cache.clear()
                    cache[encoded] = record
            records.append(record)
        return Frame(tuple(records), tuple(unknown), tuple(malformed))
