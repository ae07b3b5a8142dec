"""Occupancy maps for simulated rooms, consistent with their semantic maps.

A rectangular room: free inside, walls of ``wall_m`` thickness on its boundary, every object's
footprint occupied, unknown outside the walls; saved the way Nav2's map saver does. This is how
the bundled worlds' maps were made::

    python -m vgpn_bt.sim.rasterize vgpn_bt/sim/data/worlds/scene1.yaml --room 0 0 7 5
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from vgpn_bt.sim.shapes import Box
from vgpn_bt.world.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap, save_occupancy_map
from vgpn_bt.world.semantic_map import WorldObject, load_semantic_map

MARGIN_M = 0.5


def room_occupancy(
    objects: Sequence[WorldObject],
    *,
    room: tuple[float, float, float, float],
    resolution: float = 0.05,
    wall_m: float = 0.10,
) -> OccupancyMap:
    """Rasterise a rectangular room with its objects.

    Args:
        objects: the semantic map's objects (their footprints become occupied).
        room: (x_min, y_min, x_max, y_max) of the walls' outer edges, map metres.
        resolution: metres per cell.
        wall_m: wall thickness (m), inside the room's outer edges.

    Returns:
        The OccupancyMap; its origin is ``MARGIN_M`` outside the room's lower-left corner.
    """
    x0, y0, x1, y1 = room
    width = int(math.ceil((x1 - x0 + 2 * MARGIN_M) / resolution))
    height = int(math.ceil((y1 - y0 + 2 * MARGIN_M) / resolution))
    origin = (x0 - MARGIN_M, y0 - MARGIN_M, 0.0)
    grid = np.full((height, width), UNKNOWN, dtype=np.int8)
    occupancy = OccupancyMap.from_grid(grid, resolution=resolution, origin=origin)
    rows, cols = np.mgrid[0:height, 0:width]
    centres = occupancy.cells_to_world(rows.ravel(), cols.ravel())
    x, y = centres[:, 0].reshape(height, width), centres[:, 1].reshape(height, width)
    inside_outer = (x > x0) & (x < x1) & (y > y0) & (y < y1)
    inside_inner = (x > x0 + wall_m) & (x < x1 - wall_m) & (y > y0 + wall_m) & (y < y1 - wall_m)
    grid[inside_outer] = OCCUPIED
    grid[inside_inner] = FREE
    for obj in objects:
        box = Box(center=tuple(obj.position), size=tuple(obj.size), yaw=obj.yaw)
        grid[box.contains_xy(x, y)] = OCCUPIED
    return OccupancyMap.from_grid(grid, resolution=resolution, origin=origin)


def main(argv: list[str] | None = None) -> int:
    """Write the occupancy map a semantic map's ``map:`` names, for a rectangular room."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("world", type=Path, help="the semantic map YAML (must have map:)")
    parser.add_argument("--room", type=float, nargs=4, required=True,
                        metavar=("X_MIN", "Y_MIN", "X_MAX", "Y_MAX"))
    parser.add_argument("--resolution", type=float, default=0.05)
    parser.add_argument("--wall", type=float, default=0.10)
    args = parser.parse_args(argv)
    semantic_map = load_semantic_map(args.world)
    if semantic_map.map_path is None:
        parser.error(f"{args.world} has no map: entry")
    occupancy = room_occupancy(
        semantic_map.objects, room=tuple(args.room), resolution=args.resolution,
        wall_m=args.wall,
    )
    print(save_occupancy_map(occupancy, semantic_map.map_path))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
