"""Soak: many interactions in one process with faults injected while the robot moves (issue 14).

Run: ``.venv/bin/python benchmarks/soak.py [--interactions 500] [--audio] [--seed N] [--json]``

One scenario of N turns in scene 1 (mixed commands: go to the door, go there with a gesture,
turns, moves forward and back, words out of the grammar) runs through ``vgpn sim``'s runtime in
this one process: one runtime, one driver (in its own process, as always), one fake base. While
the base moves, a fault is injected at a random moment: noise on the receive line (1 s), the
stream paused (0.6 s), the USB cable pulled (0.8 s); and one interaction in ten begins with the
camera unplugged for 2 s (said once when it needed a frame, never twice). For every base fault it
checks, on the fake's side of the pty:

* **stopped**: a zero reached the base within 2 s of the fault (an unplugged base cannot be
  told anything: it drives on until the cable is back, as a real one does);
* **moves after the stop**: from that zero until the next interaction began, the true pose moved
  less than 1 cm (else counted; the safety back-off from a bumper the base met meanwhile -- an
  unplugged base drives on into a wall -- is counted apart);
* **announced**: that interaction said the ``device_fault`` prompt exactly once;

and over the whole run: log records with a traceback and exceptions that escaped a thread
(0 expected), and this process's RSS, thread count and open file descriptors at the end of each
interaction: the mean over the last tenth against the mean just after warm-up (the first tenth),
within +-5 % expected.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import random
import sys
import tempfile
import threading
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from vgpn_bt.runtime import simulation  # noqa: E402
from vgpn_bt.runtime.runner import blackboard_value  # noqa: E402
from vgpn_bt.sim.world import SimWorld  # noqa: E402

SCENE1 = ROOT / "vgpn_bt" / "sim" / "data" / "worlds" / "scene1.yaml"
#: (utterance, point_at): the mix, played in order, again and again.
COMMANDS = (
    ("go to that door", None),
    ("turn around", None),
    ("go forward 1 meter", None),
    ("go there", [3.0, 2.5]),
    ("turn 90 degrees left", None),
    ("move back 1 meter", None),
    ("what time is it", None),
    ("turn 90 degrees right", None),
)
FAULTS = ("noise", "pause", "unplug")
#: Chance that an interaction begins with the camera unplugged (for CAMERA_DOWNTIME_S).
CAMERA_DROP_CHANCE = 0.1
CAMERA_DOWNTIME_S = 2.0
MOVED_LIMIT_M = 0.01


def soak_scenario(turns: int, directory: Path) -> Path:
    doc = {
        "name": "soak", "world": str(SCENE1),
        "robot": {"pose": [1.0, 2.5, 0.0]}, "person": {"position": [3.5, 3.2]},
        "turns": [{"say": say, **({"point_at": point} if point else {})}
                  for say, point in (COMMANDS[i % len(COMMANDS)] for i in range(turns))],
    }  # fmt: skip
    path = directory / "soak.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return path


def process_resources() -> dict[str, float]:
    with open("/proc/self/status", encoding="ascii") as status:
        rss_kb = next(int(line.split()[1]) for line in status if line.startswith("VmRSS:"))
    return {"rss_mb": rss_kb / 1024.0, "threads": threading.active_count(),
            "fds": len(os.listdir("/proc/self/fd"))}


class TracebackCounter(logging.Handler):
    """Counts log records that carry a traceback, and the simulator's turns that timed out."""

    def __init__(self) -> None:
        super().__init__(level=logging.DEBUG)
        self.count = 0
        self.first: str | None = None
        self.timed_out = 0

    def emit(self, record: logging.LogRecord) -> None:
        if record.name == simulation.__name__ and "timed out" in record.getMessage():
            self.timed_out += 1
        # A child's traceback arrives as text in an ERROR record (drivers.child_process).
        forwarded = record.levelno >= logging.ERROR and "Traceback" in record.getMessage()
        if record.exc_info or forwarded:
            self.count += 1
            self.first = self.first or f"{record.name}: {record.getMessage()[:300]}"


