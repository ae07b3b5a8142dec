"""The camera's connection machine, streaming and reconnection, through real libOpenNI2 playback."""

from __future__ import annotations

import time

import numpy as np
import pytest

from drivers.xtion.camera import CameraError, EndOfRecording, GrabTimeout, OpenNI2Camera
from drivers.xtion.library import OpenNI2Unavailable, find_library, multiarch_triplet
from drivers.xtion.modes import VideoMode
from drivers.xtion.oni_writer import OniWriter

pytestmark = pytest.mark.timeout(60)

SMALL_DEPTH = VideoMode(160, 120, 30, "DEPTH_1_MM")
SMALL_COLOR = VideoMode(160, 120, 30, "RGB888")


@pytest.fixture
def small_file(tmp_path, make_frames):
    frames = make_frames(6, width=160, height=120)
    path = tmp_path / "small.oni"
    with OniWriter(path, depth_mode=SMALL_DEPTH, color_mode=SMALL_COLOR) as writer:
        for frame in frames:
            writer.write_frame(frame)
    return path, frames


def _states(camera):
    return [state for _, state, _ in camera.connection.history]


def test_lifecycle_of_a_recording(small_file):
    path, frames = small_file
    camera = OpenNI2Camera(path)
    assert camera.connection.state == "disconnected"
    with pytest.raises(CameraError, match="not opened"):
        camera.grab()
    camera.open()
    assert _states(camera) == ["connecting", "configuring", "streaming"]
    assert camera.grab().frame_index == 1
    camera.close()
    assert camera.connection.state == "disconnected"
    with pytest.raises(CameraError, match="not opened"):
        camera.grab()
    camera.close()  # idempotent


def test_streaming_delivers_in_order_then_ends(small_file):
    path, frames = small_file
    with OpenNI2Camera(path) as camera:
        assert camera.latest() is None
        camera.start_streaming()
        seen = []
        deadline = time.monotonic() + 10
        while camera.connection.state != "ended" and time.monotonic() < deadline:
            latest = camera.latest()
            if latest is not None and (not seen or seen[-1] != latest.frame_index):
                seen.append(latest.frame_index)
            time.sleep(0.001)
        assert camera.connection.state == "ended"
        assert camera.latest().frame_index == 6
        assert np.array_equal(camera.latest().depth_mm, frames[-1].depth_mm)
        assert seen == sorted(seen)
        with pytest.raises(EndOfRecording):
            camera.grab(timeout_s=1.0)


def test_streaming_grab_returns_a_new_pair(small_file):
    path, _ = small_file
    with OpenNI2Camera(path, playback_speed=1.0, repeat=True) as camera:
        camera.start_streaming()
        first = camera.grab(timeout_s=2.0)
        second = camera.grab(timeout_s=2.0)
        assert (second.frame_index, second.timestamp_us) != (first.frame_index, first.timestamp_us)
        camera.stop_streaming()
        assert not camera.streaming
        assert camera.grab(timeout_s=2.0).frame_index >= 1  # grab-on-demand again


def test_stale_then_resumed_on_a_gap_in_the_recording(tmp_path, make_frames):
    frames = make_frames(2, width=160, height=120)
    path = tmp_path / "gap.oni"
    with OniWriter(path, depth_mode=SMALL_DEPTH, color_mode=SMALL_COLOR) as writer:
        writer.write_depth(frames[0].depth_mm, timestamp_us=0)
        writer.write_color(frames[0].rgb, timestamp_us=0)
        writer.write_depth(frames[1].depth_mm, timestamp_us=1_200_000)  # the sensor paused
        writer.write_color(frames[1].rgb, timestamp_us=1_200_000)
    with OpenNI2Camera(path, playback_speed=1.0, stale_after_s=0.3) as camera:
        camera.start_streaming()
        deadline = time.monotonic() + 10
        while camera.connection.state != "ended" and time.monotonic() < deadline:
            time.sleep(0.01)
        states = _states(camera)
    assert states[:3] == ["connecting", "configuring", "streaming"]
    assert "stale" in states
    assert states[states.index("stale") + 1] == "streaming"  # resumed when frame 2 came
    assert states[-1] == "ended"


def test_lost_device_is_reopened_by_grab(small_file):
    path, frames = small_file
    with OpenNI2Camera(path) as camera:
        assert camera.grab().frame_index == 1
        assert camera.grab().frame_index == 2
        # What OpenNI2's disconnect callback does when the Xtion is unplugged:
        camera.connection.lost(reason="device unplugged")
        assert camera.connection.state == "disconnected"
        again = camera.grab(timeout_s=2.0)
        assert camera.connection.state == "streaming"
        assert again.frame_index == 1  # a reopened recording starts over
        assert np.array_equal(again.depth_mm, frames[0].depth_mm)
        states = _states(camera)
        assert states[-4:] == ["disconnected", "connecting", "configuring", "streaming"]


def test_lost_device_is_reopened_by_the_streaming_thread(small_file):
    path, _ = small_file
    with OpenNI2Camera(path, playback_speed=1.0, repeat=True, reconnect_interval_s=0.05) as camera:
        camera.start_streaming()
        camera.grab(timeout_s=2.0)
        camera.connection.lost(reason="device unplugged")
        assert camera.grab(timeout_s=3.0) is not None
        assert camera.connection.state == "streaming"
        assert _states(camera).count("connecting") == 2


@pytest.mark.timeout(20)  # a grab that blocked for ever would fail here, not hang CI
def test_grab_times_out_instead_of_blocking(tmp_path, make_frames):
    frames = make_frames(1, width=160, height=120)
    path = tmp_path / "depth_only_pairs.oni"
    with OniWriter(path, depth_mode=SMALL_DEPTH, color_mode=SMALL_COLOR) as writer:
        writer.write_depth(frames[0].depth_mm, timestamp_us=0)
        writer.write_color(frames[0].rgb, timestamp_us=500_000)  # never within half a frame
    with OpenNI2Camera(path, repeat=True) as camera, pytest.raises(GrabTimeout):
        camera.grab(timeout_s=0.3)


def test_library_directory_is_the_multiarch_one(tmp_path):
    triplet = multiarch_triplet()
    assert triplet and "-linux-" in triplet
    assert find_library().name == triplet
    with pytest.raises(OpenNI2Unavailable, match="libopenni2-dev"):
        find_library([tmp_path])
