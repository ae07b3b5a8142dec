"""Global planners on the costmap, registered by name (``pyastar2d`` is the default).

Every planner turns costs into traversal weights the way ROS's global planners do: a neutral
cost plus a factor times the cell's cost (``1 + cost_factor * cost / 252``), cells at or above
INSCRIBED blocked, unknown cells (when allowed, Nav2's default) as the most expensive
traversable cells. A goal inside inflation (a pointing target often is) is moved to the nearest
traversable cell within ``tolerance`` (NavFn's 0.5 m) that the start can reach; a start inside
inflation (after a bump) may leave through cells that are not lethal.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from vgpn_bt.navigation.costmap import INSCRIBED, LETHAL, NO_INFORMATION, Costmap
from vgpn_bt.world.frames import Pose2D


class PlanningError(RuntimeError):
    """No plan could be made; ``reason`` is a short machine-readable word."""

    reason = "no_path"


class StartBlocked(PlanningError):
    """The start pose is in a lethal cell or off the map."""

    reason = "start_blocked"


class GoalUnreachable(PlanningError):
    """No traversable cell within tolerance of the goal is reachable from the start."""

    reason = "goal_unreachable"


@dataclass(frozen=True)
class PlannerConfig:
    """Options shared by the planners.

    Args:
        tolerance: how far (m) the goal may be moved to a traversable cell (NavFn: 0.5).
        allow_unknown: plan through unknown cells (Nav2 default true).
        cost_factor: weight of a cell's cost relative to the neutral step cost.
        start_escape_radius: how far (m) a start inside inflation may travel through
            non-lethal inflated cells to get out.
        shortcut: pull the grid path taut between its corners where the straight line is no
            costlier than the stretch it replaces (8-connected A* with Chebyshev steps
            wanders in open space at no cost; this takes the wander out).
    """

    tolerance: float = 0.5
    allow_unknown: bool = True
    cost_factor: float = 3.0
    start_escape_radius: float = 0.3
    shortcut: bool = True


@dataclass(frozen=True)
class Plan:
    """A planned path.

    Args:
        xy: (N, 2) waypoints in map metres, start to goal, about one cell apart.
        goal: the goal actually planned to (after the tolerance search).
        requested_goal: the goal as asked.
        cells: (M, 2) (row, col) cells of the raw grid path.
        planner: the planner's registered name.
        planning_time_s: wall time of the whole plan() call.
    """

    xy: np.ndarray = field(repr=False)
    goal: Pose2D
    requested_goal: Pose2D
    cells: np.ndarray = field(repr=False)
    planner: str = ""
    planning_time_s: float = 0.0

    @cached_property
    def poses(self) -> tuple[Pose2D, ...]:
        """The waypoints as poses, each with its segment's heading; the last is the goal."""
        xy = self.xy
        headings = np.arctan2(np.diff(xy[:, 1]), np.diff(xy[:, 0]))
        poses = [
            Pose2D(float(x), float(y), float(h))
            for (x, y), h in zip(xy[:-1], headings, strict=True)
        ]
        poses.append(self.goal)
        return tuple(poses)

    @property
    def length(self) -> float:
        """Path length (m)."""
        xy = self.xy
        return float(np.sum(np.hypot(*np.diff(xy, axis=0).T))) if len(xy) > 1 else 0.0


PLANNERS: dict[str, type[GlobalPlanner]] = {}


def register_planner(name: str) -> Callable[[type[GlobalPlanner]], type[GlobalPlanner]]:
    """Class decorator: make a planner available to ``create_planner(name)``."""

    def decorate(cls: type[GlobalPlanner]) -> type[GlobalPlanner]:
        if name in PLANNERS:
            raise ValueError(f"planner {name!r} is already registered")
        cls.name = name
        PLANNERS[name] = cls
        return cls

    return decorate


def create_planner(name: str = "pyastar2d", **options) -> GlobalPlanner:
    """A planner by its registered name.

    Raises:
        KeyError: no planner has this name (the message lists the known ones).
    """
    try:
        cls = PLANNERS[name]
    except KeyError:
        raise KeyError(f"unknown planner {name!r}; known: {sorted(PLANNERS)}") from None
    return cls(config=PlannerConfig(**options))


