"""Target decision: the paper's scenes, SAME/DIFF layouts, and every typed outcome.

SAME layout: two objects of the same category 20 cm apart, 2 m from the person (pointing must
separate them). DIFF layout: the same two places held by objects of different categories (the
words separate them; pointing is not needed).
"""

import math

import numpy as np
import pytest

from vgpn_bt.decision import (
    Ambiguous,
    DecisionConfig,
    NoSuchObject,
    PointingRequired,
    Unreachable,
    candidates,
    decide_target,
    person_needed,
    pointing_needed,
)
from vgpn_bt.language.instruction import Instruction
from vgpn_bt.navigation.costmap import INSCRIBED, Costmap
from vgpn_bt.world.frames import Pose2D
from vgpn_bt.world.occupancy import OccupancyMap
from vgpn_bt.world.semantic_map import SemanticMap, WorldObject, semantic_map_from_dict


def goto(obj=None, *attributes, dem=None):
    return Instruction(action="goto", object=obj, attributes=tuple(attributes), demonstrative=dem)


def room_costmap(objects=(), size_m=6.0, resolution=0.05) -> Costmap:
    """A walled room with each object's footprint occupied."""
    n = int(round(size_m / resolution))
    grid = np.zeros((n, n), dtype=np.int8)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 100
    occupancy = OccupancyMap.from_grid(grid, resolution=resolution)
    rows, cols = np.mgrid[0:n, 0:n]
    centres = occupancy.cells_to_world(rows, cols)
    for obj in objects:
        local = obj.to_local(np.concatenate((centres, np.zeros((n, n, 1))), axis=-1))
        inside = (np.abs(local[..., 0]) <= obj.size[0] / 2) & (
            np.abs(local[..., 1]) <= obj.size[1] / 2
        )
        grid[inside] = 100
    return Costmap.from_occupancy(OccupancyMap.from_grid(grid, resolution=resolution))


# The paper's Scene 1: one door.
SCENE1 = semantic_map_from_dict(
    {
        "objects": [
            {"id": "door", "category": "door", "position": [5.6, 3.0], "size": [0.1, 0.9, 2.0]},
            {"id": "table", "category": "table", "position": [2.0, 4.0], "size": [1.2, 0.8, 0.75]},
            {"id": "chair_1", "category": "chair", "position": [2.0, 3.2], "size": [0.5, 0.5, 0.9]},
        ]
    }
)

# The paper's Scene 2: three chairs and a bed; the user points near the bed.
SCENE2 = semantic_map_from_dict(
    {
        "objects": [
            {"id": "bed", "category": "bed", "position": [4.5, 4.5], "size": [2.0, 1.6, 0.5]},
            {
                "id": "chair_1",
                "category": "chair",
                "attributes": ["black"],
                "position": [3.0, 3.3],
                "size": [0.5, 0.5, 0.9],
            },
            {
                "id": "chair_2",
                "category": "chair",
                "attributes": ["red"],
                "position": [1.0, 1.0],
                "size": [0.5, 0.5, 0.9],
            },
            {
                "id": "chair_3",
                "category": "chair",
                "attributes": ["black"],
                "position": [4.8, 1.0],
                "size": [0.5, 0.5, 0.9],
            },
        ]
    }
)


def test_scene1_unique_door_needs_no_pointing():
    instruction = goto("door", dem="that")
    assert not pointing_needed(instruction, SCENE1)
    costmap = room_costmap(SCENE1.objects)
    target = decide_target(instruction, SCENE1, costmap=costmap, robot_pose=Pose2D(1.0, 1.0))
    assert target.kind == "object"
    assert target.object_id == "door"
    assert not target.pointing_used
    # The approach pose stands off in front of the door, facing it, on a free cell.
    assert costmap.cost_at(target.approach.x, target.approach.y) < INSCRIBED
    door = SCENE1.get("door")
    assert door.distance_to_floor_point(target.approach.x, target.approach.y) == pytest.approx(
        0.45, abs=0.02
    )
    facing = math.atan2(3.0 - target.approach.y, 5.6 - target.approach.x)
    assert abs(math.remainder(target.approach.theta - facing, 2 * math.pi)) < 0.2


def test_no_demonstrative_needs_no_pointing():
    assert not pointing_needed(goto("chair"), SCENE2)
    assert not pointing_needed(Instruction(action="move", direction="forward"), SCENE2)
    assert not pointing_needed(
        Instruction(action="turn", direction="left", amount=90, unit="degree"), SCENE2
    )
    assert not pointing_needed(goto(dem="here"), SCENE2)
    assert person_needed(goto(dem="here"))
    assert pointing_needed(goto(dem="there"), SCENE2)
    assert pointing_needed(goto("chair", dem="that"), SCENE2)
    # A described object that is unique by its attributes needs no pointing.
    assert not pointing_needed(goto("chair", "red", dem="that"), SCENE2)
    # Absent: the robot will say so; pointing cannot help.
    assert not pointing_needed(goto("sofa", dem="that"), SCENE2)


