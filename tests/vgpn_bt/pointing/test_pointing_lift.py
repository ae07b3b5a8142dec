"""Keypoint lifting: windowed medians, outliers against the body, image edges; the 2D arm guide."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drivers.xtion.frame import Intrinsics, RgbdFrame
from vgpn_bt.perception.keypoints import Keypoint, Person
from vgpn_bt.pointing import PointingConfig
from vgpn_bt.pointing.lift import keypoint_depth_m, lift_keypoints, window_depths_m
from vgpn_bt.pointing.ray import floor_intersection, pointing_arm_2d

INTRINSICS = Intrinsics(fx=500.0, fy=500.0, cx=79.5, cy=59.5, width=160, height=120)


def frame(depth_mm: np.ndarray) -> RgbdFrame:
    return RgbdFrame(
        rgb=np.zeros((120, 160, 3), np.uint8), depth_mm=depth_mm.astype(np.uint16),
        intrinsics=INTRINSICS,
    )  # fmt: skip


def test_window_ignores_invalid_pixels_and_clips_at_the_border():
    depth = np.zeros((120, 160), np.uint16)
    depth[0:2, 0:2] = 1500
    values = window_depths_m(depth, 0.2, 0.4, 3)
    np.testing.assert_allclose(values, [1.5] * 4)
    assert window_depths_m(depth, -5.0, 10.0, 3).size == 0
    assert window_depths_m(depth, 160.0, 10.0, 3).size == 0
    assert window_depths_m(depth, float("nan"), 10.0, 3).size == 0  # projected from behind


def test_outliers_against_the_body_are_rejected_before_the_median():
    depth = np.full((120, 160), 2000, np.uint16)
    depth[50:57, 70:74] = 5000  # more than half the window sees the wall behind the wrist
    config = PointingConfig(depth_window_half_px=3)
    assert keypoint_depth_m(frame(depth), 71.0, 53.0, body_m=2.0, config=config) == 2.0
    # Without the body prior the median would be the wall.
    assert np.median(window_depths_m(depth, 71.0, 53.0, 3)) == 5.0
    holes = np.zeros((120, 160), np.uint16)
    holes[53, 71] = 2000
    assert keypoint_depth_m(frame(holes), 71.0, 53.0, body_m=2.0, config=config) is None


def test_lifted_points_deproject_exactly():
    depth = np.full((120, 160), 2500, np.uint16)
    person = Person(keypoints={
        "neck": Keypoint(80.0, 40.0, 0.9), "right_wrist": Keypoint(30.0, 90.0, 0.9),
        "left_wrist": Keypoint(300.0, 90.0, 0.9),  # outside the image: no depth
        "nose": Keypoint(80.0, 20.0, 0.01),  # below the confidence floor
    })  # fmt: skip
    points, body = lift_keypoints(
        person, frame(depth), ["right_wrist", "left_wrist", "nose"], config=PointingConfig()
    )
    assert body == 2.5
    assert set(points) == {"right_wrist"}
    skin = np.array([(30 - 79.5) * 2.5 / 500, (90 - 59.5) * 2.5 / 500, 2.5])
    # The wrist's centre is 2.5 cm behind the skin the sensor sees, on the same line of sight.
    np.testing.assert_allclose(points["right_wrist"], skin * (1 + 0.025 / np.linalg.norm(skin)))
    bare = PointingConfig(joint_depth_offsets_m={})
    points, _ = lift_keypoints(person, frame(depth), ["right_wrist"], config=bare)
    np.testing.assert_allclose(points["right_wrist"], skin)


def test_floor_intersection_is_exact_and_refuses_bad_rays():
    origin, direction = np.array([1.0, 2.0, 1.5]), np.array([0.6, 0.0, -0.8])
    point, _ = floor_intersection(origin, direction, max_range_m=5)
    np.testing.assert_allclose(point, [1.0 + 1.5 * 0.75, 2.0, 0.0])
    level, reason = floor_intersection(np.array([0, 0, 1.5]), np.array([1.0, 0, 0]), max_range_m=5)
    assert level is None and "level or up" in reason
    under, reason = floor_intersection(np.array([0, 0, -0.1]), np.array([0, 0, -1]), max_range_m=5)
    assert under is None and "not above the floor" in reason


def test_the_2d_guide_picks_the_raised_arm():
    k = {
        "neck": Keypoint(100, 60, 1),
        "right_hip": Keypoint(90, 140, 1), "left_hip": Keypoint(110, 140, 1),
        "right_eye": Keypoint(95, 30, 1), "left_eye": Keypoint(105, 30, 1),
        "right_wrist": Keypoint(85, 130, 1), "left_wrist": Keypoint(170, 60, 1),
    }  # fmt: skip
    arm, angle = pointing_arm_2d(Person(keypoints=k))
    assert arm == "left"
    assert angle == pytest.approx(math.acos(30 / math.hypot(65, 30)))  # to neck -> mid-hip
    assert pointing_arm_2d(Person(keypoints={"nose": Keypoint(1, 1, 1)})) is None
