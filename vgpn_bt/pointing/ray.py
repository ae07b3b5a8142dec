"""The eye→wrist rays, the arm choice (the paper's REW/LEW rule) and the floor intersection."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vgpn_bt.perception.keypoints import Person

ARMS = ("right", "left")
GRAVITY_DOWN = np.array([0.0, 0.0, -1.0])
MAX_BODY_TILT_RAD = math.radians(45.0)


def eye_for_arm(arm: str, available: set[str] | dict) -> str | None:
    """The eye a ray of ``arm`` starts from: the same side's, else the other one (else None)."""
    other = "left" if arm == "right" else "right"
    for name in (f"{arm}_eye", f"{other}_eye"):
        if name in available:
            return name
    return None


def arm_keypoints(person: Person, *, min_confidence: float = 0.0) -> dict[str, tuple[str, str]]:
    """Arm -> (eye name, wrist name) for each arm whose eye and wrist are detected in 2D."""
    seen = {n for n, k in person.keypoints.items() if k.confidence >= min_confidence}
    arms = {}
    for arm in ARMS:
        eye = eye_for_arm(arm, seen)
        wrist = f"{arm}_wrist"
        if eye is not None and wrist in seen:
            arms[arm] = (eye, wrist)
    return arms


def angle_between(a: np.ndarray, b: np.ndarray) -> float:
    """The angle (rad) between two non-zero vectors."""
    cosine = float(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)))
    return math.acos(min(1.0, max(-1.0, cosine)))


def downward_axis(
    neck: np.ndarray | None, hips: list[np.ndarray], *, use_body_axis: bool
) -> np.ndarray:
    """The body's downward axis in the map: neck -> mid-hip if seen and plausible, else -z."""
    if use_body_axis and neck is not None and hips:
        axis = np.mean(hips, axis=0) - neck
        norm = np.linalg.norm(axis)
        if norm > 0.1 and angle_between(axis, GRAVITY_DOWN) <= MAX_BODY_TILT_RAD:
            return axis / norm
    return GRAVITY_DOWN.copy()


@dataclass(frozen=True)
class ArmRay:
    """One candidate ray: origin at the eye, unit direction towards the wrist (map frame)."""

    arm: str
    origin: np.ndarray
    direction: np.ndarray
    angle_rad: float  # to the body's downward axis


def make_ray(arm: str, eye: np.ndarray, wrist: np.ndarray, down: np.ndarray) -> ArmRay | None:
    """The ray eye -> wrist, or None if the two points coincide."""
    delta = np.asarray(wrist, float) - np.asarray(eye, float)
    norm = float(np.linalg.norm(delta))
    if norm < 1e-6:
        return None
    direction = delta / norm
    return ArmRay(arm=arm, origin=np.asarray(eye, float), direction=direction,
                  angle_rad=angle_between(direction, down))  # fmt: skip


def choose_arm(rays: list[ArmRay]) -> ArmRay | None:
    """The pointing arm: the ray with the larger angle to the downward axis (REW vs LEW)."""
    return max(rays, key=lambda r: r.angle_rad, default=None)


def floor_intersection(
    origin: np.ndarray, direction: np.ndarray, *, max_range_m: float
) -> tuple[np.ndarray | None, str]:
    """Where ``origin + t·direction`` (t ≥ 0) meets the floor z = 0.

    Returns:
        (the (3,) point, "") or (None, the reason: the ray does not go down, the origin is under
        the floor, or the point is farther than ``max_range_m`` horizontally).
    """
    if origin[2] <= 0.0:
        return None, f"ray starts at z = {origin[2]:.2f} m, not above the floor"
    if direction[2] >= -1e-9:
        return None, "ray points level or up"
    t = -origin[2] / direction[2]
    point = origin + t * direction
    distance = float(np.hypot(point[0] - origin[0], point[1] - origin[1]))
    if distance > max_range_m:
        return None, f"ray meets the floor {distance:.1f} m away, beyond {max_range_m:.1f} m"
    point[2] = 0.0
    return point, ""


def pointing_arm_2d(person: Person, *, min_confidence: float = 0.0) -> tuple[str, float] | None:
    """The pointing arm from the image alone (no depth), for drawing: (arm, angle in rad).

    Angles are between the image eye→wrist vector and the image's downward axis (neck -> mid-hip
    if seen, else image +v). A guide only: the 3D estimate decides.
    """
    k = person.keypoints
    down = np.array([0.0, 1.0])
    hips = [np.array([k[h].u, k[h].v]) for h in ("right_hip", "left_hip") if h in k]
    if "neck" in k and hips:
        axis = np.mean(hips, axis=0) - np.array([k["neck"].u, k["neck"].v])
        if np.linalg.norm(axis) > 1.0:
            down = axis
    best = None
    for arm, (eye, wrist) in arm_keypoints(person, min_confidence=min_confidence).items():
        vector = np.array([k[wrist].u - k[eye].u, k[wrist].v - k[eye].v])
        if np.linalg.norm(vector) < 1.0:
            continue
        angle = angle_between(vector, down)
        if best is None or angle > best[1]:
            best = (arm, angle)
    return best
