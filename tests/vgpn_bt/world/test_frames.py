"""Frames: Pose2D <-> 4x4, T_map_base from odometry, T_base_camera from a config."""

import math
from dataclasses import dataclass

import numpy as np
import pytest

from vgpn_bt.world.frames import (
    FrameError,
    Pose2D,
    T_base_camera,
    T_map_base,
    invert_transform,
    matrix_to_pose,
    pose_to_matrix,
    transform_points,
    wrap_angle,
)


@dataclass(frozen=True)
class Odometry:
    x: float
    y: float
    theta: float


def test_pose_matrix_round_trip():
    pose = Pose2D(1.0, -2.0, 2.5)
    matrix = pose_to_matrix(pose)
    assert matrix.shape == (4, 4)
    back = matrix_to_pose(matrix)
    assert (back.x, back.y, back.theta) == pytest.approx((1.0, -2.0, 2.5))
    # A point 1 m ahead of the pose.
    ahead = transform_points(matrix, np.array([1.0, 0.0, 0.0]))
    assert ahead == pytest.approx([1.0 + math.cos(2.5), -2.0 + math.sin(2.5), 0.0])


def test_compose_inverse_relative():
    a = Pose2D(1.0, 2.0, math.pi / 2)
    b = Pose2D(1.0, 0.0, 0.0)
    c = a.compose(b)
    assert (c.x, c.y, c.theta) == pytest.approx((1.0, 3.0, math.pi / 2))
    identity = a.compose(a.inverse())
    assert (identity.x, identity.y, identity.theta) == pytest.approx((0, 0, 0), abs=1e-12)
    rel = c.relative_to(a)
    assert (rel.x, rel.y, rel.theta) == pytest.approx((1.0, 0.0, 0.0), abs=1e-12)
    assert pose_to_matrix(c) == pytest.approx(pose_to_matrix(a) @ pose_to_matrix(b))


def test_wrap_angle():
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_angle(-3 * math.pi / 2) == pytest.approx(math.pi / 2)
    assert wrap_angle(0.3) == pytest.approx(0.3)


def test_T_map_base_from_odometry_and_start_pose():
    odom = Odometry(1.0, 0.0, math.pi / 2)
    assert matrix_to_pose(T_map_base(odom)) == Pose2D(1.0, 0.0, math.pi / 2)
    start = pose_to_matrix(Pose2D(2.0, 3.0, math.pi))
    pose = matrix_to_pose(T_map_base(odom, T_map_odom=start))
    assert (pose.x, pose.y) == pytest.approx((1.0, 3.0))
    assert abs(wrap_angle(pose.theta + math.pi / 2)) < 1e-9


def test_default_camera_mount_looks_forward_and_up():
    transform = T_base_camera()
    assert transform[:3, 3] == pytest.approx([0.0, 0.0, 0.60])
    optical_z = transform[:3, 2]  # the viewing direction in the base frame
    assert optical_z == pytest.approx([math.cos(math.radians(15)), 0.0, math.sin(math.radians(15))])
    optical_x = transform[:3, 0]  # image right = robot's right
    assert optical_x == pytest.approx([0.0, -1.0, 0.0])
    assert np.linalg.det(transform[:3, :3]) == pytest.approx(1.0)


def test_mount_in_radians_equals_degrees():
    deg = T_base_camera({"xyz": [0.1, 0.0, 0.3], "rpy_deg": [0.0, 10.0, 5.0]})
    rad = T_base_camera({"xyz": [0.1, 0.0, 0.3], "rpy": [0.0, math.radians(10), math.radians(5)]})
    assert deg == pytest.approx(rad)
    # Positive pitch looks down.
    assert deg[2, 2] < 0.0


def test_matrix_config_and_inverse():
    given = T_base_camera()
    assert T_base_camera(given.tolist()) == pytest.approx(given)
    assert T_base_camera({"matrix": given}) == pytest.approx(given)
    assert invert_transform(given) @ given == pytest.approx(np.eye(4))


@pytest.mark.parametrize(
    "config",
    [
        {"xyz": [0, 0], "rpy": [0, 0, 0]},
        {"rpy": [0, 0, 0]},
        {"xyz": [0, 0, 0]},
        {"xyz": [0, 0, 0], "rpy": [0, 0, 0], "rpy_deg": [0, 0, 0]},
        {"xyz": [0, 0, 0], "rpy": [0, 0, 0], "height": 1},
        {"xyz": [0, 0, "high"], "rpy": [0, 0, 0]},
        np.eye(3),
        np.diag([1.0, 1.0, -1.0, 1.0]),
        "camera",
    ],
)
def test_bad_camera_configs(config):
    with pytest.raises(FrameError):
        T_base_camera(config)
