"""Approach poses: where the robot stops in front of an object, a point or a person.

An approach pose is a free pose at ``standoff`` metres from the object's footprint, facing the
object's centre, that the robot can reach on the costmap (in the robot's connected free region)
and from which the object is in plain view (no lethal cell between them). Among those, the one
nearest the robot wins (nearest the given ``prefer`` point without a robot pose).

A floor point is its own approach pose when the robot fits there: its whole footprint clear of
lethal cells (measured to the cells' edges, not their centres, with a margin for where the base
actually stops) and in the robot's connected region. Otherwise the nearest pose that fits,
facing the point, within ``point_tolerance``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vgpn_bt.navigation.costmap import LETHAL, Costmap
from vgpn_bt.world.frames import Pose2D
from vgpn_bt.world.semantic_map import WorldObject


@dataclass(frozen=True)
class ApproachConfig:
    """How far from things the robot stops.

    Args:
        standoff: distance (m) from the object's footprint edge to the robot's centre.
        person_standoff: distance (m) from the person's position to the robot's centre.
        point_tolerance: how far (m) a floor-point goal may move to where the robot fits.
        point_clearance_margin: clearance (m) beyond the footprint radius that a floor-point
            goal keeps from obstacles: the base stops within the goal checker's xy tolerance
            of the goal, possibly on the obstacle's side.
        samples: candidate poses tried around an object.
        standoff_slack: extra distances tried (multiples of standoff) if the first ring is full.
    """

    standoff: float = 0.45
    person_standoff: float = 0.8
    point_tolerance: float = 0.5
    point_clearance_margin: float = 0.05
    samples: int = 72
    standoff_slack: tuple[float, ...] = (1.0, 1.5, 2.0)


def ring_around_footprint(obj: WorldObject, distance: float, samples: int) -> np.ndarray:
    """Points at ``distance`` from the object's footprint rectangle, (samples, 2), and their
    closest footprint points (samples, 2), as one (samples, 4) array [x, y, fx, fy]."""
    angles = np.linspace(-math.pi, math.pi, samples, endpoint=False)
    hx, hy = obj.size[0] / 2.0, obj.size[1] / 2.0
    # Walk outward from the centre in each direction to the rectangle edge, then offset along
    # the edge normal: a rounded rectangle at exactly `distance` from the footprint.
    dx, dy = np.cos(angles), np.sin(angles)
    scale = np.minimum(hx / np.maximum(np.abs(dx), 1e-9), hy / np.maximum(np.abs(dy), 1e-9))
    edge = np.stack((dx * scale, dy * scale), axis=-1)
    edge[:, 0] = np.clip(edge[:, 0], -hx, hx)
    edge[:, 1] = np.clip(edge[:, 1], -hy, hy)
    outward = np.stack((dx, dy), axis=-1)
    local = edge + distance * outward
    # Points near corners: pull them to exactly `distance` from the rectangle.
    closest = np.stack((np.clip(local[:, 0], -hx, hx), np.clip(local[:, 1], -hy, hy)), axis=-1)
    gap = local - closest
    norm = np.maximum(np.hypot(gap[:, 0], gap[:, 1]), 1e-9)
    local = closest + gap / norm[:, None] * distance
    c, s = math.cos(obj.yaw), math.sin(obj.yaw)
    rotation = np.array([[c, -s], [s, c]])
    world = local @ rotation.T + obj.xy
    world_closest = closest @ rotation.T + obj.xy
    return np.concatenate((world, world_closest), axis=-1)


def _in_view(costmap: Costmap, position: np.ndarray, edge: np.ndarray) -> bool:
    """No lethal cell on the segment from the pose to just short of the object's edge."""
    offset = edge - position
    length = float(np.hypot(*offset))
    end = position + offset * max(length - 1.5 * costmap.resolution, 0.0) / max(length, 1e-9)
    return not costmap.segment_blocked(tuple(position), tuple(end), threshold=LETHAL)


def _pick(
    candidates: np.ndarray,
    edges: np.ndarray,
    centre: np.ndarray,
    *,
    costmap: Costmap | None,
    robot: Pose2D | None,
    prefer: np.ndarray | None,
) -> Pose2D | None:
    """The best free, reachable, in-view candidate position, facing the centre.

    Candidates are tried nearest-first (to the robot, else to ``prefer``); the line-of-sight
    check, the expensive one, runs only until the first candidate passes.
    """
    region = None
    if costmap is not None and robot is not None:
        region = _robot_region(costmap, robot)
        if region == 0:
            return None
    anchor = (
        np.array([robot.x, robot.y])
        if robot is not None
        else prefer
        if prefer is not None
        else None
    )
    order = np.arange(len(candidates))
    if anchor is not None:
        order = np.argsort(np.hypot(*(candidates - anchor).T), kind="stable")
    for index in order:
        x, y = candidates[index]
        if costmap is not None:
            label = costmap.component_at(x, y)
            if label == 0 or (region is not None and label != region):
                continue
            if not _in_view(costmap, candidates[index], edges[index]):
                continue
        return Pose2D(float(x), float(y), math.atan2(centre[1] - y, centre[0] - x))
    return None


