"""Navigation benchmarks (issue 7): plan time, control loop rate and CPU, goal error in the fake.

Run: ``.venv/bin/python benchmarks/navigation_bench.py [--json] [--only plan|control|goals]``

* ``plan``: a 400x400 map (20 m x 20 m at 5 cm: 3x3 rooms with door gaps and 60 random boxes,
  the reference's §4.7 setup), Nav2 inflation (0.18 m inscribed, 0.55 m radius, factor 10);
  costmap build time, and the whole ``plan()`` (weights, A*, goal handling, shortcut, resample)
  corner to corner, median of 15 runs, per registered planner (the pure-Python one: 3 runs).
  Target: pyastar2d plan <= 15 ms.
* ``control``: one RegulatedPurePursuit.compute() on that map's path (median of 2000 calls).
* ``goals``: the NavigationService drives the real Kobuki driver against the fake firmware on a
  pty through a set of goals in a 6 m x 6 m room with obstacles; per goal the final position and
  heading error against the fake's *true* pose, the time, and for the run the control loop's
  achieved rate and its thread CPU per tick. Target: final position error <= 0.1 m.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.append(str(ROOT))

import numpy as np  # noqa: E402

from vgpn_bt.navigation.controller import CollisionAhead, RegulatedPurePursuit  # noqa: E402
from vgpn_bt.navigation.costmap import Costmap  # noqa: E402
from vgpn_bt.navigation.planner import PLANNERS, create_planner  # noqa: E402
from vgpn_bt.world.frames import Pose2D  # noqa: E402
from vgpn_bt.world.occupancy import OccupancyMap  # noqa: E402

RES = 0.05


def rooms_map(seed: int = 0) -> OccupancyMap:
    """400x400: 3x3 rooms with door gaps and 60 random 40 cm boxes."""
    rng = np.random.default_rng(seed)
    grid = np.zeros((400, 400), dtype=np.int8)
    grid[:2, :] = grid[-2:, :] = grid[:, :2] = grid[:, -2:] = 100
    for k in (133, 266):
        grid[k : k + 2, :] = 100
        grid[:, k : k + 2] = 100
        for door in (66, 200, 333):
            grid[k : k + 2, door - 10 : door + 10] = 0
            grid[door - 10 : door + 10, k : k + 2] = 0
    for _ in range(60):
        r, c = rng.integers(12, 380, 2)
        grid[r : r + 8, c : c + 8] = 100
    grid[:20, :20] = 0
    grid[-20:, -20:] = 0
    grid[:2, :] = grid[-2:, :] = grid[:, :2] = grid[:, -2:] = 100
    return OccupancyMap.from_grid(grid, resolution=RES)


def bench_plan() -> dict:
    occupancy = rooms_map()
    builds = []
    for _ in range(7):
        begin = time.perf_counter()
        costmap = Costmap.from_occupancy(occupancy)
        builds.append(time.perf_counter() - begin)
    start, goal = Pose2D(0.5, 0.5, 0.0), Pose2D(19.5, 19.5, 0.0)
    rows = {}
    for name in sorted(PLANNERS):
        planner = create_planner(name)
        planner.plan(costmap, start, goal)  # warm (components cache, imports)
        times, cpu, plan = [], [], None
        for _ in range(15 if name != "astar" else 3):
            begin, begin_cpu = time.perf_counter(), time.thread_time()
            plan = planner.plan(costmap, start, goal)
            times.append(time.perf_counter() - begin)
            cpu.append(time.thread_time() - begin_cpu)
        rows[name] = {
            "median_ms": 1e3 * statistics.median(times),
            "min_ms": 1e3 * min(times),
            "cpu_median_ms": 1e3 * statistics.median(cpu),
            "path_m": plan.length,
            "runs": len(times),
        }
    return {
        "costmap_build_ms": 1e3 * statistics.median(builds),
        "planners": rows,
        "load_average": os.getloadavg()[0],
        "cpus": os.cpu_count(),
    }


def bench_control() -> dict:
    costmap = Costmap.from_occupancy(rooms_map())
    plan = create_planner().plan(costmap, Pose2D(0.5, 0.5), Pose2D(19.5, 19.5))
    controller = RegulatedPurePursuit(costmap=costmap)
    controller.set_path(plan.xy)
    poses = [
        Pose2D(x, y, h)
        for x, y, h in zip(
            plan.xy[:-1:10, 0],
            plan.xy[:-1:10, 1],
            np.arctan2(np.diff(plan.xy[:, 1]), np.diff(plan.xy[:, 0]))[::10],
            strict=False,
        )
    ]
    times = []
    for k in range(2000):
        pose = poses[k % len(poses)]
        if k % len(poses) == 0:
            controller.set_path(plan.xy)
        controller.reset(velocity=(0.2, 0.0))
        begin = time.perf_counter()
        # A collision verdict is still a full compute.
        with contextlib.suppress(CollisionAhead):
            controller.compute(pose, goal=plan.goal, dt=0.05)
        times.append(time.perf_counter() - begin)
    return {
        "compute_median_us": 1e6 * statistics.median(times),
        "compute_p99_us": 1e6 * float(np.percentile(times, 99)),
    }


def room_with_obstacles() -> OccupancyMap:
    n = int(6.0 / RES)
    grid = np.zeros((n, n), dtype=np.int8)
    grid[:2, :] = grid[-2:, :] = grid[:, :2] = grid[:, -2:] = 100
    grid[40:80, 50:54] = 100  # a wall segment
    grid[20:28, 80:100] = 100  # a table
    grid[85:95, 20:30] = 100  # a box
    return OccupancyMap.from_grid(grid, resolution=RES)


GOALS = [
    Pose2D(4.6, 0.6, math.pi / 2),
    Pose2D(4.5, 4.8, math.pi),
    Pose2D(1.0, 5.0, -math.pi / 2),
    Pose2D(1.8, 2.6, 0.0),
    Pose2D(3.6, 3.2, -math.pi / 4),
    Pose2D(0.8, 0.8, math.pi),
]


def bench_goals() -> dict:
    from drivers.kobuki.driver import KobukiDriver
    from drivers.kobuki.fake_firmware import FakeKobuki
    from vgpn_bt.navigation.service import NavigationService

    occupancy = room_with_obstacles()
    costmap = Costmap.from_occupancy(occupancy)
    start = Pose2D(0.8, 0.8, 0.0)
    fake = FakeKobuki(pose=(start.x, start.y, start.theta)).start()
    driver = KobukiDriver(fake.port).start()
    rows = []
    try:
        driver.wait_until_streaming(timeout=5.0)
        with NavigationService(driver, costmap, initial_pose=start) as nav:
            for goal in GOALS:
                goal_id = nav.send_goal(goal)
                state = nav.wait(timeout=120)
                result = nav.result_of(goal_id)
                time.sleep(0.2)
                tx, ty, tt = fake.true_pose
                rows.append(
                    {
                        "goal": [goal.x, goal.y, goal.theta],
                        "state": state,
                        "time_s": result.duration_s,
                        "path_m": result.plans[-1].length if result.plans else None,
                        "true_position_error_m": math.hypot(tx - goal.x, ty - goal.y),
                        "true_yaw_error_rad": abs(math.remainder(tt - goal.theta, 2 * math.pi)),
                        "odometry_position_error_m": result.position_error,
                        "recoveries": len(result.recoveries),
                    }
                )
            stats = nav.loop_stats
            cpu = statistics.mean(stats.cpu) if stats.cpu else 0.0
            wall = statistics.mean(stats.wall) if stats.wall else 0.0
            loop = {
                "rate_hz": stats.rate_hz(),
                "target_hz": nav.config.rate_hz,
                "tick_cpu_ms_mean": 1e3 * cpu,
                "tick_wall_ms_mean": 1e3 * wall,
                "tick_wall_ms_p99": 1e3 * float(np.percentile(stats.wall, 99)),
                "loop_cpu_percent_of_core": 100.0 * cpu * stats.rate_hz(),
            }
    finally:
        driver.stop()
        fake.stop()
    errors = [r["true_position_error_m"] for r in rows]
    return {
        "goals": rows,
        "loop": loop,
        "max_true_position_error_m": max(errors),
        "mean_true_position_error_m": statistics.mean(errors),
        "succeeded": sum(r["state"] == "succeeded" for r in rows),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="one JSON object on stdout")
    parser.add_argument("--only", choices=("plan", "control", "goals"))
    args = parser.parse_args(argv)
    results = {}
    if args.only in (None, "plan"):
        results["plan"] = bench_plan()
    if args.only in (None, "control"):
        results["control"] = bench_control()
    if args.only in (None, "goals"):
        results["goals"] = bench_goals()
    if args.json:
        print(json.dumps(results, indent=2))
        return 0
    if "plan" in results:
        plan = results["plan"]
        print(f"costmap build 400x400: {plan['costmap_build_ms']:.1f} ms (median of 7)")
        print(f"{'planner':<12} {'median ms':>10} {'min ms':>8} {'CPU ms':>8} {'path m':>8}")
        for name, row in plan["planners"].items():
            print(
                f"{name:<12} {row['median_ms']:>10.1f} {row['min_ms']:>8.1f} "
                f"{row['cpu_median_ms']:>8.1f} {row['path_m']:>8.2f}"
            )
        print(f"load average {plan['load_average']:.2f} on {plan['cpus']} CPUs")
    if "control" in results:
        control = results["control"]
        print(
            f"RPP compute: median {control['compute_median_us']:.0f} us, "
            f"p99 {control['compute_p99_us']:.0f} us"
        )
    if "goals" in results:
        goals = results["goals"]
        print(
            f"{'goal':<24} {'state':<10} {'time s':>7} {'path m':>7} {'err m':>7} "
            f"{'yaw rad':>8} {'recov':>5}"
        )
        for row in goals["goals"]:
            g = row["goal"]
            print(
                f"({g[0]:.1f}, {g[1]:.1f}, {g[2]:+.2f}){'':<6} {row['state']:<10} "
                f"{row['time_s']:>7.1f} {row['path_m'] or 0:>7.2f} "
                f"{row['true_position_error_m']:>7.3f} {row['true_yaw_error_rad']:>8.3f} "
                f"{row['recoveries']:>5}"
            )
        loop = goals["loop"]
        print(
            f"control loop: {loop['rate_hz']:.1f} Hz (target {loop['target_hz']:.0f}), "
            f"tick CPU {loop['tick_cpu_ms_mean']:.2f} ms, wall {loop['tick_wall_ms_mean']:.2f}"
            f" ms (p99 {loop['tick_wall_ms_p99']:.2f}), "
            f"{loop['loop_cpu_percent_of_core']:.1f} % of a core"
        )
        print(
            f"final true position error: max {goals['max_true_position_error_m']:.3f} m, "
            f"mean {goals['mean_true_position_error_m']:.3f} m; "
            f"{goals['succeeded']}/{len(goals['goals'])} succeeded"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
