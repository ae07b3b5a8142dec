"""Video modes (parsing, refusal with the supported list) and depth/colour pairing."""

from __future__ import annotations

import numpy as np
import pytest

from drivers.xtion.modes import UnsupportedMode, VideoMode, choose_mode
from drivers.xtion.pairing import FramePairer, StreamFrame


def test_mode_parsing():
    assert VideoMode.parse("640x480@30", default_format="DEPTH_1_MM") == VideoMode(
        640, 480, 30, "DEPTH_1_MM"
    )
    assert VideoMode.parse("320x240@60 DEPTH_100_UM", default_format="DEPTH_1_MM").fps == 60
    with pytest.raises(ValueError, match="WIDTHxHEIGHT"):
        VideoMode.parse("640*480", default_format="RGB888")
    with pytest.raises(ValueError, match="unknown pixel format"):
        VideoMode(640, 480, 30, "BGR")


def test_unsupported_mode_lists_what_is_offered():
    offered = [VideoMode(320, 240, 30, "DEPTH_1_MM"), VideoMode(640, 480, 30, "DEPTH_1_MM")]
    assert choose_mode(offered[1], offered, stream="depth") == offered[1]
    with pytest.raises(UnsupportedMode) as caught:
        choose_mode(VideoMode(1280, 1024, 15, "DEPTH_1_MM"), offered, stream="depth")
    message = str(caught.value)
    assert "1280x1024@15" in message
    assert "320x240@30 DEPTH_1_MM" in message and "640x480@30 DEPTH_1_MM" in message


def _item(ts: int, index: int) -> StreamFrame:
    return StreamFrame(image=np.zeros(1), timestamp_us=ts, frame_index=index)


def test_pairs_by_nearest_timestamp_within_tolerance():
    pairer = FramePairer(tolerance_us=16_000)
    assert pairer.add_depth(_item(0, 1)) is None
    assert pairer.add_depth(_item(33_000, 2)) is None
    depth, color = pairer.add_color(_item(30_000, 1))
    assert depth.frame_index == 2 and color.frame_index == 1
    # Depth 1 was older than the match: it can no longer pair and is gone.
    assert pairer.add_color(_item(1_000, 2)) is None


def test_no_pair_beyond_tolerance_and_colour_first():
    pairer = FramePairer(tolerance_us=5_000)
    assert pairer.add_color(_item(100_000, 7)) is None
    assert pairer.add_depth(_item(110_000, 9)) is None
    depth, color = pairer.add_depth(_item(101_000, 10))
    assert (depth.frame_index, color.frame_index) == (10, 7)
