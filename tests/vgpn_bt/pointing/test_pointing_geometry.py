"""Pointing geometry with analytic answers: known 3D eyes and wrists, known camera poses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drivers.xtion.frame import Intrinsics, RgbdFrame
from vgpn_bt.perception.keypoints import Keypoint, Person
from vgpn_bt.pointing import (
    NoDepth,
    NoPerson,
    NotPointing,
    PointingConfig,
    RayMissesFloor,
    estimate_pointing,
)
from vgpn_bt.pointing.config import JOINT_DEPTH_OFFSETS_M

INTRINSICS = Intrinsics.from_fov(width=640, height=480)
WALL_MM = 7000  # background behind the person
DISK_PX = 6  # radius of the depth patch drawn at each keypoint


def camera_pose(x: float, y: float, yaw: float, *, height: float = 0.6, pitch_up: float = 0.26):
    """T_map_camera of a camera at (x, y, height) looking along yaw, pitched up (optical frame)."""
    optical = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # columns: x, y, z
    cp, sp = math.cos(pitch_up), math.sin(pitch_up)
    pitch = np.array([[cp, 0.0, -sp], [0.0, 1.0, 0.0], [sp, 0.0, cp]])  # about map y, nose up
    cy, sy = math.cos(yaw), math.sin(yaw)
    yaw_m = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    T = np.eye(4)
    T[:3, :3] = yaw_m @ pitch @ optical
    T[:3, 3] = (x, y, height)
    return T


def standing_person(
    T_map_camera: np.ndarray,
    distance: float,
    *,
    right_wrist: tuple[float, float, float] | None = None,
    left_wrist: tuple[float, float, float] | None = None,
    lateral: float = 0.0,
) -> dict[str, np.ndarray]:
    """Map-frame joints of a person facing the camera ``distance`` m ahead along its axis.

    Wrists default to hanging by the body; given wrists are offsets (forward towards the camera,
    left in the camera's view, up) from the shoulder of that side.
    """
    camera = T_map_camera[:3, 3]
    forward = T_map_camera[:3, 2].copy()
    forward[2] = 0.0
    forward /= np.linalg.norm(forward)
    left = np.array([-forward[1], forward[0], 0.0])  # camera's left in the map
    centre = camera + distance * forward + lateral * left
    centre[2] = 0.0
    # The person faces the camera, so the person's right is the camera's left.
    def at(side: float, up: float, towards: float = 0.0) -> np.ndarray:
        return centre + side * left + up * np.array([0.0, 0.0, 1.0]) - towards * forward

    joints = {
        "nose": at(0.0, 1.58, 0.08),
        "right_eye": at(0.032, 1.62, 0.06),
        "left_eye": at(-0.032, 1.62, 0.06),
        "neck": at(0.0, 1.45),
        "right_shoulder": at(0.19, 1.42),
        "left_shoulder": at(-0.19, 1.42),
        "right_hip": at(0.11, 0.95),
        "left_hip": at(-0.11, 0.95),
        "right_wrist": at(0.24, 0.80),
        "left_wrist": at(-0.24, 0.80),
    }
    for name, offset in (("right_wrist", right_wrist), ("left_wrist", left_wrist)):
        if offset is not None:
            shoulder = joints[name.replace("wrist", "shoulder")]
            side = 1.0 if name.startswith("right") else -1.0
            fwd, lat, up = offset
            joints[name] = shoulder + side * lat * left + up * np.array([0, 0, 1.0]) - fwd * forward
    return joints


def surface(name: str, joint_camera: np.ndarray) -> np.ndarray:
    """The skin point the sensor sees in front of a joint, on the same line of sight."""
    offset = JOINT_DEPTH_OFFSETS_M.get(name, 0.0)
    return joint_camera * (1.0 - offset / np.linalg.norm(joint_camera))


def quantise(joints: dict[str, np.ndarray], T_map_camera: np.ndarray) -> dict[str, np.ndarray]:
    """Move each joint along its line of sight so that its skin's depth is a whole millimetre."""
    T_camera_map = np.linalg.inv(T_map_camera)
    out = {}
    for name, p in joints.items():
        skin = surface(name, T_camera_map[:3, :3] @ p + T_camera_map[:3, 3])
        skin = skin * (round(skin[2] * 1000.0) / 1000.0) / skin[2]
        offset = JOINT_DEPTH_OFFSETS_M.get(name, 0.0)
        pc = skin * (1.0 + offset / np.linalg.norm(skin))
        out[name] = T_map_camera[:3, :3] @ pc + T_map_camera[:3, 3]
    return out


def render(
    people_joints: list[dict[str, np.ndarray]], T_map_camera: np.ndarray
) -> tuple[list[Person], np.ndarray]:
    """Project joints to keypoints and draw a depth disk at each (nearest wins) over a wall."""
    T_camera_map = np.linalg.inv(T_map_camera)
    depth = np.full((INTRINSICS.height, INTRINSICS.width), WALL_MM, dtype=np.uint16)
    vv, uu = np.mgrid[0 : INTRINSICS.height, 0 : INTRINSICS.width]
    people = []
    for joints in people_joints:
        keypoints = {}
        for name, p in joints.items():
            pc = T_camera_map[:3, :3] @ p + T_camera_map[:3, 3]
            u, v = INTRINSICS.project(pc)
            keypoints[name] = Keypoint(u=float(u), v=float(v), confidence=0.9)
            disk = (uu - round(u)) ** 2 + (vv - round(v)) ** 2 <= DISK_PX**2
            z_mm = np.uint16(round(surface(name, pc)[2] * 1000.0))
            depth[disk] = np.minimum(depth[disk], z_mm)
        people.append(Person(keypoints=keypoints, score=1.0))
    return people, depth


def frame_of(depth: np.ndarray) -> RgbdFrame:
    rgb = np.zeros((INTRINSICS.height, INTRINSICS.width, 3), dtype=np.uint8)
    return RgbdFrame(rgb=rgb, depth_mm=depth, intrinsics=INTRINSICS)


def analytic_floor_point(eye: np.ndarray, wrist: np.ndarray) -> np.ndarray:
    direction = wrist - eye
    t = -eye[2] / direction[2]
    return (eye + t * direction)[:2]


def pointing_right_arm(T, distance=2.5, **kwargs):
    # Arm stretched 0.6 m towards the camera and down 0.35 m: points at the floor in between.
    return quantise(standing_person(T, distance, right_wrist=(0.55, 0.05, -0.30), **kwargs), T)


@pytest.mark.parametrize(
    ("x", "y", "yaw"), [(0.0, 0.0, 0.0), (1.5, -2.0, math.pi / 2), (-3.0, 4.0, -2.5)]
)
def test_floor_point_matches_the_analytic_intersection(x, y, yaw):
    T = camera_pose(x, y, yaw)
    joints = pointing_right_arm(T)
    people, depth = render([joints], T)
    result = estimate_pointing(people, frame_of(depth), T)
    expected = analytic_floor_point(joints["right_eye"], joints["right_wrist"])
    assert result.arm == "right"
    assert result.person_index == 0
    np.testing.assert_allclose(result.floor_point, expected, atol=1e-6)
    np.testing.assert_allclose(result.ray_origin, joints["right_eye"], atol=1e-6)
    unit = joints["right_wrist"] - joints["right_eye"]
    np.testing.assert_allclose(result.ray_direction, unit / np.linalg.norm(unit), atol=1e-6)
    assert np.linalg.norm(result.ray_direction) == pytest.approx(1.0)
    assert result.range_m == pytest.approx(np.linalg.norm(expected - joints["right_eye"][:2]))


def test_left_arm_is_chosen_when_it_is_raised_higher():
    T = camera_pose(0.0, 0.0, 0.0)
    joints = quantise(
        standing_person(T, 2.5, right_wrist=(0.3, 0.05, -0.5), left_wrist=(0.55, 0.1, -0.2)), T
    )
    people, depth = render([joints], T)
    result = estimate_pointing(people, frame_of(depth), T)
    assert result.arm == "left"
    np.testing.assert_allclose(
        result.floor_point, analytic_floor_point(joints["left_eye"], joints["left_wrist"]),
        atol=1e-6,
    )  # fmt: skip
    down = np.array([0.0, 0.0, -1.0])
    body_down = (joints["right_hip"] + joints["left_hip"]) / 2 - joints["neck"]
    body_down /= np.linalg.norm(body_down)
    np.testing.assert_allclose(body_down, down, atol=5e-3)  # mm quantisation tilts it
    assert result.angle_rad == pytest.approx(
        math.acos(np.dot(result.ray_direction, body_down)), abs=1e-6
    )


def test_hanging_arms_are_not_pointing_and_the_threshold_is_configurable():
    T = camera_pose(0.0, 0.0, 0.0)
    joints = quantise(standing_person(T, 2.5), T)
    people, depth = render([joints], T)
    with pytest.raises(NotPointing) as failure:
        estimate_pointing(people, frame_of(depth), T)
    assert failure.value.prompt == "where_pointing"
    eye, wrist = joints["right_eye"], joints["right_wrist"]
    angle = math.acos(-(wrist - eye)[2] / np.linalg.norm(wrist - eye))
    loose = PointingConfig(not_pointing_angle_rad=angle - 0.01)
    assert estimate_pointing(people, frame_of(depth), T, config=loose).arm in ("right", "left")


def test_up_pointing_and_far_rays_miss_the_floor():
    T = camera_pose(0.0, 0.0, 0.0)
    up = quantise(standing_person(T, 2.5, right_wrist=(0.5, 0.1, 0.25)), T)
    people, depth = render([up], T)
    with pytest.raises(RayMissesFloor) as failure:
        estimate_pointing(people, frame_of(depth), T)
    assert failure.value.prompt == "ray_misses_floor"
    assert "up" in str(failure.value)

    joints = pointing_right_arm(T)
    people, depth = render([joints], T)
    reach = np.linalg.norm(
        analytic_floor_point(joints["right_eye"], joints["right_wrist"]) - joints["right_eye"][:2]
    )
    with pytest.raises(RayMissesFloor, match="beyond"):
        short = PointingConfig(max_range_m=reach - 0.1)
        estimate_pointing(people, frame_of(depth), T, config=short)


def test_depth_holes_and_background_in_the_window_are_handled():
    T = camera_pose(0.0, 0.0, 0.0)
    joints = pointing_right_arm(T)
    people, depth = render([joints], T)
    wrist = people[0].keypoints["right_wrist"]
    u, v = round(wrist.u), round(wrist.v)
    holed = depth.copy()
    holed[v - 1 : v + 2, u - 1 : u + 2] = 0  # a small hole right at the wrist
    holed[v - 3 : v + 4, u + 2 : u + 4] = WALL_MM  # and wall seen past the wrist's edge
    result = estimate_pointing(people, frame_of(holed), T)
    expected = analytic_floor_point(joints["right_eye"], joints["right_wrist"])
    np.testing.assert_allclose(result.floor_point, expected, atol=1e-6)

    holed[v - 8 : v + 9, u - 8 : u + 9] = 0  # the whole wrist is a hole
    with pytest.raises((NoDepth, NotPointing)) as failure:
        estimate_pointing(people, frame_of(holed), T)
    # The left arm still has depth but hangs: the person is seen, not pointing.
    assert isinstance(failure.value, NotPointing)
    holed[:, :] = 0
    with pytest.raises(NoDepth) as no_depth:
        estimate_pointing(people, frame_of(holed), T)
    assert no_depth.value.prompt == "no_depth"


def test_nobody_or_no_eyes_and_wrists_means_no_person():
    T = camera_pose(0.0, 0.0, 0.0)
    frame = frame_of(np.full((480, 640), WALL_MM, dtype=np.uint16))
    with pytest.raises(NoPerson) as failure:
        estimate_pointing([], frame, T)
    assert failure.value.prompt == "cant_see_you"
    head_only = Person(
        keypoints={"nose": Keypoint(320, 100, 0.9), "right_eye": Keypoint(310, 95, 0.9)}
    )
    with pytest.raises(NoPerson):
        estimate_pointing([head_only], frame, T)


def test_with_several_people_the_pointer_is_chosen():
    T = camera_pose(0.0, 0.0, 0.0)
    idle = quantise(standing_person(T, 2.0, lateral=0.5), T)
    pointer = quantise(standing_person(T, 3.0, lateral=-0.8, right_wrist=(0.55, 0.0, -0.3)), T)
    people, depth = render([idle, pointer], T)
    result = estimate_pointing(people, frame_of(depth), T)
    assert result.person_index == 1
    np.testing.assert_allclose(
        result.floor_point, analytic_floor_point(pointer["right_eye"], pointer["right_wrist"]),
        atol=1e-6,
    )  # fmt: skip

    # Two people pointing: the larger angle wins...
    low = quantise(standing_person(T, 2.0, lateral=0.5, right_wrist=(0.45, 0.0, -0.45)), T)
    people, depth = render([low, pointer], T)
    assert estimate_pointing(people, frame_of(depth), T).person_index == 1
    # ...and with equal angles, the nearer person.
    near = quantise(standing_person(T, 2.0, lateral=0.5, right_wrist=(0.55, 0.0, -0.3)), T)
    people, depth = render([pointer, near], T)
    result = estimate_pointing(people, frame_of(depth), T)
    assert result.person_index == 1
    assert result.body_depth_m == pytest.approx(2.0, abs=0.3)


def test_bad_frames_and_transforms_are_refused():
    with pytest.raises(ValueError, match="depth_mm must be 480x640"):
        RgbdFrame(
            rgb=np.zeros((480, 640, 3), np.uint8),
            depth_mm=np.zeros((240, 320), np.uint16),
            intrinsics=INTRINSICS,
        )
    T = camera_pose(0.0, 0.0, 0.0)
    people, depth = render([pointing_right_arm(T)], T)
    with pytest.raises(ValueError, match="4x4"):
        estimate_pointing(people, frame_of(depth), T[:3])
    skewed = T.copy()
    skewed[:3, :3] *= 2.0
    with pytest.raises(ValueError, match="rigid"):
        estimate_pointing(people, frame_of(depth), skewed)