def test_candidate_set_matches_category_and_all_attributes():
    assert [o.id for o in candidates(goto("chair"), SCENE2)] == ["chair_1", "chair_2", "chair_3"]
    assert [o.id for o in candidates(goto("chair", "black"), SCENE2)] == ["chair_1", "chair_3"]
    assert candidates(goto("chair", "black", "red"), SCENE2) == ()
    assert [o.id for o in candidates(goto("bed"), SCENE2)] == ["bed"]


@pytest.mark.parametrize("rule", ["nearest", "ray"])
def test_scene2_pointing_near_the_bed_picks_the_chair(rule):
    # Eye at 1.55 m above (1.5, 2.0); P on the floor by the bed's corner, nearer chair_1.
    eye = np.array([1.5, 2.0, 1.55])
    p = np.array([3.4, 3.7, 0.0])
    direction = (p - eye) / np.linalg.norm(p - eye)
    costmap = room_costmap(SCENE2.objects)
    target = decide_target(
        goto("chair", dem="that"),
        SCENE2,
        floor_point=p[:2],
        ray_origin=eye,
        ray_direction=direction,
        rule=rule,
        costmap=costmap,
        robot_pose=Pose2D(0.6, 2.5),
    )
    assert target.object_id == "chair_1"
    assert target.pointing_used
    assert target.rule == rule
    assert [name for name, _ in target.scores][0] == "chair_1"
    assert set(target.candidates) == {"chair_1", "chair_2", "chair_3"}
    assert costmap.cost_at(target.approach.x, target.approach.y) < INSCRIBED


def test_attribute_narrows_before_pointing():
    # Pointing nearest chair_1, but "red" leaves only chair_2.
    target = decide_target(goto("chair", "red", dem="that"), SCENE2, floor_point=(3.0, 3.3))
    assert target.object_id == "chair_2"
    assert not target.pointing_used


def _same_diff(layout: str) -> SemanticMap:
    """Two objects 20 cm apart (centre to centre 0.35 m with 0.15 m boxes), 2 m from the user."""
    second = "cup" if layout == "DIFF" else "bottle"
    return semantic_map_from_dict(
        {
            "objects": [
                {
                    "id": "left",
                    "category": "bottle",
                    "position": [2.0, 0.175],
                    "size": [0.15, 0.15, 0.3],
                },
                {
                    "id": "right",
                    "category": second,
                    "position": [2.0, -0.175],
                    "size": [0.15, 0.15, 0.3],
                },
            ]
        }
    )


def test_same_layout_pointing_separates():
    world = _same_diff("SAME")
    assert pointing_needed(goto("bottle", dem="that"), world)
    for p, expected in (((2.0, 0.25), "left"), ((2.05, -0.2), "right")):
        target = decide_target(goto("bottle", dem="that"), world, floor_point=p)
        assert target.object_id == expected


def test_diff_layout_words_separate_even_with_wrong_pointing():
    world = _same_diff("DIFF")
    assert not pointing_needed(goto("cup", dem="that"), world)
    # Pointing lands by the bottle, the words say cup: the cup.
    target = decide_target(goto("cup", dem="that"), world, floor_point=(2.0, 0.2))
    assert target.object_id == "right"


def test_ambiguous_when_pointing_between_two_candidates():
    world = _same_diff("SAME")
    with pytest.raises(Ambiguous) as caught:
        decide_target(goto("bottle", dem="that"), world, floor_point=(2.0, 0.01))
    assert caught.value.prompt == "ambiguous"
    assert set(caught.value.candidates) == {"left", "right"}
    # With a zero margin the nearer one wins.
    target = decide_target(
        goto("bottle", dem="that"),
        world,
        floor_point=(2.0, 0.01),
        config=DecisionConfig(nearest_margin=0.0),
    )
    assert target.object_id == "left"


def test_ambiguous_without_demonstrative_or_pointing():
    with pytest.raises(Ambiguous) as caught:
        decide_target(goto("chair"), SCENE2)
    assert caught.value.candidates == ("chair_1", "chair_2", "chair_3")
    assert caught.value.fields == {"object": "chair"}


