"""``vgpn camera`` end to end, as a separate process (as users and outside checks run it).

The Dummy device (libopenni2-0's virtual camera) stands in for a live Xtion: it opens, streams
and records; every run goes through the real libOpenNI2.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from drivers.xtion.camera import EndOfRecording, OpenNI2Camera
from drivers.xtion.oni_writer import OniWriter

pytestmark = pytest.mark.timeout(60)
ROOT = Path(__file__).parents[3]
DUMMY_MODES = ["--depth-mode", "320x240@30", "--color-mode", "320x240@30"]


def vgpn(*args: str) -> tuple[int, dict]:
    result = subprocess.run(
        [sys.executable, "-m", "vgpn_bt", *args, "--json"],
        capture_output=True,
        text=True,
        timeout=45,
        cwd=ROOT,
    )
    assert result.stdout.count("\n") == 1, result.stdout + result.stderr  # one JSON object
    return result.returncode, json.loads(result.stdout)


def test_info_on_the_dummy_device():
    code, out = vgpn("camera", "info", "Dummy")
    assert code == 0, out
    assert out["uri"] == "Dummy" and out["is_file"] is False
    assert out["depth_mode"] == "320x240@30 DEPTH_1_MM"
    assert out["supported_color_modes"] == ["320x240@30 RGB888"]
    assert out["registration"] is False  # the Dummy device cannot register
    assert out["intrinsics"]["width"] == 320


def test_record_from_dummy_then_play_back(tmp_path):
    path = tmp_path / "dummy.oni"
    code, out = vgpn("camera", "record", str(path), "--uri", "Dummy", "--frames", "5", *DUMMY_MODES)
    assert code == 0, out
    assert out["frames"] == 5 and out["uri"] == "Dummy"
    assert [s["frames"] for s in out["streams"]] == [5, 5]
    with OpenNI2Camera(path) as camera:
        pairs = []
        while True:
            try:
                pairs.append(camera.grab(timeout_s=2.0))
            except EndOfRecording:
                break
    assert [p.frame_index for p in pairs] == [1, 2, 3, 4, 5]
    assert pairs[0].timestamp_us == 0
    assert all(a.timestamp_us < b.timestamp_us for a, b in zip(pairs, pairs[1:], strict=False))
    # The Dummy device's picture: a 2000 mm top row and a moving disc.
    assert all((p.depth_mm[0] == 2000).all() for p in pairs)
    assert not np.array_equal(pairs[0].depth_mm, pairs[-1].depth_mm)


def test_record_refuses_a_mode_the_device_lacks(tmp_path):
    code, out = vgpn("camera", "record", str(tmp_path / "x.oni"), "--uri", "Dummy", "--frames", "2")
    assert code == 2
    assert "640x480@30 DEPTH_1_MM is not supported" in out["error"]
    assert "320x240@30 DEPTH_1_MM" in out["error"]
    assert not (tmp_path / "x.oni").exists()


def test_play_dumps_exact_pngs(tmp_path, make_frames):
    frames = make_frames(3, width=320, height=240)
    from drivers.xtion.modes import VideoMode

    path = tmp_path / "take.oni"
    with OniWriter(
        path,
        depth_mode=VideoMode(320, 240, 30, "DEPTH_1_MM"),
        color_mode=VideoMode(320, 240, 30, "RGB888"),
    ) as writer:
        for frame in frames:
            writer.write_frame(frame)
    code, out = vgpn("camera", "play", str(path), "--out", str(tmp_path / "dump"))
    assert code == 0, out
    assert out["count"] == 3
    for frame, entry in zip(frames, out["pairs"], strict=True):
        assert entry["timestamp_us"] == frame.timestamp_us
        depth = np.asarray(Image.open(entry["depth"]))
        rgb = np.asarray(Image.open(entry["rgb"]).convert("RGB"))
        assert np.array_equal(depth, frame.depth_mm)
        assert np.array_equal(rgb, frame.rgb)


def test_bad_inputs_exit_2_and_name_the_file(tmp_path):
    code, out = vgpn("camera", "info", str(tmp_path / "missing.oni"))
    assert code == 2 and "missing.oni: no such file" in out["error"]
    broken = tmp_path / "broken.oni"
    broken.write_bytes(b"NI10" + bytes(10))
    code, out = vgpn("camera", "play", str(broken))
    assert code == 2 and "broken.oni" in out["error"] and "truncated" in out["error"]
    code, out = vgpn("camera", "info", "Dummy", "--depth-mode", "huge")
    assert code == 2 and "WIDTHxHEIGHT@FPS" in out["error"]


def test_no_device_exits_1():
    code, out = vgpn("camera", "info")
    assert code == 1
    assert "no devices found" in out["error"]
