"""Synthetic RGB-D content for the Xtion tests: shaped like real frames, different every frame."""

from __future__ import annotations

import numpy as np
import pytest

from drivers.xtion.frame import Intrinsics, RgbdFrame


def synthetic_frames(
    count: int, *, width: int = 640, height: int = 480, seed: int = 0, period_us: int = 33_333
) -> list[RgbdFrame]:
    """Frames with a floor ramp, a box with sharp edges, invalid holes and textured colour."""
    rng = np.random.default_rng(seed)
    intrinsics = Intrinsics.from_fov(width=width, height=height)
    rows, cols = np.mgrid[0:height, 0:width]
    frames = []
    for k in range(count):
        depth = 800 + rows * 9 + (cols // 7)  # a ramp: small steps, 16z's common case
        x0 = 40 + 13 * k
        depth[height // 4 : height // 2, x0 : x0 + width // 4] = 1234 + k  # an edge: big steps
        depth = depth + rng.integers(-3, 4, depth.shape)  # sensor noise
        depth[rng.random(depth.shape) < 0.03] = 0  # holes
        depth[:, :8] = 0  # the Xtion's invalid left band
        depth = np.clip(depth, 0, 10_000).astype(np.uint16)
        rgb = np.stack(
            ((cols * 255) // width, (rows * 255) // height, (cols + rows + 7 * k) % 256), axis=-1
        ).astype(np.uint8)
        rgb = (rgb + rng.integers(0, 8, rgb.shape)).astype(np.uint8)
        frames.append(
            RgbdFrame(
                rgb=rgb,
                depth_mm=depth,
                intrinsics=intrinsics,
                timestamp_us=k * period_us,
                frame_index=k + 1,
                color_timestamp_us=k * period_us + 250,
                color_frame_index=k + 1,
            )
        )
    return frames


@pytest.fixture
def frames() -> list[RgbdFrame]:
    """Four 640×480 frames."""
    return synthetic_frames(4)


@pytest.fixture
def make_frames():
    """The synthetic frame factory, for tests that need other sizes or counts."""
    return synthetic_frames
