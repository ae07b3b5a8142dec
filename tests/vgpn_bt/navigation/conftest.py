"""Fixtures for closed-loop navigation: the real Kobuki driver on the fake firmware's pty.

The fake firmware asks ``collision(x, y, theta)`` for every step; here that is the robot's
0.18 m disc against a "true world" grid (the map plus anything the map does not know about),
with the bumper segment chosen by where the contact is.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from drivers.kobuki.driver import KobukiDriver
from drivers.kobuki.fake_firmware import FakeKobuki
from vgpn_bt.navigation.costmap import Costmap
from vgpn_bt.world.frames import Pose2D
from vgpn_bt.world.occupancy import OccupancyMap

RES = 0.05
ROBOT_RADIUS = 0.18
RIGHT, CENTRE, LEFT = 0x01, 0x02, 0x04


def room_grid(size_m: float = 5.0) -> np.ndarray:
    """A walled square room with a wall segment in the middle (from x = 2.5 m, y 0..3 m)."""
    n = int(round(size_m / RES))
    grid = np.zeros((n, n), dtype=np.int8)
    grid[:2, :] = grid[-2:, :] = grid[:, :2] = grid[:, -2:] = 100
    grid[: int(3.0 / RES), int(2.5 / RES) : int(2.5 / RES) + 2] = 100
    return grid


class DiscCollision:
    """Bumper bits for the robot's disc overlapping occupied cells of a grid."""

    def __init__(self, occupancy: OccupancyMap, radius: float = ROBOT_RADIUS) -> None:
        self.occupancy = occupancy
        self.radius = radius
        rows, cols = np.nonzero(occupancy.grid >= 100)
        self.cells = occupancy.cells_to_world(rows, cols)
        self.contacts = 0

    def __call__(self, x: float, y: float, theta: float) -> int:
        d = np.hypot(self.cells[:, 0] - x, self.cells[:, 1] - y)
        # A cell counts when its square reaches into the disc.
        touching = d < self.radius + self.occupancy.resolution / 2
        if not touching.any():
            return 0
        self.contacts += 1
        k = int(np.argmin(np.where(touching, d, np.inf)))
        angle = math.remainder(
            math.atan2(self.cells[k, 1] - y, self.cells[k, 0] - x) - theta, 2 * math.pi
        )
        if abs(angle) <= math.radians(30):
            return CENTRE
        return LEFT if angle > 0 else RIGHT


@pytest.fixture
def room():
    """(map costmap, true-world occupancy) for the walled room."""
    grid = room_grid()
    occupancy = OccupancyMap.from_grid(grid, resolution=RES)
    return Costmap.from_occupancy(occupancy), occupancy


def start_base(start: Pose2D, world: OccupancyMap):
    fake = FakeKobuki(pose=(start.x, start.y, start.theta), collision=DiscCollision(world)).start()
    driver = KobukiDriver(fake.port).start()
    driver.wait_until_streaming(timeout=5.0)
    return fake, driver


@pytest.fixture
def base_factory():
    """Start a fake + driver pair at a pose in a world; stopped at teardown."""
    started = []

    def make(start: Pose2D, world: OccupancyMap):
        fake, driver = start_base(start, world)
        started.append((fake, driver))
        return fake, driver

    yield make
    for fake, driver in reversed(started):
        driver.stop()
        fake.stop()
