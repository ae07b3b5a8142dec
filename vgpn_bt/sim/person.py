"""The simulated person: an articulated body of capsules that points at the floor.

The paper recovers the pointing direction as the ray from an eye through the wrist of the same
side; this model is built so that this ray is exactly the pointing ray: given a floor target, the
pointing arm is straightened from the shoulder so that the wrist lies on the eye→target line
(optionally deflected by an angular error). The other arm hangs beside the body.

Body proportions are fractions of the standing height (anthropometric tables, Drillis & Contini),
so a 1.70 m person has eyes at 1.59 m, shoulders at 1.39 m and an arm (shoulder to wrist) of
0.56 m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vgpn_bt.perception.keypoints import COCO18
from vgpn_bt.sim.shapes import Capsule

ARMS = ("left", "right")

# Heights above the floor and lengths as fractions of the standing height.
_EYE_HEIGHT = 0.936
_SHOULDER_HEIGHT = 0.818
_SHOULDER_HALF_WIDTH = 0.115
_HIP_HEIGHT = 0.530
_HIP_HALF_WIDTH = 0.055
_KNEE_HEIGHT = 0.285
_ANKLE_HEIGHT = 0.039
_UPPER_ARM = 0.186
_FOREARM = 0.146
_HEAD_RADIUS = 0.065

SKIN_RGB = (0.85, 0.66, 0.52)
SHIRT_RGB = (0.15, 0.35, 0.75)
TROUSERS_RGB = (0.2, 0.2, 0.25)


class PersonError(ValueError):
    """A person that cannot be posed as asked (bad arm name, target under the body)."""


@dataclass(frozen=True)
class PointingPose:
    """How the person is currently pointing.

    Args:
        target: the floor point asked for (x, y), or None when both arms hang.
        arm: "left" or "right", or None.
        error_rad: (azimuth, elevation) deflection of the pointing ray, rad.
    """

    target: tuple[float, float] | None = None
    arm: str | None = None
    error_rad: tuple[float, float] = (0.0, 0.0)


class SimPerson:
    """A standing person made of capsules.

    Args:
        position: (x, y) of the point between the feet, map frame (m).
        yaw: the direction the person faces (rad, counter-clockwise from map x).
        height: standing height (m).
        shirt_rgb, trousers_rgb: clothing colours in [0, 1].
    """

    def __init__(
        self,
        *,
        position: tuple[float, float],
        yaw: float,
        height: float = 1.70,
        shirt_rgb: tuple[float, float, float] = SHIRT_RGB,
        trousers_rgb: tuple[float, float, float] = TROUSERS_RGB,
    ) -> None:
        if not 0.5 <= height <= 2.5:
            raise PersonError(f"height {height} m is outside 0.5..2.5 m")
        self.position = (float(position[0]), float(position[1]))
        self.yaw = float(yaw)
        self.height = float(height)
        self.shirt_rgb = shirt_rgb
        self.trousers_rgb = trousers_rgb
        self._pose = PointingPose()

    # --- frame helpers -------------------------------------------------------------------------
    @property
    def forward(self) -> np.ndarray:
        """Unit vector the person faces, (3,)."""
        return np.array([math.cos(self.yaw), math.sin(self.yaw), 0.0])

    @property
    def left(self) -> np.ndarray:
        """Unit vector to the person's left, (3,)."""
        return np.array([-math.sin(self.yaw), math.cos(self.yaw), 0.0])

    def _body_point(self, forward: float, left: float, up: float) -> np.ndarray:
        """A point given in the person's frame (fractions of height) in the map frame."""
        h = self.height
        base = np.array([self.position[0], self.position[1], 0.0])
        return base + h * (forward * self.forward + left * self.left + np.array([0.0, 0.0, up]))

    def _side(self, arm: str) -> float:
        return 1.0 if arm == "left" else -1.0

    # --- pose ----------------------------------------------------------------------------------
    @property
    def pointing(self) -> PointingPose:
        """The current pointing pose."""
        return self._pose

    def point_at(
        self,
        target: tuple[float, float] | None,
        *,
        arm: str | None = None,
        error_rad: tuple[float, float] = (0.0, 0.0),
    ) -> None:
        """Raise an arm so that the eye→wrist ray of that side passes through a floor point.

        Args:
            target: (x, y) on the floor, or None to let both arms hang.
            arm: "left" or "right"; None picks the side the target is on.
            error_rad: (azimuth, elevation) added to the ray's direction: azimuth turns it
                counter-clockwise seen from above, elevation raises it (so it lands farther).

        Raises:
            PersonError: unknown arm, or a target right under the eye (no direction).
        """
        if target is None:
            self._pose = PointingPose()
            return
        if arm is not None and arm not in ARMS:
            raise PersonError(f"arm must be one of {ARMS}, got {arm!r}")
        target = (float(target[0]), float(target[1]))
        offset = np.array([target[0] - self.position[0], target[1] - self.position[1], 0.0])
        if math.hypot(offset[0], offset[1]) < 0.05:
            raise PersonError(f"target {target} is under the person's feet")
        if arm is None:
            arm = "left" if float(np.dot(offset, self.left)) > 0.0 else "right"
        self._pose = PointingPose(
            target=target, arm=arm, error_rad=(float(error_rad[0]), float(error_rad[1]))
        )

    def hang_arms(self) -> None:
        """Both arms down."""
        self.point_at(None)

    # --- joints --------------------------------------------------------------------------------
    def eye(self, side: str) -> np.ndarray:
        """The centre of the left or right eye, (3,)."""
        s = self._side(side)
        return self._head_centre() + self.height * (0.05 * self.forward + s * 0.019 * self.left)

    def shoulder(self, side: str) -> np.ndarray:
        """The shoulder joint, (3,)."""
        return self._body_point(0.0, self._side(side) * _SHOULDER_HALF_WIDTH, _SHOULDER_HEIGHT)

    def _head_centre(self) -> np.ndarray:
        return self._body_point(0.0, 0.0, _EYE_HEIGHT)

    def pointing_direction(self, pose: PointingPose | None = None) -> np.ndarray | None:
        """The unit eye→wrist direction of the pointing arm (error included), or None.

        Args:
            pose: the pointing pose to use (default the current one).
        """
        pose = self._pose if pose is None else pose
        if pose.target is None:
            return None
        eye = self.eye(pose.arm)
        to_target = np.array([pose.target[0], pose.target[1], 0.0]) - eye
        azimuth = math.atan2(to_target[1], to_target[0]) + pose.error_rad[0]
        elevation = math.atan2(to_target[2], math.hypot(to_target[0], to_target[1]))
        elevation += pose.error_rad[1]
        return np.array(
            [
                math.cos(elevation) * math.cos(azimuth),
                math.cos(elevation) * math.sin(azimuth),
                math.sin(elevation),
            ]
        )

    def floor_point(self) -> tuple[float, float] | None:
        """Where the (deflected) eye→wrist ray meets the floor, or None (not pointing, or the
        error lifts the ray above the horizon)."""
        pose = self._pose
        direction = self.pointing_direction(pose)
        if direction is None or direction[2] >= -1e-9:
            return None
        eye = self.eye(pose.arm)
        t = -eye[2] / direction[2]
        return float(eye[0] + t * direction[0]), float(eye[1] + t * direction[1])

    def _arm_joints(
        self, side: str, pose: PointingPose
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(shoulder, elbow, wrist) of one arm in a pointing pose."""
        h = self.height
        shoulder = self.shoulder(side)
        upper, fore = _UPPER_ARM * h, _FOREARM * h
        reach = upper + fore
        direction = self.pointing_direction(pose) if pose.arm == side else None
        if direction is None:
            # Hanging, slightly away from the body and the elbow a little behind.
            out, down = self._side(side) * self.left, np.array([0.0, 0.0, -1.0])
            elbow = shoulder + upper * _unit(down + 0.12 * out - 0.05 * self.forward)
            wrist = elbow + fore * _unit(down + 0.10 * out + 0.12 * self.forward)
            return shoulder, elbow, wrist
        # Straight arm: the wrist is where the ray from the eye is `reach` from the shoulder.
        eye = self.eye(side)
        oc = eye - shoulder
        b = float(np.dot(direction, oc))
        c = float(np.dot(oc, oc)) - reach * reach
        t = -b + math.sqrt(b * b - c)  # c < 0: the eye is within reach, so one root is positive
        wrist = eye + t * direction
        elbow = shoulder + (wrist - shoulder) * (upper / reach)
        return shoulder, elbow, wrist

    def joints_map(self) -> dict[str, np.ndarray]:
        """The COCO-18 joints in the map frame (3,) each, in ``COCO18`` order.

        One consistent pose even while another thread calls :meth:`point_at`.
        """
        pose = self._pose
        head = self._head_centre()
        h, f, lft = self.height, self.forward, self.left
        rs, re, rw = self._arm_joints("right", pose)
        ls, le, lw = self._arm_joints("left", pose)
        joints = {
            "nose": head + h * (0.062 * f - 0.018 * np.array([0, 0, 1.0])),
            "neck": (rs + ls) / 2.0,
            "right_shoulder": rs,
            "right_elbow": re,
            "right_wrist": rw,
            "left_shoulder": ls,
            "left_elbow": le,
            "left_wrist": lw,
            "right_hip": self._body_point(0.0, -_HIP_HALF_WIDTH, _HIP_HEIGHT),
            "right_knee": self._body_point(0.0, -_HIP_HALF_WIDTH, _KNEE_HEIGHT),
            "right_ankle": self._body_point(0.0, -_HIP_HALF_WIDTH, _ANKLE_HEIGHT),
            "left_hip": self._body_point(0.0, _HIP_HALF_WIDTH, _HIP_HEIGHT),
            "left_knee": self._body_point(0.0, _HIP_HALF_WIDTH, _KNEE_HEIGHT),
            "left_ankle": self._body_point(0.0, _HIP_HALF_WIDTH, _ANKLE_HEIGHT),
            "right_eye": self.eye("right"),
            "left_eye": self.eye("left"),
            "right_ear": head + h * (-0.005 * f - 0.058 * lft),
            "left_ear": head + h * (-0.005 * f + 0.058 * lft),
        }
        return {name: joints[name] for name in COCO18}

    # --- shape ---------------------------------------------------------------------------------
    def capsules(self) -> list[Capsule]:
        """The body as capsules in the map frame, for the renderer."""
        h = self.height
        j = self.joints_map()
        up = np.array([0.0, 0.0, 1.0])
        head = self._head_centre()
        shirt, trousers = self.shirt_rgb, self.trousers_rgb
        parts: list[Capsule] = [
            _capsule(head - 0.025 * h * up, head, _HEAD_RADIUS * h, SKIN_RGB, "head"),
            _capsule(head - 0.06 * h * up, j["neck"], 0.03 * h, SKIN_RGB, "neck"),
        ]
        for side in ARMS:
            s = self._side(side)
            top = self._body_point(0.0, s * 0.05, _SHOULDER_HEIGHT - 0.035)
            bottom = self._body_point(0.0, s * 0.05, _HIP_HEIGHT + 0.01)
            parts.append(_capsule(bottom, top, 0.068 * h, shirt, f"torso_{side}"))
            shoulder, elbow, wrist = (j[f"{side}_shoulder"], j[f"{side}_elbow"],
                                      j[f"{side}_wrist"])
            hand = wrist + 0.035 * h * _unit(wrist - elbow)
            parts.append(_capsule(shoulder, elbow, 0.027 * h, shirt, f"{side}_upper_arm"))
            parts.append(_capsule(elbow, wrist, 0.022 * h, SKIN_RGB, f"{side}_forearm"))
            parts.append(_capsule(wrist, hand, 0.02 * h, SKIN_RGB, f"{side}_hand"))
            hip, knee, ankle = j[f"{side}_hip"], j[f"{side}_knee"], j[f"{side}_ankle"]
            toe = ankle + 0.08 * h * self.forward - 0.01 * h * up
            parts.append(_capsule(hip, knee, 0.04 * h, trousers, f"{side}_thigh"))
            parts.append(_capsule(knee, ankle, 0.032 * h, trousers, f"{side}_shin"))
            parts.append(_capsule(ankle, toe, 0.022 * h, (0.1, 0.1, 0.1), f"{side}_foot"))
        return parts


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _capsule(a: np.ndarray, b: np.ndarray, radius: float, rgb, name: str) -> Capsule:
    return Capsule(a=tuple(map(float, a)), b=tuple(map(float, b)), radius=float(radius), rgb=rgb,
                   name=name)
