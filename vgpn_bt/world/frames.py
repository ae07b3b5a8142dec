"""Frames and transforms (DESIGN.md §3): planar poses, 4x4 homogeneous matrices, the camera mount.

Frames: ``map`` (floor z = 0, z up), ``base`` (robot centre on the floor, x forward, y left, z up),
``camera`` (optical: x right, y down, z forward). A transform ``T_<to>_<from>`` maps points from
``<from>`` into ``<to>``: ``p_map = T_map_base @ p_base``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

# The rotation from the camera body frame (x forward, y left, z up) to the optical frame
# (x right, y down, z forward): its columns are the optical axes written in the body frame.
R_BODY_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])

# DESIGN.md §4: the Xtion 0.60 m above the floor on the centre line, pitched up 15 degrees.
DEFAULT_CAMERA_MOUNT: dict[str, Any] = {"xyz": [0.0, 0.0, 0.60], "rpy_deg": [0.0, -15.0, 0.0]}


class FrameError(ValueError):
    """A transform or mount description that is not a valid rigid transform."""


def wrap_angle(angle: float) -> float:
    """An angle wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class Pose2D:
    """A planar pose: position (m) and heading (rad, counter-clockwise from x).

    Args:
        x, y: position in metres.
        theta: heading in radians.
    """

    x: float
    y: float
    theta: float = 0.0

    @property
    def xy(self) -> np.ndarray:
        """The position as a (2,) array."""
        return np.array([self.x, self.y])

    def distance_to(self, other: Pose2D) -> float:
        """Euclidean distance between the two positions (m)."""
        return math.hypot(other.x - self.x, other.y - self.y)

    def compose(self, other: Pose2D) -> Pose2D:
        """``self ⊕ other``: ``other`` expressed in this pose's frame, taken to the parent frame."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return Pose2D(
            x=self.x + c * other.x - s * other.y,
            y=self.y + s * other.x + c * other.y,
            theta=wrap_angle(self.theta + other.theta),
        )

    def inverse(self) -> Pose2D:
        """The pose of the parent frame's origin seen from this pose."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return Pose2D(
            x=-c * self.x - s * self.y, y=s * self.x - c * self.y, theta=wrap_angle(-self.theta)
        )

    def relative_to(self, frame: Pose2D) -> Pose2D:
        """This pose expressed in ``frame``'s coordinates."""
        return frame.inverse().compose(self)


class HasPlanarPose(Protocol):
    """Anything with ``x``, ``y``, ``theta`` (the Kobuki driver's Odometry, a Pose2D)."""

    x: float
    y: float
    theta: float


