"""The person's pointing geometry: the eye→wrist ray is the pointing ray."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vgpn_bt.perception.keypoints import COCO18
from vgpn_bt.sim.person import PersonError, SimPerson

TARGETS = [(1.0, -1.5), (0.5, 1.0), (3.0, 0.2), (-1.0, -2.5), (2.2, 2.2)]


def floor_hit(origin: np.ndarray, through: np.ndarray) -> np.ndarray:
    direction = through - origin
    t = -origin[2] / direction[2]
    return origin[:2] + t * direction[:2]


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("arm", ["left", "right", None])
@pytest.mark.parametrize("height", [1.55, 1.70, 1.90])
def test_the_eye_wrist_ray_passes_through_the_target(target, arm, height):
    person = SimPerson(position=(2.0, 0.5), yaw=2.5, height=height)
    person.point_at(target, arm=arm)
    side = person.pointing.arm
    joints = person.joints_map()
    hit = floor_hit(joints[f"{side}_eye"], joints[f"{side}_wrist"])
    assert np.linalg.norm(hit - np.asarray(target)) < 0.01
    assert person.floor_point() == pytest.approx(target, abs=0.01)
    # The arm is straight and of its full length.
    shoulder, elbow, wrist = (joints[f"{side}_{j}"] for j in ("shoulder", "elbow", "wrist"))
    reach = np.linalg.norm(wrist - shoulder)
    assert reach == pytest.approx(np.linalg.norm(elbow - shoulder) + np.linalg.norm(wrist - elbow))
    assert reach == pytest.approx((0.186 + 0.146) * height)


def angles(vector: np.ndarray) -> tuple[float, float]:
    return math.atan2(vector[1], vector[0]), math.atan2(vector[2], math.hypot(*vector[:2]))


@pytest.mark.parametrize("error_deg", [(5.0, 0.0), (-12.0, 0.0), (0.0, 4.0), (8.0, -6.0)])
def test_the_pointing_error_deflects_the_ray_by_that_angle(error_deg):
    person = SimPerson(position=(0.0, 0.0), yaw=0.0)
    target = (2.0, 1.0)
    person.point_at(target, arm="left", error_rad=tuple(math.radians(e) for e in error_deg))
    joints = person.joints_map()
    eye, wrist = joints["left_eye"], joints["left_wrist"]
    exact_az, exact_el = angles(np.array([*target, 0.0]) - eye)
    az, el = angles(wrist - eye)
    assert math.degrees(az - exact_az) == pytest.approx(error_deg[0], abs=1e-6)
    assert math.degrees(el - exact_el) == pytest.approx(error_deg[1], abs=1e-6)
    hit = floor_hit(eye, wrist)
    moved = np.linalg.norm(hit - np.asarray(target))
    assert (moved > 0.05) == any(error_deg)


def test_the_default_arm_is_on_the_targets_side():
    person = SimPerson(position=(0.0, 0.0), yaw=0.0)  # facing +x: left is +y
    person.point_at((2.0, 1.0))
    assert person.pointing.arm == "left"
    person.point_at((2.0, -1.0))
    assert person.pointing.arm == "right"


def down_angle(person: SimPerson, side: str) -> float:
    joints = person.joints_map()
    ray = joints[f"{side}_wrist"] - joints[f"{side}_eye"]
    return math.degrees(math.acos(-ray[2] / np.linalg.norm(ray)))


def test_without_a_target_both_arms_hang_and_the_pointing_arm_is_raised():
    person = SimPerson(position=(0.0, 0.0), yaw=1.0)
    assert person.floor_point() is None
    for side in ("left", "right"):
        assert down_angle(person, side) < 25.0
        z = {joint: person.joints_map()[f"{side}_{joint}"][2] for joint in ("wrist", "elbow")}
        assert z["wrist"] < z["elbow"] < person.shoulder(side)[2]
    person.point_at((2.0, 2.0), arm="right")
    assert down_angle(person, "right") > 40.0
    assert down_angle(person, "left") < 25.0
    person.hang_arms()
    assert person.pointing.target is None


def test_joints_are_the_coco18_set_at_body_proportions():
    person = SimPerson(position=(1.0, 2.0), yaw=0.0, height=1.70)
    joints = person.joints_map()
    assert tuple(joints) == COCO18
    assert joints["right_eye"][2] == pytest.approx(0.936 * 1.70)
    assert joints["left_shoulder"][1] > joints["right_shoulder"][1]  # facing +x: left is +y
    assert joints["nose"][0] > joints["neck"][0]  # the face is in front
    assert joints["left_ankle"][2] < joints["left_knee"][2] < joints["left_hip"][2]


def test_bad_requests_are_refused():
    person = SimPerson(position=(0.0, 0.0), yaw=0.0)
    with pytest.raises(PersonError, match="arm"):
        person.point_at((1.0, 1.0), arm="middle")
    with pytest.raises(PersonError, match="under"):
        person.point_at((0.01, 0.0))
    with pytest.raises(PersonError, match="height"):
        SimPerson(position=(0.0, 0.0), yaw=0.0, height=3.5)
