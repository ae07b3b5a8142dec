"""Reading the structure of an .oni file ourselves, before libOpenNI2 ever sees it.

libOpenNI2's player does not report most broken files: a file without ``xnCropping`` opens and
then drops every frame; a truncated one may stop mid-stream; seeking in a bad file can hang
(reference §14.1). :func:`inspect_oni` walks every record header (payloads are skipped, not read)
and raises :class:`OniFormatError` naming the file, the byte offset and the problem, so the camera
refuses a bad file at once instead of waiting on a library that will never deliver.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path

from drivers.xtion import oni_format as fmt
from drivers.xtion.depth_codec import DepthCodecError, decode_16z, decode_16z_table
from drivers.xtion.modes import PIXEL_FORMAT_NAMES, VideoMode

# PlayerNode's buffer: one record may hold at most 1600x1200x3 bytes of data plus its header.
MAX_RECORD_BYTES = 1600 * 1200 * 3 + 1024


class OniFormatError(ValueError):
    """A file that is not a playable .oni; the message names the file, the offset and why."""


@dataclass
class OniStreamInfo:
    """One stream (node) of a recording, as its records declare it.

    Args:
        node_id: the node id records refer to.
        name: "Depth", "Image" or "IR".
        node_type: XnProductionNodeType (2 depth, 3 image, 5 IR).
        codec: fourcc as text ("16zT", "JPEG", "NONE" ...).
        declared_frames: the frame count of NODE_ADDED.
        frames: NEW_DATA records found.
        first_timestamp_us, last_timestamp_us: of the NEW_DATA records.
        properties: property name -> int, float, or raw bytes (general/string properties).
        has_seek_table: NODE_ADDED points at a valid SEEK_TABLE.
    """

    node_id: int
    name: str
    node_type: int
    codec: str
    declared_frames: int
    frames: int = 0
    first_timestamp_us: int = 0
    last_timestamp_us: int = 0
    properties: dict[str, int | float | bytes] = field(default_factory=dict)
    has_seek_table: bool = False
    data_offsets: list[int] = field(default_factory=list)

    @property
    def mode(self) -> VideoMode | None:
        """The video mode from xnMapOutputMode + oniPixelFormat, if both are present."""
        raw = self.properties.get(fmt.PROP_MAP_OUTPUT_MODE)
        pixel = self.properties.get(fmt.PROP_PIXEL_FORMAT)
        if not isinstance(raw, bytes) or len(raw) < 12 or not isinstance(pixel, int):
            return None
        width, height, fps = fmt.MAP_OUTPUT_MODE.unpack(raw[:12])
        name = PIXEL_FORMAT_NAMES.get(pixel)
        if name is None:
            return None
        return VideoMode(width, height, fps, name)

    @property
    def fov_rad(self) -> tuple[float, float] | None:
        """(HFOV, VFOV) in radians from xnFOV, if present."""
        raw = self.properties.get(fmt.PROP_FOV)
        if not isinstance(raw, bytes) or len(raw) != fmt.FIELD_OF_VIEW.size:
            return None
        return fmt.FIELD_OF_VIEW.unpack(raw)


@dataclass
class OniFileInfo:
    """What :func:`inspect_oni` found."""

    path: Path
    version: tuple[int, int, int, int]
    size_bytes: int
    streams: list[OniStreamInfo]

    def stream(self, node_type: int) -> OniStreamInfo | None:
        """The first stream of a node type, or None."""
        return next((s for s in self.streams if s.node_type == node_type), None)


def inspect_oni(path: str | Path, *, check_payloads: bool = False) -> OniFileInfo:
    """Check an .oni file's structure and return what it holds.

    Args:
        path: the file.
        check_payloads: also decode every 16z payload and check every raw payload's size
            (slower; reads the whole file).

    Returns:
        The file's streams, modes, frame counts and properties.

    Raises:
        OniFormatError: missing file, bad header, unsupported version, a truncated or malformed
            record, data for an unknown node, a frame number beyond the declared count, a stream
            lacking a property the player needs, or no END record.
    """
    path = Path(path)
    if not path.is_file():
        raise OniFormatError(f"{path}: no such file")
    size = path.stat().st_size
    with open(path, "rb") as source:
        return _Inspector(path, source, size, check_payloads).run()


class _Inspector:
    def __init__(self, path: Path, source, size: int, check_payloads: bool) -> None:
        self.path = path
        self.source = source
        self.size = size
        self.check_payloads = check_payloads
        self.streams: dict[int, OniStreamInfo] = {}
        self.seek_tables: dict[int, tuple[int, int]] = {}  # node -> (NODE_ADDED offset, table)

    def fail(self, offset: int, problem: str) -> OniFormatError:
        return OniFormatError(f"{self.path}: byte {offset}: {problem}")

    def read_at(self, offset: int, count: int, what: str) -> bytes:
        self.source.seek(offset)
        data = self.source.read(count)
        if len(data) < count:
            raise self.fail(
                offset,
                f"file truncated: {what} needs {count} bytes, the file ends at byte {self.size}",
            )
        return data

    def run(self) -> OniFileInfo:
        header = self.read_at(0, fmt.FILE_HEADER.size, "the file header")
        magic, major, minor, maintenance, build, _max_ts, max_node_id = fmt.FILE_HEADER.unpack(
            header
        )
        if magic != fmt.FILE_MAGIC:
            raise self.fail(0, f"not an .oni file (magic {magic!r}, expected {fmt.FILE_MAGIC!r})")
        version = (major, minor, maintenance, build)
        if not fmt.OLDEST_PLAYABLE_VERSION <= version <= fmt.FILE_VERSION:
            raise self.fail(4, f"unsupported format version {'.'.join(map(str, version))}")
        if version < fmt.FILE_VERSION:
            raise self.fail(4, "32-bit-offset .oni files (before 1.0.1.0) are not supported here")
        offset = fmt.FILE_HEADER.size
        ended = False
        while offset < self.size:
            record_type, node_id, fields, payload_size = self.read_record(offset)
            if node_id > max_node_id and record_type != fmt.END:
                raise self.fail(offset, f"node id {node_id} above the header's max {max_node_id}")
            self.handle(offset, record_type, node_id, fields, payload_size)
            offset += fmt.RECORD_HEADER.size + len(fields) + payload_size
            if record_type == fmt.END:
                ended = True
                break
        if not ended:
            raise self.fail(offset, "file truncated: no END record")
        self.check_streams()
        return OniFileInfo(self.path, version, self.size, list(self.streams.values()))

    def read_record(self, offset: int) -> tuple[int, int, bytes, int]:
        raw = self.read_at(offset, fmt.RECORD_HEADER.size, "a record header")
        magic, record_type, node_id, fields_size, payload_size, _undo = fmt.RECORD_HEADER.unpack(
            raw
        )
        if magic != fmt.RECORD_MAGIC:
            raise self.fail(
                offset, f"bad record magic 0x{magic:08X} (expected 0x{fmt.RECORD_MAGIC:08X})"
            )
        if record_type not in fmt.RECORD_NAMES:
            raise self.fail(offset, f"unknown record type 0x{record_type:02X}")
        name = fmt.RECORD_NAMES[record_type]
        if fields_size < fmt.RECORD_HEADER.size:
            raise self.fail(
                offset, f"{name} record declares {fields_size} header+field bytes (< 28)"
            )
        if fields_size + payload_size > MAX_RECORD_BYTES:
            raise self.fail(
                offset,
                f"{name} record of {fields_size + payload_size} bytes exceeds the player's buffer",
            )
        end = offset + fields_size + payload_size
        if end > self.size:
            raise self.fail(
                offset,
                f"file truncated: {name} record needs {fields_size + payload_size} bytes, "
                f"the file ends at byte {self.size}",
            )
        fields = self.read_at(
            offset + fmt.RECORD_HEADER.size, fields_size - fmt.RECORD_HEADER.size, name
        )
        return record_type, node_id, fields, payload_size

    def handle(
        self, offset: int, record_type: int, node_id: int, fields: bytes, payload_size: int
    ) -> None:
        if record_type == fmt.NODE_ADDED:
            name, rest = self.string(offset, fields)
            needed = fmt.NODE_ADDED_FIELDS.size
            if len(rest) < needed:
                raise self.fail(
                    offset,
                    f"NODE_ADDED for {name!r} has {len(rest)} field bytes after its name "
                    f"(< {needed})",
                )
            node_type, codec, frames, _min_ts, _max_ts, seek_pos = fmt.NODE_ADDED_FIELDS.unpack(
                rest[:needed]
            )
            info = OniStreamInfo(node_id, name, node_type, codec.decode("latin-1"), frames)
            self.streams[node_id] = info
            self.seek_tables[node_id] = (offset, seek_pos)
        elif record_type in (fmt.NODE_ADDED_1_0_0_4, fmt.NODE_ADDED_1_0_0_5):
            raise self.fail(offset, "legacy NODE_ADDED records are not supported here")
        elif record_type in (
            fmt.INT_PROPERTY,
            fmt.REAL_PROPERTY,
            fmt.STRING_PROPERTY,
            fmt.GENERAL_PROPERTY,
        ):
            stream = self.node(offset, node_id, "property")
            name, rest = self.string(offset, fields)
            if len(rest) < 4:
                raise self.fail(offset, f"property {name!r} lacks its data size")
            (data_size,) = struct.unpack("<I", rest[:4])
            data = rest[4 : 4 + data_size]
            if len(data) != data_size:
                raise self.fail(
                    offset, f"property {name!r} declares {data_size} bytes, holds {len(data)}"
                )
            if record_type == fmt.INT_PROPERTY:
                stream.properties[name] = (
                    struct.unpack("<Q", data)[0]
                    if data_size == 8
                    else int.from_bytes(data, "little")
                )
            elif record_type == fmt.REAL_PROPERTY:
                if data_size != 8:
                    raise self.fail(
                        offset, f"real property {name!r} has {data_size} bytes (expected 8)"
                    )
                stream.properties[name] = struct.unpack("<d", data)[0]
            else:
                stream.properties[name] = bytes(data)
        elif record_type == fmt.NEW_DATA:
            stream = self.node(offset, node_id, "NEW_DATA")
            if len(fields) < 12:
                raise self.fail(offset, "NEW_DATA lacks its timestamp and frame number")
            timestamp, number = struct.unpack("<QI", fields[:12])
            if number > stream.declared_frames:
                raise self.fail(
                    offset,
                    f"{stream.name} frame {number} beyond the {stream.declared_frames} frames its "
                    "NODE_ADDED declares",
                )
            if stream.frames and timestamp < stream.last_timestamp_us:
                raise self.fail(offset, f"{stream.name} frame {number} timestamp goes backwards")
            if stream.frames == 0:
                stream.first_timestamp_us = timestamp
            stream.frames += 1
            stream.last_timestamp_us = timestamp
            stream.data_offsets.append(offset)
            if self.check_payloads:
                self.check_payload(
                    offset + fmt.RECORD_HEADER.size + len(fields), payload_size, stream, offset
                )
        elif record_type in (
            fmt.NODE_STATE_READY,
            fmt.NODE_DATA_BEGIN,
            fmt.NODE_REMOVED,
            fmt.SEEK_TABLE,
        ):
            self.node(offset, node_id, fmt.RECORD_NAMES[record_type])

    def node(self, offset: int, node_id: int, what: str) -> OniStreamInfo:
        stream = self.streams.get(node_id)
        if stream is None:
            raise self.fail(offset, f"{what} for node {node_id}, which no NODE_ADDED declared")
        return stream

    def string(self, offset: int, fields: bytes) -> tuple[str, bytes]:
        if len(fields) < 4:
            raise self.fail(offset, "record too short for its name")
        (length,) = struct.unpack("<I", fields[:4])
        raw = fields[4 : 4 + length]
        if length == 0 or len(raw) != length or raw[-1:] != b"\0":
            raise self.fail(offset, "malformed name string")
        return raw[:-1].decode("latin-1"), fields[4 + length :]

    def check_seek_table(self, offset: int, seek_pos: int, info: OniStreamInfo) -> bool:
        if seek_pos + fmt.RECORD_HEADER.size > self.size:
            raise self.fail(
                offset,
                f"file truncated: the {info.name} seek table at byte {seek_pos} lies past the "
                f"end of the file (byte {self.size})",
            )
        raw = self.read_at(seek_pos, fmt.RECORD_HEADER.size, "the seek table header")
        magic, record_type, node_id, _fields, payload_size, _undo = fmt.RECORD_HEADER.unpack(raw)
        if magic != fmt.RECORD_MAGIC or record_type != fmt.SEEK_TABLE or node_id != info.node_id:
            raise self.fail(
                offset, f"{info.name} seek table offset {seek_pos} does not hold its SEEK_TABLE"
            )
        expected = (info.declared_frames + 1) * fmt.SEEK_ENTRY.size
        if payload_size != expected:
            raise self.fail(
                seek_pos,
                f"{info.name} seek table holds {payload_size // fmt.SEEK_ENTRY.size} entries, "
                f"expected {info.declared_frames + 1}",
            )
        return True

    def check_payload(self, start: int, size: int, stream: OniStreamInfo, offset: int) -> None:
        mode = stream.mode
        if mode is None:
            return
        payload = self.read_at(start, size, f"{stream.name} frame payload")
        pixels = mode.width * mode.height
        try:
            if stream.codec == "16zT":
                decode_16z_table(payload, pixels)
            elif stream.codec == "16zP":
                decode_16z(payload, pixels)
            elif stream.codec == "NONE":
                bytes_per_pixel = 2 if stream.node_type == fmt.NODE_TYPE_DEPTH else 3
                if size != pixels * bytes_per_pixel:
                    raise DepthCodecError(
                        f"raw payload of {size} bytes, expected {pixels * bytes_per_pixel}"
                    )
        except DepthCodecError as error:
            raise self.fail(offset, f"{stream.name} frame payload: {error}") from error

    def check_streams(self) -> None:
        if not self.streams:
            raise self.fail(fmt.FILE_HEADER.size, "no stream (NODE_ADDED) in the file")
        for stream in self.streams.values():
            node_added, seek_pos = self.seek_tables[stream.node_id]
            if seek_pos:
                stream.has_seek_table = self.check_seek_table(node_added, seek_pos, stream)
            if stream.node_type not in fmt.NODE_NAMES:
                continue
            missing = [name for name in fmt.REQUIRED_PROPERTIES if name not in stream.properties]
            if stream.codec == "16zT" and fmt.PROP_MAX_DEPTH not in stream.properties:
                missing.append(fmt.PROP_MAX_DEPTH)
            if missing:
                why = (
                    " (without xnCropping it drops every frame)"
                    if fmt.PROP_CROPPING in missing
                    else ""
                )
                raise OniFormatError(
                    f"{self.path}: {stream.name} stream (node {stream.node_id}) lacks the "
                    f"propert{'y' if len(missing) == 1 else 'ies'} {', '.join(missing)} the "
                    f"OpenNI2 player needs{why}"
                )
            if stream.mode is None:
                raise OniFormatError(
                    f"{self.path}: {stream.name} stream has an unreadable xnMapOutputMode / "
                    "oniPixelFormat"
                )
            if stream.frames == 0:
                raise OniFormatError(f"{self.path}: {stream.name} stream holds no frames")
