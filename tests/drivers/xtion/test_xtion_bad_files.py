"""Broken recordings give a clear error at open, never a hang.

libOpenNI2 itself opens a file lacking ``xnCropping`` and then silently drops every frame, and
fails other broken files with an empty message, so OpenNI2Camera checks each file with
inspect_oni before handing it to the library.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from drivers.xtion.camera import OpenNI2Camera
from drivers.xtion.oni_format import encode_string
from drivers.xtion.oni_reader import OniFormatError, inspect_oni
from drivers.xtion.oni_writer import OniWriter

pytestmark = pytest.mark.timeout(30)


@pytest.fixture
def good_file(tmp_path, frames) -> Path:
    path = tmp_path / "good.oni"
    with OniWriter(path) as writer:
        for frame in frames[:2]:
            writer.write_frame(frame)
    return path


def _rename_property(source: Path, target: Path, name: str) -> Path:
    """Hide a property by renaming it in place (same length, so every offset stays valid)."""
    data = source.read_bytes()
    hidden = name[:-1] + ("X" if name[-1] != "X" else "Y")
    assert data.count(encode_string(name)) >= 1
    target.write_bytes(data.replace(encode_string(name), encode_string(hidden)))
    return target


def _open_error(path: Path) -> str:
    camera = OpenNI2Camera(path)
    with pytest.raises(OniFormatError) as caught:
        camera.open()
    assert camera.connection.state == "faulted"
    return str(caught.value)


def test_missing_file(tmp_path):
    message = _open_error(tmp_path / "nowhere.oni")
    assert "nowhere.oni" in message and "no such file" in message


@pytest.mark.parametrize(
    ("keep", "expected"),
    [
        (lambda size: 10, "byte 0: file truncated: the file header needs 24 bytes"),
        (lambda size: size // 2, "file truncated: "),
        (lambda size: size - 1, "file truncated"),
    ],
    ids=["header", "half", "last-byte"],
)
def test_truncated_file_names_the_offset(tmp_path, good_file, keep, expected):
    data = good_file.read_bytes()
    path = tmp_path / "cut.oni"
    path.write_bytes(data[: keep(len(data))])
    message = _open_error(path)
    assert str(path) in message and expected in message


def test_truncated_data_record_is_named(tmp_path, good_file):
    data = good_file.read_bytes()
    first_frame = inspect_oni(good_file).streams[0].data_offsets[0]
    path = tmp_path / "cut.oni"
    path.write_bytes(data[: first_frame + 100])
    message = _open_error(path)
    assert f"byte {first_frame}: file truncated: NEW_DATA record needs" in message


@pytest.mark.parametrize(
    "prop", ["xnCropping", "xnMapOutputMode", "oniPixelFormat", "xnDeviceMaxDepth"]
)
def test_missing_required_property_is_named(tmp_path, good_file, prop):
    path = _rename_property(good_file, tmp_path / "lacking.oni", prop)
    message = _open_error(path)
    assert prop in message and "Depth stream" in message


def test_not_an_oni_file(tmp_path):
    path = tmp_path / "photo.oni"
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(64))
    assert "not an .oni file" in _open_error(path)


def test_interrupted_recording_is_refused(tmp_path, frames):
    """A writer killed before close() leaves frame counts unpatched and no END record."""
    path = tmp_path / "crashed.oni"
    script = textwrap.dedent(
        f"""
        import os, numpy as np
        from drivers.xtion.oni_writer import OniWriter
        writer = OniWriter({str(path)!r})
        writer.write_depth(np.zeros((480, 640), np.uint16), timestamp_us=0)
        writer.write_color(np.zeros((480, 640, 3), np.uint8), timestamp_us=0)
        writer._file.flush()
        os._exit(0)
        """
    )
    subprocess.run(
        [sys.executable, "-c", script], check=True, timeout=20, cwd=Path(__file__).parents[3]
    )
    message = _open_error(path)
    assert "frame 1 beyond the 0 frames" in message


def test_payload_check_catches_a_corrupted_frame(tmp_path, good_file):
    data = bytearray(good_file.read_bytes())
    info = inspect_oni(good_file)
    depth = info.streams[0]
    # Flip the 16zT table size of the first depth frame: the payload no longer decodes.
    payload_start = depth.data_offsets[0] + 28 + 12
    data[payload_start : payload_start + 2] = (0xFFFF).to_bytes(2, "little")
    path = tmp_path / "corrupt.oni"
    path.write_bytes(bytes(data))
    inspect_oni(path)  # the structure is intact...
    with pytest.raises(OniFormatError, match=r"byte \d+: Depth frame payload"):
        inspect_oni(path, check_payloads=True)  # ...the payload is not


def test_libopenni2_alone_drops_every_frame_without_xncropping(tmp_path, good_file):
    """Why we check: straight through the bindings the file opens and yields nothing."""
    path = _rename_property(good_file, tmp_path / "nocrop.oni", "xnCropping")
    script = textwrap.dedent(
        f"""
        from drivers.xtion.library import load_openni2
        openni2 = load_openni2()
        device = openni2.Device({str(path)!r}.encode())
        device.playback.speed = -1.0
        device.playback.repeat = False
        streams = [device.create_depth_stream(), device.create_color_stream()]
        for stream in streams:
            stream.start()
        got = sum(openni2.wait_for_any_stream(streams, timeout=0.3) is not None for _ in range(3))
        print("frames", got)
        """
    )
    result = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        timeout=20,
        cwd=Path(__file__).parents[3],
    )
    assert "frames 0" in result.stdout, result.stdout + result.stderr