class FaultInjector:
    """Injects faults while the base moves and judges each one (see the module's docstring)."""

    def __init__(self, world: SimWorld, rng: random.Random) -> None:
        self.world = world
        self.rng = rng
        self.faults: list[dict] = []
        self.camera_drops: list[dict] = []
        self.resources: list[dict[str, float]] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="fault-injector", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()

    def _interaction(self) -> int:
        return int(blackboard_value("/interaction/id", 0) or 0)

    def _run(self) -> None:
        kobuki = self.world.kobuki
        last_id = self._interaction()
        try:
            while not self._stop.wait(0.05):
                current = self._interaction()
                if current != last_id:
                    self.resources.append(process_resources())
                    last_id = current
                    if self.rng.random() < CAMERA_DROP_CHANCE:
                        self.camera_drops.append(self._drop_camera(current))
                        last_id = self._interaction()
                        continue
                if kobuki.moving and self.rng.random() < 0.1:  # ~a few tenths of a second in
                    self.faults.append(self._inject(self.rng.choice(FAULTS)))
                    last_id = self._interaction()
        except RuntimeError:  # the scenario ended and the fake with it
            pass

    def _drop_camera(self, interaction: int) -> dict:
        """Unplug the camera as an interaction begins: an interaction that needs a frame must
        say so once (device_fault) and not move; one that needs none goes on as if nothing."""
        self.world.camera.disconnect(downtime_s=CAMERA_DOWNTIME_S)
        prompt_keys: list[str] = []
        deadline = time.monotonic() + 60.0
        while self._interaction() == interaction and time.monotonic() < deadline:
            prompt_keys = list(blackboard_value("/interaction/prompt_keys", []) or [])
            if self._stop.wait(0.02):
                break
        return {"interaction": interaction, "prompts": prompt_keys,
                "announced": prompt_keys.count("device_fault")}

    def _inject(self, kind: str) -> dict:
        kobuki = self.world.kobuki
        interaction = self._interaction()
        started = time.monotonic()
        if kind == "noise":
            kobuki.stream_noise(True)
        elif kind == "pause":
            kobuki.pause_stream(0.6)
        else:
            kobuki.disconnect(downtime_s=0.8)
        stopped_at = None
        while time.monotonic() - started < 2.0:
            if kobuki.commanded == (0, 0):
                stopped_at = time.monotonic()
                break
            time.sleep(0.005)
        if kind == "noise":
            self._stop.wait(max(0.0, 1.0 - (time.monotonic() - started)))
            kobuki.stream_noise(False)
        stop_pose = kobuki.true_pose
        hazards_before = len(kobuki.hazard_log)
        track: list[tuple[float, tuple[float, float, float]]] = []
        prompt_keys: list[str] = []
        deadline = time.monotonic() + 60.0
        while self._interaction() == interaction and time.monotonic() < deadline:
            track.append((time.monotonic(), kobuki.true_pose))
            prompt_keys = list(blackboard_value("/interaction/prompt_keys", []) or [])
            if self._stop.wait(0.02):
                break
        # This thread shares the robot's interpreter and may notice the next interaction late:
        # only poses sampled before that interaction's recorded start count.
        next_started = float(blackboard_value("/interaction/started", math.inf) or math.inf)
        if self._interaction() == interaction:
            next_started = math.inf
        moved = max((math.dist(pose[:2], stop_pose[:2]) for stamp, pose in track
                     if stamp < next_started), default=0.0)
        # A bumper met meanwhile (an unplugged base drove on into a wall) is answered by the
        # safety back-off: a motion away from the hazard, counted apart.
        backed_off = any(bumper or cliff for _, bumper, cliff, _ in
                         kobuki.hazard_log[hazards_before:])
        return {
            "kind": kind,
            "interaction": interaction,
            "backed_off": backed_off,
            "prompts": prompt_keys,
            "stopped": stopped_at is not None,
            "stop_ms": None if stopped_at is None else round((stopped_at - started) * 1000, 1),
            "moved_after_stop_m": round(moved, 4),
            "announced": prompt_keys.count("device_fault"),
        }