def _robot_region(costmap: Costmap, robot: Pose2D) -> int:
    region = costmap.component_at(robot.x, robot.y)
    if region:
        return region
    # A robot inside inflation (after a bump): the region it can back out into.
    near = costmap.nearest_traversable(robot.x, robot.y, tolerance=0.3)
    return costmap.component_at(*near) if near is not None else 0


def approach_object(
    obj: WorldObject,
    *,
    costmap: Costmap | None = None,
    robot: Pose2D | None = None,
    prefer: tuple[float, float] | None = None,
    config: ApproachConfig = ApproachConfig(),
) -> Pose2D | None:
    """A pose at the stand-off from an object, facing it, free and reachable.

    Args:
        obj: the object.
        costmap: checks freedom and reachability (None: not checked).
        robot: the robot's pose; the nearest reachable candidate to it wins.
        prefer: without a robot pose, the candidate nearest this point wins (e.g. the person).
        config: stand-off distances.

    Returns:
        The pose, or None when no candidate is free and reachable.
    """
    prefer_xy = None if prefer is None else np.asarray(prefer, dtype=float)
    for slack in config.standoff_slack:
        ring = ring_around_footprint(obj, config.standoff * slack, config.samples)
        pose = _pick(
            ring[:, :2], ring[:, 2:], obj.xy, costmap=costmap, robot=robot, prefer=prefer_xy
        )
        if pose is not None:
            return pose
    return None


def approach_person(
    position: tuple[float, float],
    *,
    costmap: Costmap | None = None,
    robot: Pose2D | None = None,
    config: ApproachConfig = ApproachConfig(),
) -> Pose2D | None:
    """A pose ``person_standoff`` from the person, facing them, free and reachable."""
    person = WorldObject(
        id="person", category="person", position=tuple(position), size=(1e-3, 1e-3, 1.7)
    )
    ring = ring_around_footprint(person, config.person_standoff, config.samples)
    return _pick(ring[:, :2], ring[:, 2:], person.xy, costmap=costmap, robot=robot, prefer=None)


def approach_point(
    point: tuple[float, float],
    *,
    costmap: Costmap | None = None,
    robot: Pose2D | None = None,
    config: ApproachConfig = ApproachConfig(),
) -> Pose2D | None:
    """The floor point itself when the robot fits there, else the nearest pose where it fits.

    The robot fits where its footprint (the costmap's robot radius plus
    ``config.point_clearance_margin``) is clear of every lethal cell and inside the map, in
    the robot's connected free region (any connected region without a robot pose).

    Args:
        point: the floor point (x, y) in the map.
        costmap: checks the fit and reachability (None: the point is taken as it is).
        robot: the robot's pose.
        config: the search radius and clearance margin.

    Returns:
        The point, heading along the travel direction from the robot (0 without a robot
        pose); or the nearest fitting cell centre within ``config.point_tolerance``, facing the
        point; None when nothing fits within the tolerance.
    """
    x, y = float(point[0]), float(point[1])
    heading = 0.0 if robot is None else math.atan2(y - robot.y, x - robot.x)
    if costmap is None:
        return Pose2D(x, y, heading)
    region = _robot_region(costmap, robot) if robot is not None else None
    if region == 0:
        return None
    needed = costmap.config.robot_radius + config.point_clearance_margin
    row, col = costmap.world_to_cell(x, y)
    if costmap.in_bounds(row, col) and _in_region(costmap.components()[row, col], region):
        cx, cy = costmap.cell_to_world(row, col)
        # The clearance is the cell centre's: the point is up to half a diagonal off it.
        clear = costmap.footprint_clearance(np.array([row]), np.array([col]))[0]
        if clear - math.hypot(x - cx, y - cy) >= needed:
            return Pose2D(x, y, heading)
    near = costmap.nearest_traversable(
        x, y, tolerance=config.point_tolerance, component=region, min_clearance=needed
    )
    if near is None:
        return None
    # Never exactly the point (at most its own cell centre), so the heading is defined.
    nx, ny = near
    return Pose2D(nx, ny, math.atan2(y - ny, x - nx))


def _in_region(labels: np.ndarray, region: int | None) -> np.ndarray:
    """Labels in ``region``, or in any traversable region when None."""
    return (labels > 0) if region is None else (labels == region)
