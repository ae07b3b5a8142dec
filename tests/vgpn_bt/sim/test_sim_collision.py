"""Bumper contacts from the occupancy map and the footprint."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from drivers.kobuki.driver import KobukiDriver
from drivers.kobuki.fake_firmware import UNSENSED_CONTACT, FakeKobuki
from vgpn_bt.sim.collision import (
    BUMPER_CENTRE,
    BUMPER_LEFT,
    BUMPER_RIGHT,
    FootprintCollision,
)
from vgpn_bt.world.occupancy import OccupancyMap


def room(width_m: float = 4.0, height_m: float = 3.0, resolution: float = 0.05) -> OccupancyMap:
    """Free inside, one-cell walls around the edge; origin at (0, 0)."""
    rows, cols = int(round(height_m / resolution)), int(round(width_m / resolution))
    grid = np.zeros((rows, cols), dtype=np.int8)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 100
    return OccupancyMap.from_grid(grid, resolution=resolution, origin=(0.0, 0.0, 0.0))


def test_clearance_is_the_distance_to_the_nearest_wall_edge():
    collision = FootprintCollision(room())
    # The left wall's cells span x in [0, 0.05]: at x = 1.0 the gap is 0.95 m.
    assert collision.clearance(1.0, 1.5) == pytest.approx(0.95, abs=0.01)
    assert collision.penetration(1.0, 1.5) == 0.0
    assert collision.penetration(0.15, 1.5) == pytest.approx(0.08, abs=0.01)
    assert collision.clearance(-1.0, 1.5) <= 0.0  # outside the grid is an obstacle


def test_driving_into_walls_presses_the_bumper_on_the_contact_side():
    collision = FootprintCollision(room())
    assert collision(3.95 - 0.19, 1.5, 0.0) == 0  # 1 cm short of the wall ahead (x = 3.95)
    assert collision(3.95 - 0.17, 1.5, 0.0) == BUMPER_CENTRE
    collision = FootprintCollision(room())
    assert collision(2.0, 2.95 - 0.17, 0.0) == BUMPER_LEFT  # wall on the left (+y)
    collision = FootprintCollision(room())
    assert collision(2.0, 0.05 + 0.17, 0.0) == BUMPER_RIGHT
    collision = FootprintCollision(room())
    assert collision(2.0, 0.05 + 0.17, math.pi / 2) == UNSENSED_CONTACT  # reversing into it
    collision = FootprintCollision(room())
    assert collision(2.0, 0.05 + 0.17, 2.5) == UNSENSED_CONTACT  # behind, to one side


def test_a_base_backing_into_a_wall_stops_without_a_bumper():
    # The Kobuki's bumper spans its front half: backing into a wall presses nothing; the wheels
    # stop (and the motion times out), the robot is not left pinned in an emergency stop.
    with FakeKobuki(pose=(2.0, 0.30, math.pi / 2), collision=FootprintCollision(room())) as fake,\
            KobukiDriver(fake.port, stale_after_s=2.0) as driver:
        driver.wait_until_streaming(timeout=5.0)
        y = fake.true_pose[1]
        for _ in range(100):  # 5 s of "back up at 0.1 m/s", renewed at 20 Hz
            driver.set_velocity(-0.1, 0.0)
            time.sleep(0.05)
            if fake.true_pose[1] == y and y < 0.25:
                break  # stopped moving
            y = fake.true_pose[1]
        state = driver.snapshot()
    assert 0.05 + 0.17 < fake.true_pose[1] < 0.05 + 0.19  # stopped at the wall
    assert state.basic_sensor.bumper == 0


def test_a_base_touching_a_wall_may_turn_and_back_away_but_not_push_on():
    collision = FootprintCollision(room(), start=(0.2, 1.5))  # 0.03 m into the left wall
    assert collision(0.2, 1.5, 1.0) == 0  # turning in place
    assert collision(0.19, 1.5, 1.0) != 0  # deeper
    assert collision(0.21, 1.5, 1.0) == 0  # away, still touching
    assert collision(0.205, 1.5, 1.0) != 0  # back in again
    assert collision(0.30, 1.5, 1.0) == 0  # clear


def test_the_person_is_an_obstacle():
    collision = FootprintCollision(room(), discs=[(2.0, 1.5, 0.25)])
    assert collision(2.0 - 0.5, 1.5, 0.0) == 0
    assert collision(2.0 - 0.40, 1.5, 0.0) == BUMPER_CENTRE