def flat(samples: list[dict[str, float]], key: str) -> dict[str, float]:
    tenth = max(1, len(samples) // 10)
    early = [s[key] for s in samples[tenth:2 * tenth]] or [samples[0][key]]
    late = [s[key] for s in samples[-tenth:]]
    before, after = sum(early) / len(early), sum(late) / len(late)
    return {"after_warm_up": round(before, 1), "at_end": round(after, 1),
            "change_pct": round(100.0 * (after - before) / before, 1) if before else 0.0}


def run(interactions: int, *, audio: bool, seed: int, out_dir: Path | None = None) -> dict:
    rng = random.Random(seed)
    tracebacks = TracebackCounter()
    logging.getLogger().addHandler(tracebacks)
    escaped: list[str] = []
    previous_hook = threading.excepthook
    threading.excepthook = lambda args: escaped.append(f"{args.thread.name}: {args.exc_value!r}")
    injectors: list[FaultInjector] = []
    original = SimWorld.from_scenario

    def with_injector(*args, **kwargs) -> SimWorld:
        world = original(*args, **kwargs)
        injector = FaultInjector(world, rng)
        injectors.append(injector)
        injector.start()
        return world

    SimWorld.from_scenario = with_injector
    started = time.monotonic()
    try:
        with tempfile.TemporaryDirectory() as directory:
            result = simulation.run_scenario(soak_scenario(interactions, Path(directory)),
                                             text=not audio, estimator="oracle",
                                             out_dir=out_dir)
    finally:
        SimWorld.from_scenario = original
        for injector in injectors:
            injector.stop()
        threading.excepthook = previous_hook
        logging.getLogger().removeHandler(tracebacks)
    faults = [fault for injector in injectors for fault in injector.faults]
    samples = [sample for injector in injectors for sample in injector.resources]
    return {
        "interactions": len(result["interactions"]),
        "audio": audio,
        "minutes": round((time.monotonic() - started) / 60.0, 1),
        "faults": {kind: sum(f["kind"] == kind for f in faults) for kind in FAULTS},
        "not_stopped": sum(not f["stopped"] for f in faults),
        "moves_after_stop": sum(f["moved_after_stop_m"] >= MOVED_LIMIT_M and not f["backed_off"]
                                for f in faults),
        "backed_off_from_a_bump": sum(f["backed_off"] for f in faults),
        "announced_once": sum(f["announced"] == 1 for f in faults),
        "announced_never": sum(f["announced"] == 0 for f in faults),
        "announced_more": sum(f["announced"] > 1 for f in faults),
        "camera_drops": len(drops := [d for i in injectors for d in i.camera_drops]),
        "camera_drops_announced_once": sum(d["announced"] == 1 for d in drops),
        "camera_drops_announced_more": sum(d["announced"] > 1 for d in drops),
        "stop_ms_max": {kind: max((f["stop_ms"] for f in faults
                                   if f["kind"] == kind and f["stop_ms"] is not None),
                                  default=None) for kind in FAULTS},
        "turns_timed_out": tracebacks.timed_out,
        "tracebacks": tracebacks.count,
        "first_traceback": tracebacks.first,
        "escaped_exceptions": escaped,
        "rss_mb": flat(samples, "rss_mb") if samples else None,
        "threads": flat(samples, "threads") if samples else None,
        "fds": flat(samples, "fds") if samples else None,
        "unannounced": [f for f in faults if f["announced"] != 1][:10],
        "moved": [f for f in faults if f["moved_after_stop_m"] >= MOVED_LIMIT_M][:10],
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--interactions", type=int, default=500)
    parser.add_argument("--audio", action="store_true", help="the user's voice (slower)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", type=Path, help="vgpn sim's output folder (log, ticks, plots)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    # A turn the robot never answers is a finding, not a reason to wait two minutes.
    simulation.TURN_TIMEOUT_S = 30.0
    report = run(args.interactions, audio=args.audio, seed=args.seed, out_dir=args.out)
    if args.json:
        print(json.dumps(report))
    else:
        for key, value in report.items():
            print(f"{key:>20}: {value}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
