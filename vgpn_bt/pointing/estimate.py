"""People + an RGB-D frame + the camera pose -> the floor point the user points at (DESIGN.md §1.3).

The ray is ``D(t) = T_map_camera (J_eye + t (J_wrist - J_eye)), t >= 0`` for the right eye→right
wrist (REW) and left eye→left wrist (LEW); the arm whose ray makes the larger angle with the
body's downward axis points. ``T_map_camera = T_map_base · T_base_camera`` is composed by the
caller.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drivers.xtion.frame import RgbdFrame
from vgpn_bt.perception.keypoints import Person
from vgpn_bt.pointing.config import PointingConfig
from vgpn_bt.pointing.errors import NoDepth, NoPerson, NotPointing, RayMissesFloor
from vgpn_bt.pointing.lift import lift_keypoints
from vgpn_bt.pointing.ray import (
    ArmRay,
    arm_keypoints,
    choose_arm,
    downward_axis,
    floor_intersection,
    make_ray,
)

DEFAULT_CONFIG = PointingConfig()


@dataclass(frozen=True, eq=False)
class PointingResult:
    """Where the user points.

    Args:
        floor_point: (x, y) on the floor, map frame, metres.
        ray_origin: (3,) the eye, map frame.
        ray_direction: (3,) unit vector eye -> wrist, map frame.
        arm: "right" or "left".
        angle_rad: the ray's angle to the body's downward axis.
        person_index: index of the pointing person in the list given.
        range_m: horizontal distance eye -> floor point.
        body_depth_m: the person's distance from the camera (median torso depth).
    """

    floor_point: tuple[float, float]
    ray_origin: np.ndarray
    ray_direction: np.ndarray
    arm: str
    angle_rad: float
    person_index: int
    range_m: float = 0.0
    body_depth_m: float = 0.0


@dataclass(frozen=True)
class _Candidate:
    index: int
    ray: ArmRay
    body_m: float


def _check_transform(T_map_camera: np.ndarray) -> np.ndarray:
    T = np.asarray(T_map_camera, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"T_map_camera must be a finite 4x4 matrix, got shape {T.shape}")
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0]) or not np.allclose(
        T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-6
    ):
        raise ValueError("T_map_camera is not a rigid transform (rotation + translation)")
    return T


def _to_map(T: np.ndarray, point: np.ndarray) -> np.ndarray:
    return T[:3, :3] @ point + T[:3, 3]


def _person_rays(
    person: Person, frame: RgbdFrame, T: np.ndarray, config: PointingConfig
) -> tuple[list[ArmRay], float | None]:
    """The person's arm rays in the map (those with eye and wrist depth) and body depth."""
    arms = arm_keypoints(person, min_confidence=config.min_confidence)
    names = {name for pair in arms.values() for name in pair}
    names |= {"neck", "right_hip", "left_hip"}
    points_camera, body = lift_keypoints(person, frame, sorted(names), config=config)
    points = {name: _to_map(T, p) for name, p in points_camera.items()}
    down = downward_axis(
        points.get("neck"),
        [points[h] for h in ("right_hip", "left_hip") if h in points],
        use_body_axis=config.use_body_axis,
    )
    rays = []
    for arm, (eye, wrist) in arms.items():
        if eye in points and wrist in points:
            ray = make_ray(arm, points[eye], points[wrist], down)
            if ray is not None:
                rays.append(ray)
    return rays, body


def estimate_pointing(
    people: list[Person],
    frame: RgbdFrame,
    T_map_camera: np.ndarray,
    *,
    config: PointingConfig = DEFAULT_CONFIG,
) -> PointingResult:
    """Find who points, with which arm, and at which floor point.

    Args:
        people: detections in ``frame``'s colour image (pixels).
        frame: the RGB-D frame, depth registered to colour.
        T_map_camera: 4x4 pose of the camera's optical frame in the map (x right, y down,
            z forward in the camera).
        config: thresholds.

    Returns:
        The pointing person's ray and floor point. With several pointing people, the one with
        the largest pointing angle; angles within ``config.tie_angle_rad`` go to the nearest.

    Raises:
        NoPerson: nobody with an eye and a wrist.
        NoDepth: someone could point but the eye or wrists have no valid depth.
        NotPointing: the people seen keep both arms near the body.
        RayMissesFloor: the pointing ray goes up or meets the floor beyond ``config.max_range_m``.
        ValueError: ``T_map_camera`` is not a rigid 4x4 transform.
    """
    T = _check_transform(T_map_camera)
    visible = [
        (index, person) for index, person in enumerate(people)
        if arm_keypoints(person, min_confidence=config.min_confidence)
    ]  # fmt: skip
    if not visible:
        raise NoPerson(
            f"no person with an eye and a wrist among {len(people)} detection(s)"
        )
    candidates: list[_Candidate] = []
    depth_failures, best_angle = 0, 0.0
    for index, person in visible:
        rays, body = _person_rays(person, frame, T, config)
        if not rays:
            depth_failures += 1
            continue
        ray = choose_arm(rays)
        best_angle = max(best_angle, ray.angle_rad)
        if ray.angle_rad >= config.not_pointing_angle_rad:
            candidates.append(_Candidate(index=index, ray=ray, body_m=float(body)))
    if not candidates:
        if depth_failures == len(visible):
            raise NoDepth("no valid depth at the eyes and wrists of the people seen")
        raise NotPointing(
            f"largest arm angle {np.degrees(best_angle):.0f}° is below the "
            f"{np.degrees(config.not_pointing_angle_rad):.0f}° pointing threshold"
        )
    top = max(c.ray.angle_rad for c in candidates)
    contenders = [c for c in candidates if c.ray.angle_rad >= top - config.tie_angle_rad]
    chosen = min(contenders, key=lambda c: (c.body_m, -c.ray.angle_rad))
    point, reason = floor_intersection(
        chosen.ray.origin, chosen.ray.direction, max_range_m=config.max_range_m
    )
    if point is None:
        raise RayMissesFloor(f"person {chosen.index}, {chosen.ray.arm} arm: {reason}")
    return PointingResult(
        floor_point=(float(point[0]), float(point[1])),
        ray_origin=chosen.ray.origin,
        ray_direction=chosen.ray.direction,
        arm=chosen.ray.arm,
        angle_rad=float(chosen.ray.angle_rad),
        person_index=chosen.index,
        range_m=float(np.hypot(*(point[:2] - chosen.ray.origin[:2]))),
        body_depth_m=chosen.body_m,
    )
