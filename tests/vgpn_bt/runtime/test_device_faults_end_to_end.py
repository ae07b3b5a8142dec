"""Device faults end to end, with nothing lost (issue 14 item 7).

What ``vgpn sim SCENARIO --text`` builds (the builder's services and shipped tree, the real
driver on the simulator's fake firmware, which runs in a process of its own); a device fails
mid-goal and comes back. Each fault must end with the base stopped (judged on the fake's side:
it keeps executing the last command it received, as the Kobuki does), the right prompt said
once (or a log line when speech itself failed), and the runtime back to waiting for the wake
word, where a next command works.
"""

import time

import py_trees
import pytest

from vgpn_bt.world.frames import Pose2D

from .conftest import ROOT

SCENARIOS = ROOT / "vgpn_bt" / "sim" / "data" / "scenarios"
BASE_FAULT = "Sorry, my base is not working. I have stopped."
S = py_trees.common.Status


def tick_until(runtime, condition, *, max_ticks: int, what: str) -> None:
    """Tick at about 20 Hz until ``condition()``; fails (no timing assertion) if never."""
    for _ in range(max_ticks):
        runtime.runner.tick()
        if condition():
            return
        time.sleep(0.05)
    raise AssertionError(f"not {what} after {max_ticks} ticks (said {spoken(runtime)})")


def tick_for(runtime, ticks: int) -> None:
    for _ in range(ticks):
        runtime.runner.tick()
        time.sleep(0.05)


def status(runtime, name: str) -> S:
    """The status of the tree node at path ``name`` (e.g. ``interaction/wait_for_wake_word``)."""
    return next(node.status for node in runtime.runner.tree.root.iterate() if node.name == name)


def waiting_for_wake_word(runtime) -> bool:
    return status(runtime, "interaction/wait_for_wake_word") == S.RUNNING


def spoken(runtime) -> list[str]:
    """Everything the robot said since it started."""
    return [utterance.text for utterance in runtime.services.speaker.history]


def stands_still(world, seconds: float = 0.4) -> bool:
    before = world.true_pose()
    time.sleep(seconds)
    return world.true_pose() == before


def drive(runtime, world, utterance: str) -> None:
    """Say ``utterance`` and tick until the base drives."""
    start = Pose2D(*world.true_pose())
    runtime.speech.say(utterance)
    tick_until(runtime, lambda: Pose2D(*world.true_pose()).distance_to(start) > 0.1
               and world.kobuki.moving, max_ticks=400, what=f"moving for {utterance!r}")


def unplug(world, runtime) -> None:
    """The cable pulled for 2 s (the fake's pty closed, then a fresh one behind the same path);
    the base drives on blind meanwhile, as the Kobuki does."""
    base = runtime.services.base
    world.kobuki.disconnect(downtime_s=2.0)
    tick_until(runtime, lambda: base.connection.state != "streaming", max_ticks=40,
               what="the port lost")
    tick_until(runtime, lambda: not runtime.navigation.lifecycle.running, max_ticks=100,
               what="the goal ended")
    tick_until(runtime, lambda: base.connection.state == "streaming", max_ticks=200,
               what="streaming again")


def noise(world, runtime) -> None:
    """The receive line fills with noise (the link goes stale; commands still arrive), then
    clears."""
    base = runtime.services.base
    world.kobuki.stream_noise(True)
    tick_until(runtime, lambda: base.connection.state == "stale", max_ticks=40, what="stale")
    tick_until(runtime, lambda: not runtime.navigation.lifecycle.running, max_ticks=100,
               what="the goal ended")
    tick_for(runtime, 20)
    world.kobuki.stream_noise(False)
    tick_until(runtime, lambda: base.connection.state == "streaming", max_ticks=100,
               what="streaming again")


@pytest.mark.timeout(180)
@pytest.mark.parametrize("fault", [unplug, noise])
@pytest.mark.parametrize(("scenario", "utterance"), [
    ("move_forward", "go forward 2 meters"),
    ("scene1_door", "go to that door"),
])
def test_the_base_lost_mid_goal_stops_it_says_so_once_and_recovers(
        sim_runtime_for, scenario, utterance, fault):
    world, runtime = sim_runtime_for(SCENARIOS / f"{scenario}.yaml")
    drive(runtime, world, utterance)
    fault(world, runtime)
    tick_until(runtime, lambda: world.kobuki.commanded == (0, 0), max_ticks=40, what="zero")
    assert stands_still(world)
    tick_until(runtime, lambda: waiting_for_wake_word(runtime), max_ticks=200,
               what="waiting for the wake word")
    tick_for(runtime, 20)  # nothing resumes, nothing more is said
    assert world.kobuki.commanded == (0, 0)
    assert stands_still(world)
    assert spoken(runtime) == [BASE_FAULT]  # the right prompt, once
    assert waiting_for_wake_word(runtime)
    assert runtime.services.mode.state == "ready"
    # a next command works
    faulted_goal = runtime.navigation.result.goal_id
    drive(runtime, world, "go forward 1 meter")
    tick_until(runtime, lambda: runtime.navigation.result.goal_id > faulted_goal
               and runtime.navigation.result.reason == "arrived", max_ticks=400, what="arrived")
    tick_until(runtime, lambda: waiting_for_wake_word(runtime), max_ticks=100,
               what="waiting for the wake word again")
    assert world.kobuki.commanded == (0, 0)
