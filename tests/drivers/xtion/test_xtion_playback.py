"""Recordings written by our OniWriter, played through the real libOpenNI2 by OpenNI2Camera."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from drivers.xtion.camera import EndOfRecording, OpenNI2Camera
from drivers.xtion.frame import Intrinsics
from drivers.xtion.modes import UnsupportedMode, VideoMode
from drivers.xtion.oni_reader import inspect_oni
from drivers.xtion.oni_writer import OniWriter, encode_jpeg

pytestmark = pytest.mark.timeout(60)

JPEG_QUALITY = 90


def _record(path, frames, *, depth_codec="16zT", color_codec="NONE", **options):
    with OniWriter(
        path, depth_codec=depth_codec, color_codec=color_codec, jpeg_quality=JPEG_QUALITY, **options
    ) as writer:
        for frame in frames:
            writer.write_frame(frame)
    return path


def _play_all(path, **options):
    with OpenNI2Camera(path, **options) as camera:
        played = []
        while True:
            try:
                played.append(camera.grab(timeout_s=2.0))
            except EndOfRecording:
                return camera.info, played


def _jpeg_round_trip(rgb):
    return np.asarray(Image.open(io.BytesIO(encode_jpeg(rgb, quality=JPEG_QUALITY))).convert("RGB"))


@pytest.mark.parametrize("depth_codec", ["16zT", "16zP", "NONE"])
@pytest.mark.parametrize("color_codec", ["NONE", "JPEG"])
def test_every_codec_plays_back_exactly_in_order(tmp_path, frames, depth_codec, color_codec):
    path = _record(tmp_path / "take.oni", frames, depth_codec=depth_codec, color_codec=color_codec)
    info, played = _play_all(path)
    assert [p.frame_index for p in played] == [1, 2, 3, 4]
    assert [p.color_frame_index for p in played] == [1, 2, 3, 4]
    for written, read in zip(frames, played, strict=True):
        assert read.timestamp_us == written.timestamp_us
        assert read.color_timestamp_us == written.color_timestamp_us
        assert np.array_equal(read.depth_mm, written.depth_mm)
        if color_codec == "NONE":
            assert np.array_equal(read.rgb, written.rgb)
        else:
            # libOpenNI2's libjpeg decodes our JPEG to the very pixels Pillow decodes it to,
            # which are close to (not equal to) the original: JPEG is lossy.
            assert np.array_equal(read.rgb, _jpeg_round_trip(written.rgb))
            assert np.abs(read.rgb.astype(int) - written.rgb).mean() < 3.0
    assert info.frames == (4, 4)
    assert info.is_file and not info.registration


def test_intrinsics_come_from_the_recorded_field_of_view(tmp_path, make_frames):
    frames = make_frames(2, width=320, height=240)
    mode_d, mode_c = VideoMode(320, 240, 30, "DEPTH_1_MM"), VideoMode(320, 240, 30, "RGB888")
    path = _record(
        tmp_path / "narrow.oni",
        frames,
        depth_mode=mode_d,
        color_mode=mode_c,
        hfov_rad=0.9,
        vfov_rad=0.7,
    )
    info, played = _play_all(path)
    expected = Intrinsics.from_fov(width=320, height=240, vfov_rad=0.7)
    assert info.fov_rad == pytest.approx((0.9, 0.7), abs=1e-6)  # float32 inside OpenNI2
    assert info.intrinsics.fx == pytest.approx(expected.fx, rel=1e-6)
    assert (info.intrinsics.cx, info.intrinsics.cy, info.intrinsics.width) == (159.5, 119.5, 320)
    assert played[0].intrinsics == info.intrinsics
    assert (info.depth_mode, info.color_mode) == (mode_d, mode_c)


def test_depth_in_100_micrometre_units_is_returned_in_millimetres(tmp_path, make_frames):
    frames = make_frames(1, width=160, height=120)
    mode_d = VideoMode(160, 120, 30, "DEPTH_100_UM")
    with OniWriter(
        tmp_path / "fine.oni", depth_mode=mode_d, color_mode=VideoMode(160, 120, 30, "RGB888")
    ) as w:
        w.write_depth(frames[0].depth_mm * 10, timestamp_us=0)
        w.write_color(frames[0].rgb, timestamp_us=0)
    _, played = _play_all(tmp_path / "fine.oni")
    assert np.array_equal(played[0].depth_mm, frames[0].depth_mm)


def test_pairs_follow_timestamps_not_arrival(tmp_path, make_frames):
    frames = make_frames(3, width=160, height=120)
    mode_d, mode_c = VideoMode(160, 120, 30, "DEPTH_1_MM"), VideoMode(160, 120, 30, "RGB888")
    path = tmp_path / "skewed.oni"
    with OniWriter(path, depth_mode=mode_d, color_mode=mode_c) as writer:
        # Colour arrives late, after the next depth frame, as on a busy USB bus.
        writer.write_depth(frames[0].depth_mm, timestamp_us=0)
        writer.write_depth(frames[1].depth_mm, timestamp_us=33_333)
        writer.write_color(frames[0].rgb, timestamp_us=1_000)
        writer.write_depth(frames[2].depth_mm, timestamp_us=66_666)
        writer.write_color(frames[1].rgb, timestamp_us=34_000)
        writer.write_color(frames[2].rgb, timestamp_us=67_000)
    _, played = _play_all(path)
    assert [(p.frame_index, p.color_frame_index) for p in played] == [(1, 1), (2, 2), (3, 3)]
    assert np.array_equal(played[1].depth_mm, frames[1].depth_mm)
    assert np.array_equal(played[1].rgb, frames[1].rgb)


def test_inspect_reports_what_was_written(tmp_path, frames):
    path = _record(tmp_path / "take.oni", frames, color_codec="JPEG")
    info = inspect_oni(path, check_payloads=True)
    depth, color = info.streams
    assert (depth.name, depth.codec, depth.frames, depth.declared_frames) == ("Depth", "16zT", 4, 4)
    assert (color.name, color.codec, color.frames) == ("Image", "JPEG", 4)
    assert depth.has_seek_table and color.has_seek_table
    assert (depth.first_timestamp_us, depth.last_timestamp_us) == (0, 3 * 33_333)
    assert str(depth.mode) == "640x480@30 DEPTH_1_MM"


def test_a_mode_the_recording_lacks_is_refused(tmp_path, frames):
    path = _record(tmp_path / "take.oni", frames[:1])
    camera = OpenNI2Camera(path, depth_mode=VideoMode(320, 240, 30, "DEPTH_1_MM"))
    with pytest.raises(UnsupportedMode, match="offers: 640x480@30 DEPTH_1_MM"):
        camera.open()
    assert camera.connection.state == "faulted"
