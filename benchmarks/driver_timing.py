"""The Kobuki driver's timing under the load of whole interactions (issue 14, item 6).

Run: ``.venv/bin/python benchmarks/driver_timing.py [--interactions N] [--estimator NAME]
[--text] [--json]``

The bundled scenarios are played in turn, with audio (the user's voice synthesised and heard by
the real wake-word and STT path) and the pose network (``--estimator``, default the real
``openpose-mobilenet``; ``oracle`` for the renderer's keypoints), until N interactions have run.
The fake base and the driver run as in ``vgpn sim`` (each in a process of its own;
``--in-process`` puts the driver back in the robot's process, as before issue 14). Measured:

* **frame gaps**: host time between the driver's handling of consecutive feedback frames (the
  base streams every 20 ms): p50, p99, p99.9, max;
* **stale**: how often the link was called stale (the fake never stops streaming here, so every
  one is false);
* **hazard -> zero**: while the base moves, a bumper is pressed at random moments (for 0.3 s);
  from the fake writing the first frame with the bit set to the fake reading the first zero
  command afterwards (CLOCK_MONOTONIC is system-wide): p50, p99, p99.9, max.

Targets (issue 14): no false stale in 100 interactions; hazard -> zero <= 20 ms at p99.9.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import random
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from drivers.kobuki.driver import KobukiDriver  # noqa: E402
from drivers.kobuki.events import ConnectionEvent  # noqa: E402
from drivers.kobuki.timing import combine  # noqa: E402
from vgpn_bt.runtime import simulation  # noqa: E402
from vgpn_bt.sim import bundled_scenarios  # noqa: E402
from vgpn_bt.sim.world import SimWorld  # noqa: E402

HAZARD_HOLD_S = 0.3


def percentiles(values: list[float]) -> dict[str, float]:
    if not values:
        return {"n": 0}
    ordered = sorted(values)

    def at(q: float) -> float:
        return round(ordered[min(len(ordered) - 1, int(q * (len(ordered) - 1) + 0.5))], 2)

    return {"n": len(ordered), "p50": at(0.5), "p99": at(0.99), "p99.9": at(0.999),
            "max": round(ordered[-1], 2)}


class StaleCounter:
    """Counts the link's changes to ``stale`` (a driver listener)."""

    def __init__(self) -> None:
        self.count = 0

    def __call__(self, event: object) -> None:
        if isinstance(event, ConnectionEvent) and event.state == "stale":
            self.count += 1


class BumperPresser:
    """Presses the fake's bumper at random moments while the base moves."""

    def __init__(self, world: SimWorld, rng: random.Random) -> None:
        self.world = world
        self.rng = rng
        self.latencies: list[float] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="bumper-presser", daemon=True)

    def __enter__(self) -> BumperPresser:
        self.world.kobuki.log_commands = True
        self._thread.start()
        return self

    def __exit__(self, *exc_info) -> None:
        self._stop.set()
        self._thread.join()

    def _run(self) -> None:
        kobuki = self.world.kobuki
        with contextlib.suppress(RuntimeError):  # the scenario ended and the fake with it
            while not self._stop.wait(self.rng.uniform(1.0, 3.0)):
                if not kobuki.moving:
                    continue
                kobuki.set_bumper(0b010)
                self._stop.wait(HAZARD_HOLD_S)
                kobuki.set_bumper(0)
                self._measure(kobuki)

    def _measure(self, kobuki) -> None:
        """The latest press: first frame with the bit set -> first zero command read after."""
        pressed = [sent for sent, bumper, _, _ in kobuki.hazard_log if bumper]
        if not pressed:
            return
        zeros = [arrival for arrival, command in kobuki.command_log
                 if command.speed == 0 and arrival >= pressed[-1]]
        if zeros:
            self.latencies.append((zeros[0] - pressed[-1]) * 1000.0)


def _run_into(result: dict, path: Path, **options) -> None:
    result.update(simulation.run_scenario(path, **options))


def run(interactions: int, *, estimator: str, text: bool, in_process: bool,
        seed: int = 1) -> dict:
    rng = random.Random(seed)
    timings: list[dict] = []
    stale = StaleCounter()
    latencies: list[float] = []
    worlds: list[SimWorld] = []
    original_start_base, original_from_scenario = simulation.start_base, SimWorld.from_scenario

    def start_measured_base(port: str, **kwargs):
        if in_process:
            base = KobukiDriver(port).start()
            base.wait_until_streaming(timeout=10.0)
            base.reset_odometry()
        else:
            base = original_start_base(port, **kwargs)
        base.add_listener(stale)
        stop = base.stop

        def record_then_stop() -> None:
            timings.append(base.frame_timing())
            stop()

        base.stop = record_then_stop
        return base

    def capture_world(*args, **kwargs) -> SimWorld:
        world = original_from_scenario(*args, **kwargs)
        worlds.append(world)
        return world

    done = 0
    scenarios = sorted(bundled_scenarios())
    simulation.start_base = start_measured_base
    SimWorld.from_scenario = capture_world
    try:
        while done < interactions:
            for path in scenarios:
                if done >= interactions:
                    break
                presser: BumperPresser | None = None
                result: dict = {}
                thread = threading.Thread(target=_run_into, args=(result, path),
                                          kwargs={"text": text, "estimator": estimator})
                thread.start()
                while not worlds and thread.is_alive():
                    time.sleep(0.01)
                with contextlib.ExitStack() as stack:
                    if worlds:
                        presser = stack.enter_context(BumperPresser(worlds[-1], rng))
                    thread.join()
                if presser is not None:
                    latencies += presser.latencies
                worlds.clear()
                done += len(result.get("interactions", []))
    finally:
        simulation.start_base = original_start_base
        SimWorld.from_scenario = original_from_scenario
    gaps = combine(timings)
    del gaps["bins"]
    return {
        "interactions": done,
        "estimator": estimator,
        "audio": not text,
        "driver": "in the robot's process" if in_process else "in a process of its own",
        "frame_gap_ms": gaps,
        "false_stale": stale.count,
        "hazard_to_zero_ms": percentiles(latencies),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--interactions", type=int, default=20)
    parser.add_argument("--estimator", default="openpose-mobilenet")
    parser.add_argument("--text", action="store_true", help="no audio (lighter load)")
    parser.add_argument("--in-process", action="store_true",
                        help="the driver in the robot's process (the old arrangement)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    report = run(args.interactions, estimator=args.estimator, text=args.text,
                 in_process=args.in_process)
    if args.json:
        print(json.dumps(report))
    else:
        for key, value in report.items():
            print(f"{key:>20}: {value}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
