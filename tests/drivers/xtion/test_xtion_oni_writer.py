"""OniWriter refuses frames that do not fit its streams; its records are laid out as expected."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from drivers.xtion import oni_format as fmt
from drivers.xtion.modes import VideoMode
from drivers.xtion.oni_reader import inspect_oni
from drivers.xtion.oni_writer import OniWriteError, OniWriter

SMALL_DEPTH = VideoMode(8, 6, 30, "DEPTH_1_MM")
SMALL_COLOR = VideoMode(8, 6, 30, "RGB888")


def _writer(path, **options):
    return OniWriter(path, depth_mode=SMALL_DEPTH, color_mode=SMALL_COLOR, **options)


def test_bad_frames_are_refused(tmp_path):
    with _writer(tmp_path / "a.oni") as writer:
        with pytest.raises(OniWriteError, match="6x8 uint16"):
            writer.write_depth(np.zeros((6, 8), np.int32), timestamp_us=0)
        with pytest.raises(OniWriteError, match="6x8x3 uint8"):
            writer.write_color(np.zeros((6, 8), np.uint8), timestamp_us=0)
        with pytest.raises(OniWriteError, match="exceeds the stream's max 10000"):
            writer.write_depth(np.full((6, 8), 12_000, np.uint16), timestamp_us=0)
        writer.write_depth(np.zeros((6, 8), np.uint16), timestamp_us=1000)
        with pytest.raises(OniWriteError, match="goes before"):
            writer.write_depth(np.zeros((6, 8), np.uint16), timestamp_us=999)
    with pytest.raises(OniWriteError, match="closed"):
        writer.write_depth(np.zeros((6, 8), np.uint16), timestamp_us=2000)


def test_bad_configuration_is_refused(tmp_path):
    with pytest.raises(ValueError, match="depth codec"):
        OniWriter(tmp_path / "a.oni", depth_codec="zip")
    with pytest.raises(ValueError, match="must use one of"):
        OniWriter(tmp_path / "a.oni", depth_mode=SMALL_COLOR)
    with pytest.raises(ValueError, match="at least one stream"):
        OniWriter(tmp_path / "a.oni", depth_mode=None, color_mode=None)
    colour_only = OniWriter(tmp_path / "c.oni", depth_mode=None, color_mode=SMALL_COLOR)
    with pytest.raises(OniWriteError, match="no depth stream"):
        colour_only.write_depth(np.zeros((6, 8), np.uint16), timestamp_us=0)
    colour_only.close()


def test_header_counts_and_seek_table(tmp_path):
    path = tmp_path / "a.oni"
    with _writer(path) as writer:
        for k in range(3):
            writer.write_depth(np.full((6, 8), 1000 + k, np.uint16), timestamp_us=k * 33_333)
            writer.write_color(np.full((6, 8, 3), k, np.uint8), timestamp_us=k * 33_333)
    summaries = writer.close()
    assert [(s.name, s.frames, s.last_timestamp_us) for s in summaries] == [
        ("Depth", 3, 66_666),
        ("Image", 3, 66_666),
    ]
    data = path.read_bytes()
    magic, major, minor, maintenance, build, max_ts, max_node = fmt.FILE_HEADER.unpack_from(data)
    assert (magic, (major, minor, maintenance, build), max_node) == (b"NI10", (1, 0, 1, 0), 2)
    assert max_ts == fmt.ALL_ONES_64
    info = inspect_oni(path, check_payloads=True)
    depth = info.stream(fmt.NODE_TYPE_DEPTH)
    assert depth.declared_frames == 3 and depth.has_seek_table
    assert struct.unpack("<IHHHH", depth.properties[fmt.PROP_CROPPING]) == (0, 0, 0, 8, 6)
    assert depth.properties[fmt.PROP_MAX_DEPTH] == 10_000
    assert depth.fov_rad == pytest.approx((1.0226, 0.79662))
    # The last record is END.
    assert fmt.RECORD_HEADER.unpack_from(data, len(data) - 28)[1] == fmt.END
