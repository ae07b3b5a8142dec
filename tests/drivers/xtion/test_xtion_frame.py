"""RgbdFrame and Intrinsics: the reference intrinsics, deprojection of pixels and whole frames."""

from __future__ import annotations

import numpy as np
import pytest

from drivers.xtion.frame import Intrinsics, RgbdFrame


def test_default_intrinsics_match_openni2_camera():
    vga = Intrinsics.from_fov(width=640, height=480)
    assert vga.fx == pytest.approx(570.342, abs=0.01)
    assert vga.fy == vga.fx
    assert (vga.cx, vga.cy) == (319.5, 239.5)
    qvga = Intrinsics.from_fov(width=320, height=240)
    assert qvga.fx == pytest.approx(285.171, abs=0.01)
    assert (qvga.cx, qvga.cy) == (159.5, 119.5)


def test_deproject_inverts_project():
    intr = Intrinsics.from_fov(width=640, height=480)
    points = np.array([[0.3, -0.2, 1.5], [-1.0, 0.5, 3.2], [0.0, 0.0, 0.8]])
    pixels = intr.project(points)
    back = intr.deproject(pixels[:, 0], pixels[:, 1], points[:, 2])
    assert np.allclose(back, points)
    # The principal point looks straight ahead; x grows right, y grows down (optical frame).
    assert np.allclose(intr.deproject(319.5, 239.5, 2.0), [0.0, 0.0, 2.0])
    right_low = intr.deproject(419.5, 339.5, 2.0)
    assert right_low[0] > 0 and right_low[1] > 0


def _frame(depth: np.ndarray) -> RgbdFrame:
    h, w = depth.shape
    rgb = np.zeros((h, w, 3), np.uint8)
    rgb[..., 0] = np.arange(w, dtype=np.uint8)[None, :]
    return RgbdFrame(rgb=rgb, depth_mm=depth, intrinsics=Intrinsics.from_fov(width=w, height=h))


def test_deproject_pixel_reads_depth_and_rejects_holes():
    depth = np.zeros((4, 6), np.uint16)
    depth[2, 3] = 2500
    frame = _frame(depth)
    point = frame.deproject_pixel(3, 2)
    assert point is not None and point[2] == pytest.approx(2.5)
    assert np.allclose(point, frame.intrinsics.deproject(3, 2, 2.5))
    assert frame.deproject_pixel(3.2, 1.8) is not None  # sub-pixel keypoints round to a pixel
    assert frame.deproject_pixel(0, 0) is None
    with pytest.raises(ValueError, match="outside"):
        frame.deproject_pixel(6, 0)


def test_point_cloud_skips_invalid_depth_and_keeps_colours():
    depth = np.zeros((3, 4), np.uint16)
    depth[0, 1] = 1000
    depth[2, 3] = 3000
    frame = _frame(depth)
    cloud = frame.point_cloud()
    assert cloud.shape == (2, 3)
    assert np.allclose(cloud[:, 2], [1.0, 3.0])
    points, colours = frame.colored_point_cloud()
    assert np.allclose(points, cloud)
    assert colours[:, 0].tolist() == [1, 3]


def test_frame_rejects_mismatched_images():
    intr = Intrinsics.from_fov(width=4, height=3)
    with pytest.raises(ValueError, match="depth_mm"):
        RgbdFrame(
            rgb=np.zeros((3, 4, 3), np.uint8),
            depth_mm=np.zeros((3, 4), np.float32),
            intrinsics=intr,
        )
    with pytest.raises(ValueError, match="rgb"):
        RgbdFrame(
            rgb=np.zeros((4, 3, 3), np.uint8), depth_mm=np.zeros((3, 4), np.uint16), intrinsics=intr
        )