def test_pointing_required_when_missing():
    with pytest.raises(PointingRequired):
        decide_target(goto("chair", dem="that"), SCENE2)
    with pytest.raises(PointingRequired):
        decide_target(goto(dem="there"), SCENE2)
    with pytest.raises(PointingRequired):
        decide_target(goto(dem="here"), SCENE2)
    with pytest.raises(PointingRequired):
        decide_target(goto("chair", dem="that"), SCENE2, floor_point=(1, 1), rule="ray")


def test_no_such_object_names_it():
    with pytest.raises(NoSuchObject) as caught:
        decide_target(goto("chair", "green", dem="that"), SCENE2, floor_point=(1, 1))
    assert caught.value.prompt == "no_such_object"
    assert caught.value.fields == {"object": "green chair"}
    assert "green chair" in str(caught.value)


def test_there_goes_to_the_floor_point():
    costmap = room_costmap(SCENE2.objects)
    target = decide_target(
        goto(dem="there"),
        SCENE2,
        floor_point=(2.0, 2.0),
        costmap=costmap,
        robot_pose=Pose2D(1.0, 2.0),
    )
    assert (target.kind, target.x, target.y) == ("point", 2.0, 2.0)
    assert (target.approach.x, target.approach.y) == pytest.approx((2.0, 2.0))
    assert target.approach.theta == pytest.approx(0.0)


def test_there_from_the_ray_alone():
    target = decide_target(
        goto(dem="there"), SCENE2, ray_origin=(0.0, 0.0, 1.5), ray_direction=(0.6, 0.0, -0.8)
    )
    assert (target.x, target.y) == pytest.approx((1.125, 0.0))


def test_there_inside_an_obstacle_moves_to_a_free_cell():
    costmap = room_costmap(SCENE2.objects)
    # P just inside the bed's footprint edge: the nearest free cell is within 0.5 m.
    target = decide_target(
        goto(dem="there"),
        SCENE2,
        floor_point=(3.55, 4.5),
        costmap=costmap,
        robot_pose=Pose2D(1.0, 2.0),
    )
    assert costmap.cost_at(target.approach.x, target.approach.y) < INSCRIBED
    assert math.hypot(target.approach.x - 3.55, target.approach.y - 4.5) <= 0.5


def test_here_goes_to_the_person():
    costmap = room_costmap(SCENE2.objects)
    target = decide_target(
        goto(dem="here"),
        SCENE2,
        person_position=(2.0, 2.0),
        costmap=costmap,
        robot_pose=Pose2D(0.6, 2.0),
    )
    assert (target.kind, target.x, target.y) == ("person", 2.0, 2.0)
    assert math.hypot(target.approach.x - 2.0, target.approach.y - 2.0) == pytest.approx(
        0.8, abs=0.01
    )
    # The robot stops on its own side, facing the person.
    assert target.approach.x < 2.0
    assert abs(math.remainder(target.approach.theta, 2 * math.pi)) < 0.2


def test_unreachable_object_in_a_closed_room():
    # The safe sits in a walled-off cell of the map: no approach pose is reachable.
    safe = WorldObject(id="safe", category="safe", position=(4.8, 4.8), size=(0.3, 0.3, 0.5))
    world = SemanticMap(objects=(safe,))
    costmap = room_costmap()
    grid = costmap.occupancy.grid.copy()
    wall = OccupancyMap.from_grid(grid, resolution=0.05)
    r0, c0 = wall.world_to_cell(4.0, 4.0)
    grid[r0:, c0] = 100
    grid[r0, c0:] = 100
    costmap = Costmap.from_occupancy(OccupancyMap.from_grid(grid, resolution=0.05))
    with pytest.raises(Unreachable) as caught:
        decide_target(goto("safe", dem="that"), world, costmap=costmap, robot_pose=Pose2D(1.0, 1.0))
    assert caught.value.prompt == "unreachable"
    # Without the robot pose the closed room's inside is free, so a pose is found.
    assert decide_target(goto("safe"), world, costmap=costmap).approach is not None


def test_unreachable_point_outside_the_map():
    costmap = room_costmap()
    with pytest.raises(Unreachable):
        decide_target(
            goto(dem="there"),
            SCENE2,
            floor_point=(9.0, 9.0),
            costmap=costmap,
            robot_pose=Pose2D(1.0, 1.0),
        )


def test_rejects_non_goto_and_unknown_rule():
    with pytest.raises(ValueError, match="goto"):
        decide_target(Instruction(action="stop"), SCENE2)
    with pytest.raises(ValueError, match="rule"):
        decide_target(goto("chair", dem="that"), SCENE2, floor_point=(1, 1), rule="closest")


def test_target_json():
    target = decide_target(goto("bed"), SCENE2)
    data = target.to_json()
    assert data["object"] == "bed"
    assert data["kind"] == "object"
    assert len(data["approach"]) == 3
