"""Our own .oni writer: numpy frames in, a recording OpenNI2's player accepts out.

OpenNI2's ``Recorder`` cannot be used for hardware-free recordings (frames from streams without a
cropping property, such as the Dummy device's, are silently dropped — reference §14.1), and it
only records live streams. This writer follows the record order the recorder uses (§14.2):

header → per stream NODE_ADDED + its properties → per stream NODE_STATE_READY + NODE_DATA_BEGIN
→ NEW_DATA records in the order written → per stream NODE_REMOVED + SEEK_TABLE, with NODE_ADDED
patched in place with the frame count, timestamps and seek-table offset → END.
"""

from __future__ import annotations

import io
import struct
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType

import numpy as np

from drivers.xtion import oni_format as fmt
from drivers.xtion.depth_codec import encode_16z, encode_16z_table
from drivers.xtion.frame import XTION_HFOV_RAD, XTION_VFOV_RAD, RgbdFrame
from drivers.xtion.modes import (
    COLOR_FORMATS,
    DEPTH_FORMATS,
    XTION_COLOR_MODE,
    XTION_DEPTH_MODE,
    VideoMode,
)

MAX_DEPTH = {"DEPTH_1_MM": 10000, "DEPTH_100_UM": 65534}  # XnDeviceSensor.h (reference §12)


class OniWriteError(ValueError):
    """A frame that does not fit the stream it is written to, or a writer used after close."""


@dataclass(frozen=True)
class StreamSummary:
    """What one stream of a finished recording holds."""

    name: str
    codec: str
    mode: VideoMode
    frames: int
    first_timestamp_us: int
    last_timestamp_us: int
    payload_bytes: int


@dataclass
class _Track:
    node_id: int
    node_type: int
    mode: VideoMode
    codec: bytes
    node_added_offset: int = 0
    frames: int = 0
    first_timestamp_us: int = 0
    last_timestamp_us: int = 0
    last_data_offset: int = 0
    payload_bytes: int = 0
    property_offsets: dict[str, int] = field(default_factory=dict)
    seek_entries: list[tuple[int, int]] = field(default_factory=list)

    @property
    def name(self) -> str:
        return fmt.NODE_NAMES[self.node_type]


