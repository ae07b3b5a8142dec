"""Simulator cost: RGB-D render time per frame, true-keypoint time, WAV synthesis time.

Run: ``.venv/bin/python benchmarks/sim_bench.py [--json] [--frames N]``

For every bundled scenario (its room, furniture, walls and person, posed for its first turn) it
times :meth:`SimCamera.grab` (one 640x480 colour + depth render) with the base moving (a new pose
every frame: everything is drawn), with the base still while the person changes pose (the room
is reused, the person drawn), and with nothing changed (the last images are copied); and
:meth:`SimCamera.true_people`; then the first synthesis of one utterance (flite) and a cached
one. The target (issue 8): a frame well under ~100 ms on a 2-core CPU.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time

from vgpn_bt.sim import bundled_scenarios
from vgpn_bt.sim.scenario import load_scenario
from vgpn_bt.sim.user import SimUser
from vgpn_bt.sim.world import SimWorld

TARGET_MS = 100.0


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(q * (len(ordered) - 1))))]


def bench_scenario(path, frames: int) -> dict:
    scenario = load_scenario(path)
    world = SimWorld.from_scenario(scenario, start=False)
    world.begin_turn(scenario.turns[0])
    x, y, theta = scenario.robot_pose
    pose = [x, y, theta]
    world.camera.base_pose = lambda: tuple(pose)
    world.camera.grab()  # warm: builds the per-pixel ray table
    moving, posed, still, people = [], [], [], []
    for i in range(frames):
        pose[2] = theta + 0.002 * (i + 1)  # a new pose: the whole scene is drawn
        start = time.perf_counter()
        world.camera.grab()
        moving.append((time.perf_counter() - start) * 1000.0)
        if world.person is not None:  # the same camera pose, the person moves: redrawn
            world.person.point_at((x + 1.0 + 0.01 * i, y - 1.0))
        start = time.perf_counter()
        world.camera.grab()
        posed.append((time.perf_counter() - start) * 1000.0)
        start = time.perf_counter()
        world.camera.grab()  # nothing changed: the last images again
        still.append((time.perf_counter() - start) * 1000.0)
        start = time.perf_counter()
        world.camera.true_people()
        people.append((time.perf_counter() - start) * 1000.0)
    return {
        "scenario": scenario.name,
        "boxes": len(world.renderer.boxes),
        "capsules": sum(len(p.capsules()) for p in world.renderer.people),
        "render_ms_median": statistics.median(moving),
        "render_ms_p95": percentile(moving, 0.95),
        "person_render_ms_median": statistics.median(posed),
        "still_render_ms_median": statistics.median(still),
        "true_people_ms_median": statistics.median(people),
    }


def bench_user() -> dict:
    with tempfile.TemporaryDirectory() as cache:
        user = SimUser(cache_dir=cache)
        start = time.perf_counter()
        user.synthesize("go to that chair")
        first = (time.perf_counter() - start) * 1000.0
        start = time.perf_counter()
        user.synthesize("go to that chair")
        cached = (time.perf_counter() - start) * 1000.0
    return {"synthesize_first_ms": first, "synthesize_cached_ms": cached}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="one JSON object on stdout")
    parser.add_argument("--frames", type=int, default=20, help="frames per scenario")
    args = parser.parse_args()
    rows = [bench_scenario(path, args.frames) for path in bundled_scenarios()]
    user = bench_user()
    medians = [r["render_ms_median"] for r in rows]
    result = {
        "cpus": os.cpu_count(),
        "load_average": os.getloadavg()[0],
        "frames_per_scenario": args.frames,
        "scenarios": rows,
        "render_ms_median_overall": statistics.median(medians),
        "target_ms": TARGET_MS,
        **user,
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"{'scenario':16s} {'boxes':>5s} {'caps':>4s} {'moving med':>10s} {'p95':>7s} "
          f"{'person med':>10s} {'same med':>8s} {'people':>7s}")
    for r in rows:
        print(f"{r['scenario']:16s} {r['boxes']:5d} {r['capsules']:4d} "
              f"{r['render_ms_median']:8.1f}ms {r['render_ms_p95']:5.1f}ms "
              f"{r['person_render_ms_median']:8.1f}ms {r['still_render_ms_median']:6.1f}ms "
              f"{r['true_people_ms_median']:5.2f}ms")
    print(f"moving render, median over scenarios: {result['render_ms_median_overall']:.1f} ms "
          f"(target < {TARGET_MS:.0f} ms; {result['cpus']} CPUs, "
          f"load {result['load_average']:.1f})")
    print(f"synthesize 'hey robot, go to that chair': first {user['synthesize_first_ms']:.0f} ms, "
          f"cached {user['synthesize_cached_ms']:.2f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
