"""Approach poses for a floor point ("go there", the pointing-only comparator).

The robot goes to the point when its footprint fits there; otherwise to the nearest pose where
it fits, in its own connected region, facing the point; otherwise the point is Unreachable.
Clearances are checked against the obstacles' true rectangles, not the costmap's cells.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vgpn_bt.decision import ApproachConfig, Unreachable, approach_point, decide_target
from vgpn_bt.language.instruction import Instruction
from vgpn_bt.navigation.costmap import KOBUKI_RADIUS_M, Costmap
from vgpn_bt.world.frames import Pose2D
from vgpn_bt.world.occupancy import OccupancyMap
from vgpn_bt.world.semantic_map import SemanticMap

RESOLUTION = 0.05
ROOM_M = 6.0
GO_THERE = Instruction(action="goto", demonstrative="there")
EMPTY_WORLD = SemanticMap(objects=())
# Axis-aligned obstacles (x0, y0, x1, y1) in metres, on cell boundaries: a bed and a pillar.
BED = (3.9, 0.3, 5.9, 1.9)
PILLAR = (1.0, 4.0, 3.0, 5.6)
ROBOT = Pose2D(0.8, 3.2, 0.35)


def room(*blocks: tuple[float, float, float, float]) -> Costmap:
    """A walled 6 m room with each block's cells occupied."""
    n = int(round(ROOM_M / RESOLUTION))
    grid = np.zeros((n, n), dtype=np.int8)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 100
    for x0, y0, x1, y1 in blocks:
        grid[round(y0 / RESOLUTION) : round(y1 / RESOLUTION),
             round(x0 / RESOLUTION) : round(x1 / RESOLUTION)] = 100  # fmt: skip
    return Costmap.from_occupancy(OccupancyMap.from_grid(grid, resolution=RESOLUTION))


def gap_to_block(x: float, y: float, block: tuple[float, float, float, float]) -> float:
    """Distance (m) from (x, y) to the block's rectangle (0 inside)."""
    x0, y0, x1, y1 = block
    return math.hypot(max(x0 - x, 0.0, x - x1), max(y0 - y, 0.0, y - y1))


def gap_to_walls(x: float, y: float) -> float:
    """Distance (m) from (x, y) to the room's wall cells."""
    return min(x, y, ROOM_M - x, ROOM_M - y) - RESOLUTION


def go_there(point, costmap, robot=ROBOT):
    return decide_target(
        GO_THERE, EMPTY_WORLD, floor_point=point, costmap=costmap, robot_pose=robot
    )


def test_point_next_to_an_obstacle_moves_clear_of_it_and_faces_it():
    costmap = room(BED)
    # P lands about 0.1 m from the bed's corner: the robot centred there would hit the bed.
    point = (3.875, 2.044)
    assert gap_to_block(*point, BED) < KOBUKI_RADIUS_M
    target = go_there(point, costmap)
    pose = target.approach
    assert (target.kind, target.x, target.y) == ("point", *point)
    assert gap_to_block(pose.x, pose.y, BED) >= KOBUKI_RADIUS_M + 0.05
    assert math.hypot(pose.x - point[0], pose.y - point[1]) <= ApproachConfig().point_tolerance
    assert pose.theta == pytest.approx(math.atan2(point[1] - pose.y, point[0] - pose.x))
    assert costmap.component_at(pose.x, pose.y) == costmap.component_at(ROBOT.x, ROBOT.y)


ROOM_WITH_BED_AND_PILLAR = room(BED, PILLAR)


def true_clearance(x: float, y: float) -> float:
    """Distance (m) from (x, y) to the nearest obstacle of ROOM_WITH_BED_AND_PILLAR."""
    return min(gap_to_block(x, y, BED), gap_to_block(x, y, PILLAR), gap_to_walls(x, y))