class OniWriter:
    """Write depth and colour frames to an .oni file.

    Args:
        path: the file to create (overwritten).
        depth_mode: the depth stream's mode (DEPTH_1_MM or DEPTH_100_UM); None for no depth.
        color_mode: the colour stream's mode (RGB888); None for no colour.
        depth_codec: "16zT" (what OpenNI2 records), "16zP" or "NONE".
        color_codec: "NONE" or "JPEG" (lossy; Pillow-encoded baseline JFIF).
        hfov_rad, vfov_rad: field of view recorded for both streams (xnFOV).
        jpeg_quality: 1-100, for the JPEG codec.

    Raises:
        ValueError: an unknown codec, a mode of the wrong kind, or no stream at all.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        depth_mode: VideoMode | None = XTION_DEPTH_MODE,
        color_mode: VideoMode | None = XTION_COLOR_MODE,
        depth_codec: str = "16zT",
        color_codec: str = "NONE",
        hfov_rad: float = XTION_HFOV_RAD,
        vfov_rad: float = XTION_VFOV_RAD,
        jpeg_quality: int = 95,
    ) -> None:
        if depth_mode is None and color_mode is None:
            raise ValueError("an .oni recording needs at least one stream")
        if depth_codec not in fmt.DEPTH_CODECS:
            raise ValueError(f"depth codec {depth_codec!r}; choose from {list(fmt.DEPTH_CODECS)}")
        if color_codec not in fmt.COLOR_CODECS:
            raise ValueError(f"colour codec {color_codec!r}; choose from {list(fmt.COLOR_CODECS)}")
        if depth_mode is not None and depth_mode.pixel_format not in DEPTH_FORMATS:
            raise ValueError(f"depth mode {depth_mode} must use one of {DEPTH_FORMATS}")
        if color_mode is not None and color_mode.pixel_format not in COLOR_FORMATS:
            raise ValueError(f"colour mode {color_mode} must use one of {COLOR_FORMATS}")
        if not 1 <= jpeg_quality <= 100:
            raise ValueError(f"jpeg_quality {jpeg_quality} is outside 1..100")
        self.path = Path(path)
        self._fov = (float(hfov_rad), float(vfov_rad))
        self._jpeg_quality = jpeg_quality
        self._tracks: list[_Track] = []
        self._depth: _Track | None = None
        self._color: _Track | None = None
        if depth_mode is not None:
            self._depth = self._add_track(
                fmt.NODE_TYPE_DEPTH, depth_mode, depth_codec, fmt.DEPTH_CODECS
            )
        if color_mode is not None:
            self._color = self._add_track(
                fmt.NODE_TYPE_IMAGE, color_mode, color_codec, fmt.COLOR_CODECS
            )
        self._file: io.BufferedRandom | None = open(self.path, "w+b")  # noqa: SIM115 (closed in close)
        self._write_preamble()

    def _add_track(
        self, node_type: int, mode: VideoMode, codec: str, codecs: dict[str, bytes]
    ) -> _Track:
        track = _Track(
            node_id=len(self._tracks) + 1, node_type=node_type, mode=mode, codec=codecs[codec]
        )
        self._tracks.append(track)
        return track

    # ----------------------------------------------------------------- public API

    @property
    def closed(self) -> bool:
        """True once :meth:`close` has run."""
        return self._file is None

    def write_frame(self, frame: RgbdFrame) -> None:
        """Write one RGB-D pair: depth (if recorded) then colour, each with its own timestamp.

        Raises:
            OniWriteError: the frame's images do not match the streams' modes.
        """
        if self._depth is not None:
            self.write_depth(frame.depth_mm, timestamp_us=frame.timestamp_us)
        if self._color is not None:
            self.write_color(frame.rgb, timestamp_us=frame.color_timestamp_us)

    def write_depth(self, depth: np.ndarray, *, timestamp_us: int) -> int:
        """Append one depth frame.

        Args:
            depth: height×width uint16 in the stream's unit (mm for DEPTH_1_MM).
            timestamp_us: device timestamp, microseconds, not before the previous frame's.

        Returns:
            The frame's number (1-based).

        Raises:
            OniWriteError: no depth stream, wrong shape/dtype, a value above the max depth, or a
                timestamp going backwards.
        """
        track = self._require(self._depth, "depth")
        mode = track.mode
        if depth.shape != (mode.height, mode.width) or depth.dtype != np.uint16:
            raise OniWriteError(
                f"{self.path}: depth frame must be {mode.height}x{mode.width} uint16, "
                f"got {depth.shape} {depth.dtype}"
            )
        max_depth = MAX_DEPTH[mode.pixel_format]
        peak = int(depth.max())
        if peak > max_depth:
            raise OniWriteError(
                f"{self.path}: depth value {peak} exceeds the stream's max {max_depth}"
            )
        if track.codec == fmt.CODEC_16Z_TABLE:
            payload = encode_16z_table(depth)
        elif track.codec == fmt.CODEC_16Z:
            payload = encode_16z(depth)
        else:
            payload = np.ascontiguousarray(depth, dtype="<u2").tobytes()
        return self._write_data(track, payload, timestamp_us)

    def write_color(self, rgb: np.ndarray, *, timestamp_us: int) -> int:
        """Append one colour frame (height×width×3 uint8 RGB); see :meth:`write_depth`."""
        track = self._require(self._color, "colour")
        mode = track.mode
        if rgb.shape != (mode.height, mode.width, 3) or rgb.dtype != np.uint8:
            raise OniWriteError(
                f"{self.path}: colour frame must be {mode.height}x{mode.width}x3 uint8, "
                f"got {rgb.shape} {rgb.dtype}"
            )
        if track.codec == fmt.CODEC_JPEG:
            payload = encode_jpeg(rgb, quality=self._jpeg_quality)
        else:
            payload = np.ascontiguousarray(rgb).tobytes()
        return self._write_data(track, payload, timestamp_us)

    def close(self) -> list[StreamSummary]:
        """Finish the file (seek tables, frame counts, END). Idempotent.

        Returns:
            One summary per stream.
        """
        if self._file is not None:
            out = self._file
            for track in self._tracks:
                out.seek(0, io.SEEK_END)
                self._record(fmt.NODE_REMOVED, track.node_id, undo=track.node_added_offset)
                seek_table_offset = out.tell()
                entries = [fmt.SEEK_ENTRY.pack(0, 0, 0)]
                entries += [fmt.SEEK_ENTRY.pack(ts, 0, pos) for ts, pos in track.seek_entries]
                self._record(fmt.SEEK_TABLE, track.node_id, payload=b"".join(entries))
                out.seek(track.node_added_offset)
                self._write_node_added(track, seek_table_offset=seek_table_offset)
            out.seek(0, io.SEEK_END)
            self._record(fmt.END, 0)
            out.close()
            self._file = None
        return [
            StreamSummary(
                name=track.name,
                codec=track.codec.decode("ascii"),
                mode=track.mode,
                frames=track.frames,
                first_timestamp_us=track.first_timestamp_us,
                last_timestamp_us=track.last_timestamp_us,
                payload_bytes=track.payload_bytes,
            )
            for track in self._tracks
        ]

    def __enter__(self) -> OniWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    # ----------------------------------------------------------------- records

    def _require(self, track: _Track | None, kind: str) -> _Track:
        if self._file is None:
            raise OniWriteError(f"{self.path}: writer already closed")
        if track is None:
            raise OniWriteError(f"{self.path}: this recording has no {kind} stream")
        return track

    def _record(
        self,
        record_type: int,
        node_id: int,
        fields: bytes = b"",
        payload: bytes = b"",
        undo: int = 0,
    ) -> int:
        assert self._file is not None
        offset = self._file.tell()
        header = fmt.RECORD_HEADER.pack(
            fmt.RECORD_MAGIC,
            record_type,
            node_id,
            fmt.RECORD_HEADER.size + len(fields),
            len(payload),
            undo,
        )
        self._file.write(header + fields + payload)
        return offset

    def _property(self, track: _Track, record_type: int, name: str, data: bytes) -> None:
        assert self._file is not None
        undo = track.property_offsets.get(name, 0)
        fields = fmt.encode_string(name) + struct.pack("<I", len(data)) + data
        track.property_offsets[name] = self._record(record_type, track.node_id, fields, undo=undo)

    def _int_property(self, track: _Track, name: str, value: int) -> None:
        self._property(track, fmt.INT_PROPERTY, name, struct.pack("<Q", value))

    def _general_property(self, track: _Track, name: str, data: bytes) -> None:
        self._property(track, fmt.GENERAL_PROPERTY, name, data)

    def _write_node_added(self, track: _Track, *, seek_table_offset: int) -> None:
        fields = fmt.encode_string(track.name) + fmt.NODE_ADDED_FIELDS.pack(
            track.node_type,
            track.codec,
            track.frames,
            track.first_timestamp_us,
            track.last_timestamp_us,
            seek_table_offset,
        )
        self._record(fmt.NODE_ADDED, track.node_id, fields)

    def _write_preamble(self) -> None:
        assert self._file is not None
        major, minor, maintenance, build = fmt.FILE_VERSION
        self._file.write(
            fmt.FILE_HEADER.pack(
                fmt.FILE_MAGIC, major, minor, maintenance, build, fmt.ALL_ONES_64, len(self._tracks)
            )
        )
        for track in self._tracks:
            mode = track.mode
            track.node_added_offset = self._file.tell()
            self._write_node_added(track, seek_table_offset=0)
            bytes_per_pixel = 2 if track.node_type == fmt.NODE_TYPE_DEPTH else 3
            self._int_property(
                track, fmt.PROP_REQUIRED_FRAME_SIZE, mode.width * mode.height * bytes_per_pixel
            )
            self._int_property(track, fmt.PROP_IS_GENERATING, 1)
            if track.node_type == fmt.NODE_TYPE_DEPTH:
                self._int_property(track, fmt.PROP_MAX_DEPTH, MAX_DEPTH[mode.pixel_format])
            mode_bytes = fmt.MAP_OUTPUT_MODE.pack(mode.width, mode.height, mode.fps)
            self._int_property(track, fmt.PROP_SUPPORTED_MODES_COUNT, 1)
            self._general_property(track, fmt.PROP_SUPPORTED_MODES, mode_bytes)
            self._general_property(track, fmt.PROP_MAP_OUTPUT_MODE, mode_bytes)
            xn_format = fmt.XN_PIXEL_FORMAT[mode.pixel_format]
            self._general_property(
                track, fmt.PROP_SUPPORTED_PIXEL_FORMATS, struct.pack("<I", 1 << (xn_format - 1))
            )
            self._int_property(track, fmt.PROP_XN_PIXEL_FORMAT, xn_format)
            self._int_property(track, fmt.PROP_PIXEL_FORMAT, mode.pixel_format_id)
            self._general_property(track, fmt.PROP_FOV, fmt.FIELD_OF_VIEW.pack(*self._fov))
            self._int_property(track, fmt.PROP_CROPPING_SUPPORTED, 1)
            self._general_property(
                track, fmt.PROP_CROPPING, fmt.CROPPING.pack(0, 0, 0, mode.width, mode.height)
            )
            self._int_property(track, fmt.PROP_MIRROR_SUPPORTED, 1)
            self._int_property(track, fmt.PROP_MIRROR, 0)
        for track in self._tracks:
            self._record(fmt.NODE_STATE_READY, track.node_id)
            self._record(fmt.NODE_DATA_BEGIN, track.node_id, struct.pack("<IQ", 0, fmt.ALL_ONES_64))

    def _write_data(self, track: _Track, payload: bytes, timestamp_us: int) -> int:
        timestamp_us = int(timestamp_us)
        if timestamp_us < 0 or (track.frames and timestamp_us < track.last_timestamp_us):
            raise OniWriteError(
                f"{self.path}: {track.name} timestamp {timestamp_us} us goes before the previous "
                f"frame's {track.last_timestamp_us} us"
            )
        number = track.frames + 1
        offset = self._record(
            fmt.NEW_DATA,
            track.node_id,
            struct.pack("<QI", timestamp_us, number),
            payload,
            undo=track.last_data_offset,
        )
        if number == 1:
            track.first_timestamp_us = timestamp_us
        track.frames = number
        track.last_timestamp_us = timestamp_us
        track.last_data_offset = offset
        track.payload_bytes += len(payload)
        track.seek_entries.append((timestamp_us, offset))
        return number


def encode_jpeg(rgb: np.ndarray, *, quality: int) -> bytes:
    """One baseline JFIF image (4:4:4, no chroma subsampling) as the JPEG codec stores it."""
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(rgb).save(buffer, format="JPEG", quality=quality, subsampling=0)
    return buffer.getvalue()
