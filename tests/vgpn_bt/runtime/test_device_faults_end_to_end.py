"""Device faults end to end, with nothing lost (issue 14 item 7).

What ``vgpn sim SCENARIO --text`` builds (the builder's services and shipped tree, the real
driver on the simulator's fake firmware, which runs in a process of its own); a device fails
mid-goal and comes back. Each fault must end with the base stopped (judged on the fake's side:
it keeps executing the last command it received, as the Kobuki does), the right prompt said
once (or a log line when speech itself failed), and the runtime back to waiting for the wake
word, where a next command works.
"""

import logging
import shutil
import time

import py_trees
import pytest

from vgpn_bt.world.frames import Pose2D

from .conftest import (
    SCENARIOS,
    prompt,
    spoken,
    stands_still,
    tick_for,
    tick_until,
    waiting_for_wake_word,
)

BASE_FAULT = prompt("device_fault", device="base")
CAMERA_FAULT = prompt("device_fault", device="camera")


def drive(runtime, world, utterance: str) -> None:
    """Say ``utterance`` and tick until the base drives."""
    start = Pose2D(*world.true_pose())
    runtime.speech.say(utterance)
    tick_until(runtime, lambda: Pose2D(*world.true_pose()).distance_to(start) > 0.1
               and world.kobuki.moving, max_ticks=400, what=f"moving for {utterance!r}")


def next_command_works(runtime, world, utterance: str = "go forward 1 meter") -> None:
    """After a fault: the next command is carried out and the robot waits again."""
    faulted_goal = runtime.navigation.result.goal_id
    runtime.speech.say(utterance)
    tick_until(runtime, lambda: runtime.navigation.result.goal_id > faulted_goal
               and runtime.navigation.result.reason == "arrived", max_ticks=400, what="arrived")
    tick_until(runtime, lambda: waiting_for_wake_word(runtime), max_ticks=100,
               what="waiting for the wake word again")
    assert world.kobuki.commanded == (0, 0)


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
    next_command_works(runtime, world)


def break_speech(runtime) -> None:
    """Speech synthesis fails from now on: espeak-ng cannot write where the prompts go (a file
    stands where the speaker's folder was; the prompts cached there are gone too)."""
    folder = runtime.services.speaker.cache_dir
    shutil.rmtree(folder)
    folder.write_bytes(b"")


def mend_speech(runtime) -> None:
    folder = runtime.services.speaker.cache_dir
    folder.unlink()
    folder.mkdir()


def speech_failures(caplog) -> list[str]:
    """The log lines of leaves that failed on an error (a prompt that could not be said)."""
    return [record.getMessage() for record in caplog.records
            if record.name == "vgpn_bt.behaviours.workers" and record.levelno >= logging.WARNING]


@pytest.mark.timeout(180)
def test_speech_failing_while_the_robot_moves_stops_it_logs_why_and_waits(sim_runtime_for,
                                                                          caplog):
    world, runtime = sim_runtime_for(SCENARIOS / "move_forward.yaml")
    drive(runtime, world, "go forward 2 meters")
    start = Pose2D(*world.true_pose())
    break_speech(runtime)
    runtime.speech.say("turn left")  # answered "I am busy", which cannot be said
    tick_until(runtime, lambda: speech_failures(caplog), max_ticks=100, what="speech failed")
    tick_until(runtime, lambda: world.kobuki.commanded == (0, 0), max_ticks=40, what="zero")
    assert stands_still(world)
    assert Pose2D(*world.true_pose()).distance_to(start) < 1.5  # stopped, not carried on
    assert runtime.navigation.result.status == "canceled"
    tick_until(runtime, lambda: waiting_for_wake_word(runtime), max_ticks=100,
               what="waiting for the wake word")
    tick_for(runtime, 20)
    assert waiting_for_wake_word(runtime)
    assert runtime.services.mode.state == "ready"
    assert world.kobuki.commanded == (0, 0)
    assert spoken(runtime) == []
    failures = speech_failures(caplog)
    assert len(failures) == 1, failures  # one line says what failed; nothing else is tried
    assert "say_busy: NotADirectoryError" in failures[0]
    mend_speech(runtime)
    next_command_works(runtime, world)


@pytest.mark.timeout(180)
def test_speech_failing_on_arrival_logs_why_and_waits(sim_runtime_for, caplog):
    world, runtime = sim_runtime_for(SCENARIOS / "scene1_door.yaml")
    drive(runtime, world, "go to that door")
    break_speech(runtime)
    tick_until(runtime, lambda: speech_failures(caplog), max_ticks=600, what="speech failed")
    assert runtime.navigation.result.reason == "arrived"
    tick_until(runtime, lambda: waiting_for_wake_word(runtime), max_ticks=100,
               what="waiting for the wake word")
    tick_for(runtime, 20)
    assert waiting_for_wake_word(runtime)
    assert runtime.services.mode.state == "ready"
    assert world.kobuki.commanded == (0, 0)
    assert stands_still(world)
    assert spoken(runtime) == []
    failures = speech_failures(caplog)
    assert len(failures) == 1, failures  # not an apology for "not understood" on top
    assert "say_arrived: NotADirectoryError" in failures[0]
    mend_speech(runtime)
    next_command_works(runtime, world, "turn left")  # the door is in front


@pytest.mark.timeout(180)
def test_the_camera_unplugged_when_pointing_says_so_and_waits_until_it_is_back(sim_runtime_for):
    world, runtime = sim_runtime_for(SCENARIOS / "scene2_chair.yaml")
    start = world.true_pose()
    (turn,) = world.scenario.turns
    world.begin_turn(turn)  # the person points at chair 2
    runtime.speech.say("go to that chair")
    world.camera.disconnect(downtime_s=3.0)  # gone by the time the robot looks for the pointing
    tick_until(runtime, lambda: CAMERA_FAULT in spoken(runtime), max_ticks=200,
               what="the camera fault explained")
    tick_until(runtime, lambda: waiting_for_wake_word(runtime), max_ticks=100,
               what="waiting for the wake word")
    tick_for(runtime, 20)
    assert spoken(runtime) == [CAMERA_FAULT]  # the right prompt, once
    assert waiting_for_wake_word(runtime)
    assert world.kobuki.commanded == (0, 0)
    assert world.true_pose() == start  # the base never moved
    time.sleep(3.0)  # the camera is back
    runtime.speech.say("go to that chair")
    tick_until(runtime, lambda: "I have arrived." in spoken(runtime), max_ticks=800,
               what="arrived at the chair")
    assert py_trees.blackboard.Blackboard.storage["/target/target"].object_id == "chair_2"