class GlobalPlanner:
    """Base class: weights, start/goal handling and path post-processing; subclasses search.

    Args:
        config: the shared options.
    """

    name = "base"

    def __init__(self, *, config: PlannerConfig | None = None) -> None:
        self.config = config or PlannerConfig()
        self._weights_cache: tuple[Costmap, np.ndarray] | None = None

    def search(
        self, weights: np.ndarray, start: tuple[int, int], goal: tuple[int, int]
    ) -> np.ndarray | None:
        """Find a path of (row, col) cells on finite weights (>= 1; inf = blocked), or None."""
        raise NotImplementedError

    def weights(self, costmap: Costmap) -> np.ndarray:
        """Traversal weight per cell: 1 + factor * cost / 252, blocked cells inf."""
        costs = costmap.costs.astype(np.float32)
        weights = 1.0 + self.config.cost_factor * np.minimum(costs, INSCRIBED - 1) / (INSCRIBED - 1)
        blocked = costmap.costs >= INSCRIBED
        unknown = costmap.costs == NO_INFORMATION
        if self.config.allow_unknown:
            blocked &= ~unknown
        weights[blocked] = np.inf
        return weights.astype(np.float32)

    def _cached_weights(self, costmap: Costmap) -> np.ndarray:
        """The weights of the last costmap planned on (costmaps are not edited in place)."""
        cached = self._weights_cache
        if cached is None or cached[0] is not costmap:
            cached = (costmap, self.weights(costmap))
            self._weights_cache = cached
        return cached[1]

    def plan(self, costmap: Costmap, start: Pose2D, goal: Pose2D) -> Plan:
        """Plan from start to goal.

        Args:
            costmap: the inflated costmap.
            start: the robot's pose (map).
            goal: the wanted pose (map); its heading is kept for the last pose.

        Returns:
            The Plan.

        Raises:
            StartBlocked: start off the map or in a lethal cell.
            GoalUnreachable: nothing traversable within tolerance of the goal is connected to
                the start.
        """
        begin = time.perf_counter()
        weights = self._cached_weights(costmap)
        start_cell = costmap.world_to_cell(start.x, start.y)
        if not costmap.in_bounds(*start_cell):
            raise StartBlocked(f"start ({start.x:.2f}, {start.y:.2f}) is off the map")
        if costmap.costs[start_cell] == LETHAL:
            raise StartBlocked(f"start ({start.x:.2f}, {start.y:.2f}) is inside an obstacle")
        if not np.isfinite(weights[start_cell]):
            weights = weights.copy()
            self._open_escape(costmap, weights, start)
        goal_cell = self._goal_cell(costmap, weights, start, goal)
        cells = self.search(weights, start_cell, goal_cell)
        if cells is not None:
            cells = np.asarray(cells)
        if cells is None:
            raise GoalUnreachable(
                f"no path from ({start.x:.2f}, {start.y:.2f}) to ({goal.x:.2f}, {goal.y:.2f})"
            )
        gx, gy = costmap.cell_to_world(*goal_cell)
        moved = math.hypot(gx - goal.x, gy - goal.y) > costmap.resolution
        planned_goal = Pose2D(gx, gy, goal.theta) if moved else goal
        xy = costmap.occupancy.cells_to_world(cells[:, 0], cells[:, 1])
        xy[0] = (start.x, start.y)
        xy[-1] = (planned_goal.x, planned_goal.y)
        if self.config.shortcut and len(xy) > 2:
            xy = self._shortcut(costmap, xy, cells)
        xy = self._resample(xy, spacing=costmap.resolution)
        elapsed = time.perf_counter() - begin
        return Plan(
            xy=xy,
            goal=planned_goal,
            requested_goal=goal,
            cells=np.asarray(cells),
            planner=self.name,
            planning_time_s=elapsed,
        )

    def _open_escape(self, costmap: Costmap, weights: np.ndarray, start: Pose2D) -> None:
        """Let a start inside inflation move through non-lethal cells near it (dearly)."""
        reach = int(math.ceil(self.config.start_escape_radius / costmap.resolution))
        r, c = costmap.world_to_cell(start.x, start.y)
        r0, r1 = max(r - reach, 0), min(r + reach + 1, weights.shape[0])
        c0, c1 = max(c - reach, 0), min(c + reach + 1, weights.shape[1])
        rows, cols = np.mgrid[r0:r1, c0:c1]
        near = np.hypot(rows - r, cols - c) <= reach
        window = weights[r0:r1, c0:c1]
        escape = near & ~np.isfinite(window) & (costmap.costs[r0:r1, c0:c1] < LETHAL)
        window[escape] = 1.0 + 2.0 * self.config.cost_factor

    def _goal_cell(
        self, costmap: Costmap, weights: np.ndarray, start: Pose2D, goal: Pose2D
    ) -> tuple[int, int]:
        cell = costmap.world_to_cell(goal.x, goal.y)
        component = self._start_component(costmap, start)
        goal_ok = costmap.in_bounds(*cell) and np.isfinite(weights[cell])
        if goal_ok and (component == 0 or costmap.components()[cell] in (0, component)):
            return cell
        # The goal is blocked (or in a region the start cannot reach): the nearest traversable
        # cell within tolerance, in the start's region when the start is in one.
        near = costmap.nearest_traversable(
            goal.x,
            goal.y,
            tolerance=self.config.tolerance,
            component=int(component) if component else None,
        )
        if near is None:
            raise GoalUnreachable(
                f"goal ({goal.x:.2f}, {goal.y:.2f}) has no reachable free cell within "
                f"{self.config.tolerance:.2f} m"
            )
        return costmap.world_to_cell(*near)

    def _start_component(self, costmap: Costmap, start: Pose2D) -> int:
        """The traversable region the start is in, or the one it can escape to (0: none)."""
        component = costmap.component_at(start.x, start.y)
        if component:
            return component
        near = costmap.nearest_traversable(
            start.x, start.y, tolerance=self.config.start_escape_radius
        )
        return costmap.component_at(*near) if near is not None else 0

    @staticmethod
    def _shortcut(costmap: Costmap, xy: np.ndarray, cells: np.ndarray) -> np.ndarray:
        """String-pull the path through its corners (see ``PlannerConfig.shortcut``)."""
        steps = np.diff(cells, axis=0)
        turns = np.nonzero(np.any(steps[1:] != steps[:-1], axis=1))[0] + 1
        corners = np.concatenate(([0], turns, [len(xy) - 1]))
        path_costs = costmap.costs[cells[:, 0], cells[:, 1]].astype(np.int32)
        path_costs[path_costs == NO_INFORMATION] = INSCRIBED - 1
        kept = [0]
        i = 0
        while i < len(corners) - 1:
            j = i + 1
            # Extend the straight line over as many corners as it stays no costlier.
            while j + 1 < len(corners) and GlobalPlanner._line_ok(
                costmap,
                cells[corners[i]],
                cells[corners[j + 1]],
                int(path_costs[corners[i] : corners[j + 1] + 1].max()),
            ):
                j += 1
            kept.append(j)
            i = j
        return xy[corners[kept]]

    @staticmethod
    def _line_ok(costmap: Costmap, a: np.ndarray, b: np.ndarray, limit: int) -> bool:
        """The straight line a-b (cells) stays below INSCRIBED and at most ``limit``."""
        samples = int(2 * max(abs(b[0] - a[0]), abs(b[1] - a[1]))) + 2
        t = np.linspace(0.0, 1.0, samples)
        rows = np.rint(a[0] + t * (b[0] - a[0])).astype(np.intp)
        cols = np.rint(a[1] + t * (b[1] - a[1])).astype(np.intp)
        costs = costmap.costs[rows, cols].astype(np.int32)
        costs[costs == NO_INFORMATION] = INSCRIBED - 1
        peak = int(costs.max())
        return peak <= limit and peak < INSCRIBED

    @staticmethod
    def _resample(xy: np.ndarray, *, spacing: float) -> np.ndarray:
        """Points along the polyline about ``spacing`` apart, keeping every vertex."""
        if len(xy) < 2:
            return xy
        pieces = [xy[:1]]
        for a, b in zip(xy[:-1], xy[1:], strict=True):
            count = max(int(math.ceil(float(np.hypot(*(b - a))) / spacing)), 1)
            t = (np.arange(1, count + 1) / count)[:, None]
            pieces.append(a + t * (b - a))
        return np.concatenate(pieces)