def rotation_z(yaw: float) -> np.ndarray:
    """A 3x3 rotation about z."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """A 3x3 rotation from fixed-axis roll (x), pitch (y), yaw (z): ``Rz(yaw) Ry(pitch) Rx(roll)``.

    ROS convention: a positive pitch tilts the x axis down toward -z.
    """
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    return rotation_z(yaw) @ ry @ rx


def make_transform(rotation: np.ndarray, translation: np.ndarray | list[float]) -> np.ndarray:
    """A 4x4 homogeneous transform from a 3x3 rotation and a (3,) translation."""
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = np.asarray(translation, dtype=float)
    return transform


def pose_to_matrix(pose: HasPlanarPose, *, z: float = 0.0) -> np.ndarray:
    """A planar pose as a 4x4 transform (rotation about z, translation (x, y, z)).

    Args:
        pose: anything with x, y, theta.
        z: height of the frame's origin (m).

    Returns:
        The 4x4 float array.
    """
    return make_transform(rotation_z(pose.theta), [pose.x, pose.y, z])


def matrix_to_pose(transform: np.ndarray) -> Pose2D:
    """The planar part of a 4x4 transform: (x, y) and the heading of its x axis.

    Raises:
        FrameError: the array is not 4x4.
    """
    transform = np.asarray(transform, dtype=float)
    if transform.shape != (4, 4):
        raise FrameError(f"expected a 4x4 transform, got shape {transform.shape}")
    return Pose2D(
        x=float(transform[0, 3]),
        y=float(transform[1, 3]),
        theta=math.atan2(transform[1, 0], transform[0, 0]),
    )


def T_map_base(odometry: HasPlanarPose, *, T_map_odom: np.ndarray | None = None) -> np.ndarray:
    """The robot's base frame in the map, from wheel odometry.

    Args:
        odometry: the odometry pose (x, y, theta in the odom frame), e.g. the driver's Odometry.
        T_map_odom: where the odom frame sits in the map (the robot's start pose); identity if
            the odometry was reset at the map origin.

    Returns:
        The 4x4 ``T_map_base``.
    """
    T_odom_base = pose_to_matrix(odometry)
    return T_odom_base if T_map_odom is None else np.asarray(T_map_odom, float) @ T_odom_base


def _rigid(transform: np.ndarray, *, what: str) -> np.ndarray:
    if transform.shape != (4, 4):
        raise FrameError(f"{what}: expected a 4x4 transform, got shape {transform.shape}")
    if not np.all(np.isfinite(transform)):
        raise FrameError(f"{what}: contains non-finite values")
    rotation = transform[:3, :3]
    if not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-6) or not np.isclose(
        np.linalg.det(rotation), 1.0, atol=1e-6
    ):
        raise FrameError(f"{what}: the 3x3 block is not a rotation")
    if not np.allclose(transform[3], [0.0, 0.0, 0.0, 1.0]):
        raise FrameError(f"{what}: the last row must be [0, 0, 0, 1]")
    return transform


def _vector(mount: Mapping[str, Any], key: str, *, size: int) -> np.ndarray:
    value = mount[key]
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise FrameError(f"T_base_camera.{key}: expected {size} numbers, got {value!r}") from error
    if array.shape != (size,) or not np.all(np.isfinite(array)):
        raise FrameError(f"T_base_camera.{key}: expected {size} numbers, got {value!r}")
    return array


def T_base_camera(config: Mapping[str, Any] | np.ndarray | list | None = None) -> np.ndarray:
    """The camera's optical frame in the base frame, from the robot config.

    Args:
        config: either a 4x4 matrix (nested lists or array, already ``T_base_camera`` of the
            optical frame), or a mount mapping with ``xyz`` [x, y, z] (m) and one of ``rpy``
            [roll, pitch, yaw] (rad) or ``rpy_deg`` (degrees) giving the camera *body* frame
            (x forward, z up; positive pitch looks down) in the base frame; the optical rotation
            is appended. None gives the default mount (0.60 m high, pitched up 15 degrees).

    Returns:
        The 4x4 ``T_base_camera``.

    Raises:
        FrameError: a missing/extra key, a wrong-sized vector, or a matrix that is not rigid.
    """
    if config is None:
        config = DEFAULT_CAMERA_MOUNT
    if not isinstance(config, Mapping):
        try:
            matrix = np.asarray(config, dtype=float)
        except (TypeError, ValueError) as error:
            raise FrameError(f"T_base_camera: not a 4x4 matrix: {config!r}") from error
        return _rigid(matrix, what="T_base_camera")
    if "matrix" in config:
        return T_base_camera(config["matrix"])
    unknown = set(config) - {"xyz", "rpy", "rpy_deg"}
    if unknown:
        raise FrameError(f"T_base_camera: unknown key(s) {sorted(unknown)}")
    if "xyz" not in config:
        raise FrameError("T_base_camera: missing key 'xyz'")
    if ("rpy" in config) == ("rpy_deg" in config):
        raise FrameError("T_base_camera: give exactly one of 'rpy' (rad) or 'rpy_deg'")
    xyz = _vector(config, "xyz", size=3)
    if "rpy" in config:
        rpy = _vector(config, "rpy", size=3)
    else:
        rpy = np.radians(_vector(config, "rpy_deg", size=3))
    rotation = rotation_rpy(*rpy) @ R_BODY_OPTICAL
    return make_transform(rotation, xyz)


def invert_transform(transform: np.ndarray) -> np.ndarray:
    """The inverse of a rigid 4x4 transform."""
    rotation = transform[:3, :3]
    inverse = np.eye(4)
    inverse[:3, :3] = rotation.T
    inverse[:3, 3] = -rotation.T @ transform[:3, 3]
    return inverse


def transform_points(transform: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 4x4 transform to (..., 3) points."""
    points = np.asarray(points, dtype=float)
    return points @ transform[:3, :3].T + transform[:3, 3]
