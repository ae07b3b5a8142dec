"""Tree overheads: loading the shipped tree files, and the cost of one tick of vgpn.xml while
idle (waiting for the wake word) and through a whole interaction ("go to the bed": parse,
decide, navigate, say), worker jobs excluded (they run off the tick).

    .venv/bin/python benchmarks/tree_tick.py [--json] [--repeats N]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import py_trees  # noqa: E402

from vgpn_bt import decision  # noqa: E402
from vgpn_bt.behaviours.loader import load_tree  # noqa: E402
from vgpn_bt.behaviours.nodes import build_registry  # noqa: E402
from vgpn_bt.language.parser import CommandParser  # noqa: E402
from vgpn_bt.testing import ScriptedNavigation, ScriptedSpeech, TreeHarness  # noqa: E402
from vgpn_bt.world.semantic_map import load_semantic_map  # noqa: E402

TREES = ROOT / "trees"
WORLD = ROOT / "vgpn_bt" / "sim" / "data" / "worlds" / "scene2.yaml"


def percentile(values: list[float], fraction: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(fraction * len(ordered)))]


def time_load(name: str, repeats: int) -> dict:
    samples = []
    for _ in range(repeats):
        py_trees.blackboard.Blackboard.clear()
        began = time.perf_counter()
        loaded = load_tree(TREES / name, build_registry())
        samples.append((time.perf_counter() - began) * 1000.0)
    return {"what": f"load {name}", "nodes": len(loaded.sources),
            "median_ms": statistics.median(samples), "p95_ms": percentile(samples, 0.95)}


def timed_ticks(harness: TreeHarness, count: int) -> list[float]:
    samples = []
    for _ in range(count):
        began = time.perf_counter()
        harness.tree.tick()
        samples.append((time.perf_counter() - began) * 1000.0)
        harness.executor.run_pending()
        if harness.navigation.status == "following":
            harness.navigation.succeed()
    return samples


def main() -> int:
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--json", action="store_true")
    options.add_argument("--repeats", type=int, default=50)
    args = options.parse_args()
    world = load_semantic_map(WORLD)
    parser = CommandParser(vocabulary=world.vocabulary())
    parser.parse("stop")
    rows = [time_load("vgpn.xml", args.repeats), time_load("pointing_only.xml", args.repeats)]

    idle = TreeHarness(TREES / "vgpn.xml", speech=ScriptedSpeech([]), parser=parser,
                       navigation=ScriptedNavigation(), decision=decision, semantic_map=world)
    samples = timed_ticks(idle, args.repeats * 10)
    rows.append({"what": "tick vgpn.xml, idle", "ticks": len(samples),
                 "median_ms": statistics.median(samples), "p95_ms": percentile(samples, 0.95)})
    idle.shutdown()

    samples = []
    ticks = []
    for _ in range(args.repeats):
        harness = TreeHarness(TREES / "vgpn.xml", speech=ScriptedSpeech(["go to the bed"]),
                              parser=parser, navigation=ScriptedNavigation(), decision=decision,
                              semantic_map=world)
        count = 0
        while harness.value("/interaction/done") is None and count < 100:
            samples += timed_ticks(harness, 1)
            count += 1
        ticks.append(count)
        harness.shutdown()
    rows.append({"what": "tick vgpn.xml, one interaction", "ticks": statistics.median(ticks),
                 "median_ms": statistics.median(samples), "p95_ms": percentile(samples, 0.95),
                 "max_ms": max(samples)})
    if args.json:
        print(json.dumps({"rows": rows}))
    else:
        print(f"{'what':<34} {'n':>7} {'median ms':>10} {'p95 ms':>8}")
        for row in rows:
            n = row.get("nodes", row.get("ticks"))
            print(f"{row['what']:<34} {n:>7} {row['median_ms']:>10.3f} {row['p95_ms']:>8.3f}")
        print("(n: nodes for a load, ticks for ticking; 20 Hz leaves 50 ms per tick)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