@register_planner("pyastar2d")
class PyAstar2DPlanner(GlobalPlanner):
    """C++ 8-connected A* (pyastar2d): fast; diagonal steps cost like straight ones."""

    def search(self, weights, start, goal):
        import pyastar2d

        return pyastar2d.astar_path(weights, start, goal, allow_diagonal=True)


@register_planner("astar")
class OctileAStarPlanner(GlobalPlanner):
    """Pure-Python 8-connected A* with Euclidean step costs (slow; exact; no native code)."""

    def search(self, weights, start, goal):
        height, width = weights.shape
        sqrt2 = math.sqrt(2.0)
        steps = [
            (-1, 0, 1.0),
            (1, 0, 1.0),
            (0, -1, 1.0),
            (0, 1, 1.0),
            (-1, -1, sqrt2),
            (-1, 1, sqrt2),
            (1, -1, sqrt2),
            (1, 1, sqrt2),
        ]
        gr, gc = goal

        def heuristic(r: int, c: int) -> float:
            dr, dc = abs(r - gr), abs(c - gc)
            return (dr + dc) + (sqrt2 - 2.0) * min(dr, dc)

        best = {start: 0.0}
        parent: dict[tuple[int, int], tuple[int, int]] = {}
        frontier = [(heuristic(*start), 0.0, start)]
        while frontier:
            _, g, cell = heapq.heappop(frontier)
            if cell == goal:
                path = [cell]
                while cell in parent:
                    cell = parent[cell]
                    path.append(cell)
                return np.array(path[::-1])
            if g > best.get(cell, math.inf):
                continue
            r, c = cell
            for dr, dc, length in steps:
                nr, nc = r + dr, c + dc
                if not (0 <= nr < height and 0 <= nc < width):
                    continue
                w = weights[nr, nc]
                if not math.isfinite(w):
                    continue
                ng = g + length * float(w)
                if ng < best.get((nr, nc), math.inf):
                    best[(nr, nc)] = ng
                    parent[(nr, nc)] = cell
                    heapq.heappush(frontier, (ng + heuristic(nr, nc), ng, (nr, nc)))
        return None
