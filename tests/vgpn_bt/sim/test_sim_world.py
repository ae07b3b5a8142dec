"""The assembled world: bundled data consistent, the fake base through the real driver."""

from __future__ import annotations

import math
import os
import time
from pathlib import Path

import numpy as np
import pytest

from drivers.kobuki.driver import KobukiDriver
from drivers.kobuki.events import BumperEvent
from vgpn_bt.sim.collision import KOBUKI_RADIUS_M
from vgpn_bt.sim.scenario import ScenarioError, load_scenario, scenario_from_dict
from vgpn_bt.sim.shapes import Box
from vgpn_bt.sim.world import SimWorld, object_rgb, wall_boxes
from vgpn_bt.world.semantic_map import load_semantic_map

DATA = Path(__file__).resolve().parents[3] / "vgpn_bt" / "sim" / "data"
SCENARIOS = sorted((DATA / "scenarios").glob("*.yaml"))
WORLDS = sorted(p for p in (DATA / "worlds").glob("*.yaml") if not p.stem.endswith("_map"))


@pytest.mark.parametrize("path", WORLDS, ids=lambda p: p.stem)
def test_bundled_occupancy_maps_agree_with_their_objects(path):
    semantic_map = load_semantic_map(path)
    occupancy = semantic_map.load_occupancy()
    mask = occupancy.occupied_mask()
    rows, cols = np.nonzero(np.ones_like(mask))
    centres = occupancy.cells_to_world(rows, cols)
    for obj in semantic_map.objects:
        box = Box(center=obj.position, size=obj.size, yaw=obj.yaw)
        inside = box.contains_xy(centres[:, 0], centres[:, 1])
        assert inside.any(), obj.id
        assert mask[rows[inside], cols[inside]].all(), f"{obj.id} not occupied in the map"
    # Closed all round (walls, the closed door): every line out of the room meets an obstacle.
    free_rows, free_cols = np.nonzero(occupancy.grid == 0)
    inside = occupancy.cells_to_world(free_rows, free_cols).mean(axis=0)
    for angle in np.linspace(0.0, 2 * math.pi, 16, endpoint=False):
        steps = np.arange(0.0, 20.0, occupancy.resolution / 2)
        xs, ys = inside[0] + steps * math.cos(angle), inside[1] + steps * math.sin(angle)
        assert any(occupancy.is_occupied(px, py) for px, py in zip(xs, ys, strict=True))


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_bundled_scenarios_are_staged_so_the_camera_sees_who_it_should(path):
    scenario = load_scenario(path)
    world = SimWorld.from_scenario(scenario, start=False)
    x, y, _ = scenario.robot_pose
    assert world.collision.clearance(x, y) > KOBUKI_RADIUS_M + 0.05, "robot too close to walls"
    for turn in scenario.turns:
        world.begin_turn(turn)
        world.camera.grab()
        people = world.camera.true_people()
        if turn.expect.prompt == "cant_see_you":
            assert people == []
            continue
        (person,) = people
        distance = math.dist(scenario.person.position, (x, y))
        assert 1.5 <= distance <= 4.0
        assert {"right_eye", "left_eye", "right_wrist", "left_wrist"} <= set(person.keypoints)
        target = world.target_point(turn)
        if target is not None:
            assert world.person.floor_point() is not None
            if turn.pointing_error_deg == (0.0, 0.0):
                assert world.person.floor_point() == pytest.approx(target, abs=0.01)


def test_scene2_imprecise_pointing_lands_by_the_bed_nearest_the_meant_chair():
    scenario = load_scenario(DATA / "scenarios" / "scene2_chair.yaml")
    world = SimWorld.from_scenario(scenario, start=False)
    (turn,) = scenario.turns
    world.begin_turn(turn)
    floor = world.person.floor_point()
    chairs = world.semantic_map.matching("chair")
    nearest = min(chairs, key=lambda c: c.distance_to_floor_point(*floor))
    assert nearest.id == turn.expect.object
    bed = world.semantic_map.get("bed_1")
    assert bed.distance_to_floor_point(*floor) < 0.3
    assert math.dist(floor, world.target_point(turn)) > 0.4  # imprecise indeed


def test_objects_take_their_colour_word_and_walls_skip_objects():
    semantic_map = load_semantic_map(DATA / "worlds" / "scene1.yaml")
    door = semantic_map.get("door_1")
    assert object_rgb(semantic_map.get("chair_1")) == pytest.approx((0.12, 0.12, 0.13))
    occupancy = semantic_map.load_occupancy()
    objects = [Box(center=o.position, size=o.size, yaw=o.yaw, name=o.id) for o in
               semantic_map.objects]
    walls = wall_boxes(occupancy, exclude=objects)
    plain = [w for w in walls if w.name == "wall"]
    assert 4 <= len(plain) <= 8
    for wall in plain:
        assert not wall.contains_xy(*door.position)
    (lintel,) = [w for w in walls if w.name == "wall above door_1"]
    assert lintel.base_z == pytest.approx(door.height)


def test_a_scenario_naming_a_missing_object_fails_when_the_world_is_built(tmp_path):
    scenario = scenario_from_dict(
        {
            "world": str(DATA / "worlds" / "scene1.yaml"),
            "robot": {"pose": [1, 2.5, 0]},
            "person": {"position": [3.5, 3.2]},
            "turns": [{"say": "go to that chair", "point_at": "chair_9"}],
        },
        path=tmp_path / "s.yaml",
    )
    with pytest.raises(ScenarioError, match=r"turns\[0\]\.point_at: no object 'chair_9'"):
        SimWorld.from_scenario(scenario, start=False)


@pytest.mark.timeout(30)
def test_the_real_driver_drives_the_fake_base_into_a_wall_and_the_bumper_stops_it():
    scenario = scenario_from_dict(
        {
            "world": str(DATA / "worlds" / "scene1.yaml"),
            "robot": {"pose": [6.2, 1.0, 0.0]},  # 0.7 m short of the far wall, facing it
            "turns": [{"say": "go forward"}],
        }
    )
    with SimWorld.from_scenario(scenario) as world:
        assert os.path.exists(world.port)
        events: list[BumperEvent] = []
        with KobukiDriver(world.port) as driver:
            driver.add_listener(lambda e: events.append(e) if isinstance(e, BumperEvent) else None)
            driver.wait_until_streaming(timeout=5.0)
            deadline = time.monotonic() + 10.0
            while not any(e.pressed for e in events) and time.monotonic() < deadline:
                driver.set_velocity(0.3, 0.0)
                time.sleep(0.05)
            driver.set_velocity(0.0, 0.0)
            assert any(e.pressed and e.bumper == "centre" for e in events)
            x, y, _ = world.true_pose()
            # Stopped at the wall (inner face x = 6.9) without passing into it.
            assert 6.9 - KOBUKI_RADIUS_M - 0.05 < x <= 6.9 - KOBUKI_RADIUS_M + 0.01
            assert driver.odometry().x == pytest.approx(x - 6.2, abs=0.05)
            # The camera rides on the base: it is at the base's true pose.
            world.camera.grab()
            assert world.camera.last_T_map_camera[0, 3] == pytest.approx(world.true_pose()[0])
        port = world.port
    assert not os.path.exists(port)
