"""A scenario that puts the robot, the person or an object inside a wall or off the map runs,
but says so: a warning naming the item and where it is (logged, and in `vgpn sim --json`)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vgpn_bt.sim.collision import KOBUKI_RADIUS_M, FootprintCollision
from vgpn_bt.sim.placement import placement_warnings
from vgpn_bt.sim.scenario import load_scenario, scenario_from_dict
from vgpn_bt.sim.world import PERSON_RADIUS_M
from vgpn_bt.world.occupancy import OccupancyMap
from vgpn_bt.world.semantic_map import load_semantic_map, semantic_map_from_dict

ROOT = Path(__file__).resolve().parents[3]
DATA = ROOT / "vgpn_bt" / "sim" / "data"
SCENE1 = DATA / "worlds" / "scene1.yaml"


def warnings_for(scenario, semantic_map, occupancy):
    return placement_warnings(scenario, semantic_map,
                              FootprintCollision(occupancy, radius=KOBUKI_RADIUS_M),
                              robot_radius=KOBUKI_RADIUS_M, person_radius=PERSON_RADIUS_M)


def scene1_scenario(robot, person):
    return scenario_from_dict({"world": str(SCENE1), "robot": {"pose": robot},
                               "person": {"position": person}, "turns": [{"say": "turn left"}]})


@pytest.mark.parametrize("path", sorted((DATA / "scenarios").glob("*.yaml")), ids=lambda p: p.stem)
def test_the_bundled_scenarios_place_everything_on_the_floor(path):
    scenario = load_scenario(path)
    semantic_map = load_semantic_map(scenario.world)

    assert warnings_for(scenario, semantic_map, semantic_map.load_occupancy()) == []


def test_the_robot_off_the_map_and_the_person_in_a_wall_are_named_with_where_they_are():
    semantic_map = load_semantic_map(SCENE1)  # walls 0.1 m thick: x 0.0..0.1 and 6.9..7.0
    scenario = scene1_scenario([20.0, 2.5, 0.0], [6.95, 3.2])

    assert warnings_for(scenario, semantic_map, semantic_map.load_occupancy()) == [
        "<scenario>: robot.pose: the robot at (20.00, 2.50) is off the map "
        "(x -0.50..7.50, y -0.50..5.50)",
        "<scenario>: person.position: the person at (6.95, 3.20) is inside a wall or object",
    ]


def test_a_footprint_across_a_wall_says_by_how_much():
    semantic_map = load_semantic_map(SCENE1)
    scenario = scene1_scenario([0.2, 2.5, 0.0], [3.0, 3.0])

    (warning,) = warnings_for(scenario, semantic_map, semantic_map.load_occupancy())

    # The wall's face is at x = 0.1: the base (radius 0.18 m) reaches 0.08 m into it.
    assert warning == ("<scenario>: robot.pose: the robot at (0.20, 2.50) overlaps a wall or "
                       "object by 0.08 m")


def test_an_object_buried_in_a_wall_or_off_the_map_is_named():
    grid = np.zeros((40, 40), np.int8)  # 4 m x 4 m at 0.1 m; a wall 1 m thick at x 3..4
    grid[:, 30:] = 100
    grid[10:14, 10:14] = 100  # a mapped table in the room
    grid[10:14, 26:30] = 100  # a shelf against the wall
    grid[20:24, 33:37] = 100  # a cupboard drawn inside the wall
    occupancy = OccupancyMap.from_grid(grid, resolution=0.1)
    semantic_map = semantic_map_from_dict({"objects": [
        {"id": "table", "category": "table", "position": [1.2, 1.2], "size": [0.4, 0.4, 0.7]},
        {"id": "shelf", "category": "shelf", "position": [2.8, 1.2], "size": [0.4, 0.4, 1.8]},
        {"id": "cupboard", "category": "cupboard", "position": [3.5, 2.2],
         "size": [0.4, 0.4, 1.8]},
        {"id": "lamp", "category": "lamp", "position": [5.0, 1.0], "size": [0.3, 0.3, 1.5]},
    ]}, path="room.yaml")
    scenario = scenario_from_dict({"world": str(SCENE1), "robot": {"pose": [1.0, 3.0, 0.0]},
                                   "turns": [{"say": "turn left"}]})

    assert warnings_for(scenario, semantic_map, occupancy) == [
        "room.yaml: objects[2] (id 'cupboard'): the cupboard at (3.50, 2.20) is inside a wall "
        "(no floor within 0.1 m of it)",
        "room.yaml: objects[3] (id 'lamp'): the lamp at (5.00, 1.00) is off the map "
        "(x 0.00..4.00, y 0.00..4.00)",
    ]


@pytest.mark.timeout(300)
def test_vgpn_sim_logs_the_warnings_and_lists_them_in_its_json(tmp_path):
    scenario = tmp_path / "misplaced.yaml"
    scenario.write_text(f"world: {SCENE1}\nrobot: {{pose: [1.5, 2.5, 0.0]}}\n"
                        "person: {position: [6.95, 3.2]}\nturns:\n  - say: turn left\n")

    result = subprocess.run([sys.executable, "-m", "vgpn_bt", "sim", str(scenario), "--text",
                             "--json"], capture_output=True, text=True, timeout=240, cwd=ROOT)

    payload = json.loads(result.stdout)
    warning = (f"{scenario}: person.position: the person at (6.95, 3.20) is inside a wall or "
               "object")
    assert payload["warnings"] == [warning]
    assert len(payload["interactions"]) == 1  # it still ran
    assert f"WARNING vgpn_bt.sim.world: {warning}" in result.stderr
