"""The solid primitives the renderer ray-casts: boxes (furniture, walls) and capsules (a body).

All positions are in the map frame (floor z = 0, z up), in metres; colours are RGB in [0, 1].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Box:
    """An upright box, rotated by ``yaw`` about its vertical axis, its bottom at ``base_z``.

    Args:
        center: (x, y) of the footprint's centre on the floor.
        size: (dx, dy, dz) extents along the box's own axes; dz is the height.
        yaw: rotation about z (rad).
        rgb: surface colour.
        name: what it is (an object id, "wall"); used in error messages and debugging only.
        base_z: height of its bottom face (0: standing on the floor).
    """

    center: tuple[float, float]
    size: tuple[float, float, float]
    yaw: float = 0.0
    rgb: tuple[float, float, float] = (0.6, 0.6, 0.6)
    name: str = ""
    base_z: float = 0.0

    def corners(self) -> np.ndarray:
        """The 8 corners in the map frame, (8, 3)."""
        hx, hy, h = self.size[0] / 2.0, self.size[1] / 2.0, self.size[2]
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        local = np.array(
            [
                [sx * hx, sy * hy, z]
                for sx in (-1, 1)
                for sy in (-1, 1)
                for z in (self.base_z, self.base_z + h)
            ]
        )
        x = self.center[0] + c * local[:, 0] - s * local[:, 1]
        y = self.center[1] + s * local[:, 0] + c * local[:, 1]
        return np.stack((x, y, local[:, 2]), axis=-1)

    def contains_xy(self, x: np.ndarray, y: np.ndarray, *, margin: float = 0.0) -> np.ndarray:
        """True where the floor points (x, y) lie inside the footprint grown by ``margin``."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy = np.asarray(x) - self.center[0], np.asarray(y) - self.center[1]
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        return (np.abs(lx) <= self.size[0] / 2.0 + margin) & (
            np.abs(ly) <= self.size[1] / 2.0 + margin
        )


@dataclass(frozen=True)
class Capsule:
    """The set of points within ``radius`` of the segment a-b.

    Args:
        a, b: the segment's ends (3,) in the map frame; they may coincide (a sphere).
        radius: metres.
        rgb: surface colour.
        name: the body part.
    """

    a: tuple[float, float, float]
    b: tuple[float, float, float]
    radius: float
    rgb: tuple[float, float, float] = (0.8, 0.6, 0.5)
    name: str = ""

    def bounds(self) -> np.ndarray:
        """The 8 corners of an axis-aligned box that contains the capsule, (8, 3)."""
        a, b = np.asarray(self.a, float), np.asarray(self.b, float)
        lo, hi = np.minimum(a, b) - self.radius, np.maximum(a, b) + self.radius
        return np.array(
            [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
        )
