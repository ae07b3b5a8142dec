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

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field

from drivers.kobuki.feedback import FEEDBACK_RECORDS
from drivers.kobuki.protocol import HEADER, MIN_PAYLOAD, Record, xor_checksum

_COMPACT_AT = 4096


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
            body = memoryview(buffer)[start + 2 : end]
            if xor_checksum(body) != 0:
                body.release()
                stats.checksum_errors += 1
                stats.bytes_discarded += 1
                pos = start + 1
                continue
            frame = self._decode(bytes(body[1:-1]))
            body.release()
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

    def _decode(self, payload: bytes) -> Frame | None:
        """Walk the sub-payloads; None if they do not tile the payload exactly."""
        offset, size = 0, len(payload)
        while offset < size:
            if size - offset < 2 or offset + 2 + payload[offset + 1] > size:
                return None
            offset += 2 + payload[offset + 1]
        records: list[Record] = []
        unknown: list[UnknownSubPayload] = []
        malformed: list[MalformedSubPayload] = []
        table = self.records
        offset = 0
        while offset < size:
            identifier, length = payload[offset], payload[offset + 1]
            data = payload[offset + 2 : offset + 2 + length]
            offset += 2 + length
            record_type = table.get(identifier)
            if record_type is None:
                unknown.append(UnknownSubPayload(identifier, data))
                continue
            try:
                records.append(record_type.from_data(data))
            except (ValueError, TypeError) as error:
                malformed.append(MalformedSubPayload(identifier, data, str(error)))
        return Frame(tuple(records), tuple(unknown), tuple(malformed))
