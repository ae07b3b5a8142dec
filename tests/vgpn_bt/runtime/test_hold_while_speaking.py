"""A robot that cannot hear "stop" does not move: the builder wires the speaker to the navigation,
so the "busy" prompt said during a relative motion holds the base still (the listener is paused
then) and the motion goes on after it. The shipped tree, the real builder, the real driver on the
simulator's fake firmware, the real speaker synthesising to WAV (no sound device: not played)."""

import threading
import time

import py_trees
import pytest

from vgpn_bt.runtime.assembly import (
    SPEAKING,
)
from vgpn_bt.world.frames import Pose2D

from .conftest import ROOT, tick_until

SCENARIO = ROOT / "vgpn_bt" / "sim" / "data" / "scenarios" / "move_forward.yaml"
#: How long the test's own listener keeps the robot "speaking" (the simulator's prompt is not
#: played, so it takes no time of its own).
SPEAKING_S = 1.0


@pytest.fixture
def sim_runtime(sim_runtime_for):
    """What ``vgpn sim move_forward.yaml --text`` builds, not yet ticked."""
    return sim_runtime_for(SCENARIO)


class SpeakingRecorder:
    """A speaking listener added after the builder's: what the navigation is at each edge, and
    how far the base moves while the robot speaks (it stays "speaking" for ``SPEAKING_S``)."""

    def __init__(self, world, navigation) -> None:
        self.world = world
        self.navigation = navigation
        self.edges: list[tuple[bool, tuple[str, ...], str]] = []
        self.moved_while_speaking: list[float] = []
        self.done = threading.Event()

    def __call__(self, speaking: bool) -> None:
        self.edges.append((speaking, self.navigation.held, self.navigation.status))
        if not speaking:
            self.done.set()
            return
        deadline = time.monotonic() + 3.0
        while self.world.kobuki.moving and time.monotonic() < deadline:
            time.sleep(0.02)
        before = Pose2D(*self.world.true_pose())
        time.sleep(SPEAKING_S)
        self.moved_while_speaking.append(Pose2D(*self.world.true_pose()).distance_to(before))


@pytest.mark.timeout(120)
def test_the_busy_prompt_during_a_motion_holds_the_base_and_the_motion_goes_on(sim_runtime):
    world, runtime = sim_runtime
    navigation = runtime.navigation
    recorder = SpeakingRecorder(world, navigation)
    runtime.services.speaker.add_speaking_listener(recorder)
    start = Pose2D(*world.true_pose())
    board = py_trees.blackboard.Blackboard.storage

    runtime.speech.say("go forward 1 meter")
    tick_until(runtime, lambda: Pose2D(*world.true_pose()).distance_to(start) > 0.15,
               max_ticks=200, what="moving")
    goal_id = navigation.goal_id
    runtime.speech.say("turn left")  # another command while moving: answered "busy"
    tick_until(runtime, recorder.done.is_set, max_ticks=200, what="done speaking")
    tick_until(runtime, lambda: (board.get("/interaction/done") or 0) >= 1,
               max_ticks=400, what="the interaction done")

    assert recorder.edges == [(True, (SPEAKING,), "following"), (False, (), "following")]
    assert recorder.moved_while_speaking[0] < 0.005
    assert board["/interaction/prompt_keys"] == ["busy"]  # a relative motion ends silently
    result = navigation.result_of(goal_id)
    assert (result.kind, result.status, result.reason) == ("move_by", "succeeded", "arrived")
    assert result.held_s >= SPEAKING_S
    assert Pose2D(*world.true_pose()).distance_to(start) == pytest.approx(1.0, abs=0.05)
    spoken = runtime.services.speaker.history
    assert [s.played for s in spoken] == [False] * len(spoken) and spoken[0].wav.exists()

