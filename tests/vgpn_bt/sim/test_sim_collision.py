"""Bumper contacts from the occupancy map and the footprint."""

from __future__ import annotations

import math

import numpy as np
import pytest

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
    assert collision(2.0, 0.05 + 0.17, math.pi / 2) == BUMPER_CENTRE  # reversing into it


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
