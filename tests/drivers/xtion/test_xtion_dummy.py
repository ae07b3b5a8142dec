"""The Dummy device (libopenni2-0's virtual camera) through OpenNI2Camera, in a child process.

A live-device driver runs its own frame threads inside the test process's libOpenNI2; a child
process keeps a driver fault from taking the whole test run down.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

pytestmark = pytest.mark.timeout(60)
ROOT = Path(__file__).parents[3]

SCRIPT = textwrap.dedent(
    """
    import json, time
    from drivers.xtion.camera import OpenNI2Camera
    from drivers.xtion.modes import VideoMode

    camera = OpenNI2Camera(
        "Dummy",
        depth_mode=VideoMode(320, 240, 30, "DEPTH_1_MM"),
        color_mode=VideoMode(320, 240, 30, "RGB888"),
    ).open()
    grabs = [camera.grab(timeout_s=2.0) for _ in range(3)]
    camera.start_streaming()
    seen = set()
    deadline = time.monotonic() + 3.0
    while len(seen) < 5 and time.monotonic() < deadline:
        latest = camera.latest()
        if latest is not None:
            seen.add(latest.frame_index)
        time.sleep(0.01)
    streamed = camera.grab(timeout_s=2.0)
    state = camera.connection.state
    camera.close()
    print(json.dumps({
        "grab_indices": [g.frame_index for g in grabs],
        "grab_gaps_us": [abs(g.timestamp_us - g.color_timestamp_us) for g in grabs],
        "top_row_mm": sorted({int(v) for v in grabs[0].depth_mm[0]}),
        "shape": list(grabs[0].rgb.shape),
        "streamed_distinct": len(seen),
        "streamed_after": streamed.frame_index > grabs[-1].frame_index,
        "state_while_streaming": state,
        "state_after_close": camera.connection.state,
    }))
    """
)


def test_dummy_device_opens_grabs_and_streams():
    result = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=45, cwd=ROOT
    )
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    indices = out["grab_indices"]
    assert indices == sorted(indices) and len(set(indices)) == 3  # each grab is a fresh pair
    assert all(gap <= 16_666 for gap in out["grab_gaps_us"])  # paired within half a frame
    assert out["top_row_mm"] == [2000]  # the Dummy's picture: a 2000 mm top row
    assert out["shape"] == [240, 320, 3]
    assert out["streamed_distinct"] >= 5 and out["streamed_after"]
    assert out["state_while_streaming"] == "streaming"
    assert out["state_after_close"] == "disconnected"