@settings(max_examples=60, derandomize=True, deadline=None)
@given(x=st.floats(min_value=0.3, max_value=5.7), y=st.floats(min_value=0.3, max_value=5.7))
def test_every_point_pose_keeps_the_footprint_clear(x, y):
    config = ApproachConfig()
    needed = KOBUKI_RADIUS_M + config.point_clearance_margin
    pose = approach_point((x, y), costmap=ROOM_WITH_BED_AND_PILLAR, robot=ROBOT, config=config)
    if pose is None:
        # Then no pose within the search radius fits with a cell's room to spare either.
        xs, ys = np.meshgrid(np.arange(0.0, ROOM_M, 0.025), np.arange(0.0, ROOM_M, 0.025))
        near = np.hypot(xs - x, ys - y) <= config.point_tolerance - RESOLUTION
        roomy = [
            (cx, cy)
            for cx, cy in zip(xs[near], ys[near], strict=True)
            if true_clearance(cx, cy) >= needed + RESOLUTION
        ]
        assert roomy == []
        return
    assert true_clearance(pose.x, pose.y) >= needed - 1e-9
    assert math.hypot(pose.x - x, pose.y - y) <= config.point_tolerance + 1e-9


@pytest.mark.parametrize("point", [(2.0, 2.0), (2.013, 1.987), (3.4, 2.6)])
def test_point_in_open_space_is_kept(point):
    target = go_there(point, room(BED))
    assert (target.approach.x, target.approach.y) == pytest.approx(point)
    # Heading along the travel direction: the robot has nothing to face but the point itself.
    assert target.approach.theta == pytest.approx(
        math.atan2(point[1] - ROBOT.y, point[0] - ROBOT.x)
    )


def test_point_inside_an_obstacle_with_no_free_pose_nearby_is_unreachable():
    costmap = room(PILLAR)
    with pytest.raises(Unreachable) as caught:
        go_there((2.0, 4.8), costmap)
    assert caught.value.prompt == "unreachable"
    assert "(2.0, 4.8)" in caught.value.what


def test_point_just_inside_an_obstacle_moves_out_to_the_nearest_fit():
    costmap = room(PILLAR)
    # 0.05 m inside the pillar's bottom edge: the nearest fit is below it.
    pose = go_there((2.0, 4.05), costmap).approach
    assert pose.y < PILLAR[1]
    assert gap_to_block(pose.x, pose.y, PILLAR) >= KOBUKI_RADIUS_M + 0.05
    assert pose.theta == pytest.approx(math.pi / 2, abs=0.2)


def test_narrow_gap_where_the_centre_is_traversable_but_the_robot_does_not_fit():
    # Two blocks 0.45 m apart: the costmap lets the centre through (0.25 m from each side's
    # cell centres) but a stop in the middle leaves less than the margin on either side.
    left, right = (1.0, 1.0, 2.5, 3.0), (2.95, 1.0, 4.45, 3.0)
    costmap = room(left, right)
    robot = Pose2D(2.725, 4.5, 0.0)
    point = (2.725, 2.8)
    assert costmap.is_traversable(*point)
    pose = go_there(point, costmap, robot=robot).approach
    assert min(gap_to_block(pose.x, pose.y, b) for b in (left, right)) >= KOBUKI_RADIUS_M + 0.05
    # Just out of the gap's mouth, within the search radius.
    assert pose.y > 3.0
    assert math.hypot(pose.x - point[0], pose.y - point[1]) <= ApproachConfig().point_tolerance
    # Deep in the gap the mouth is beyond the search radius.
    with pytest.raises(Unreachable):
        go_there((2.725, 2.0), costmap, robot=robot)


def test_point_pose_stays_in_the_robots_region():
    # A walled-off corner: a point just inside its wall is approached from the robot's side.
    costmap = room((4.0, 4.0, 4.05, 6.0), (4.0, 4.0, 6.0, 4.05))
    pose = go_there((4.15, 5.0), costmap).approach
    assert pose.x < 4.0
    assert costmap.component_at(pose.x, pose.y) == costmap.component_at(ROBOT.x, ROBOT.y)
    # Deep inside the corner, with nothing on the robot's side within reach: Unreachable.
    with pytest.raises(Unreachable):
        go_there((5.2, 5.2), costmap)


def test_search_radius_bounds_the_move():
    costmap = room(PILLAR)
    wide = ApproachConfig(point_tolerance=1.5)
    assert approach_point((2.0, 4.8), costmap=costmap, robot=ROBOT, config=wide) is not None
    assert approach_point((2.0, 4.8), costmap=costmap, robot=ROBOT) is None
