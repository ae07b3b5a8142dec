"""Every leaf, tick by tick, in a minimal tree built from XML."""

import math
import threading

import py_trees
import pytest

from drivers.kobuki.events import BumperEvent, CliffEvent, WheelDropEvent
from vgpn_bt import decision
from vgpn_bt.language.instruction import Instruction
from vgpn_bt.speech.recognizer import Transcript
from vgpn_bt.testing import PointingScene, ScriptedSpeech
from vgpn_bt.world.frames import Pose2D

S = py_trees.common.Status


def test_wait_for_wake_word_runs_until_heard_and_sets_the_mode(leaf_tree):
    speech = ScriptedSpeech([])
    harness = leaf_tree('<WaitForWakeWord name="wake"/>', speech=speech)
    harness.tick(3)
    assert harness.statuses("wake") == [S.RUNNING] * 3
    assert harness.value("/speech/woke") is False
    speech.say("go forward")
    harness.tick()  # the job completes after this tick
    harness.tick()
    assert harness.status("wake") == S.SUCCESS
    assert harness.value("/speech/woke") is True
    assert harness.mode == "interacting"


def test_listen_for_command_writes_transcript_or_not_understood(leaf_tree):
    harness = leaf_tree('<Sequence name="s"><WaitForWakeWord name="wake"/>'
                        '<ListenForCommand name="listen"/></Sequence>',
                        speech=ScriptedSpeech(["go forward", None], stt_ms=12.5))
    harness.tick_until("listen", S.SUCCESS, max_ticks=5)
    assert harness.value("/speech/transcript") == "go forward"
    assert harness.value("/speech/stt_ms") == 12.5
    harness.tick_until("listen", S.FAILURE, max_ticks=5)
    assert harness.value("/speech/transcript") == ""
    assert harness.value("/interaction/failure") == "not_understood"


class RaisingSpeech:
    def wait_for_wake(self, cancel):
        return True

    def listen(self, cancel):
        raise OSError("microphone unplugged")


def test_listen_failure_from_the_device_is_not_understood_not_a_crash(leaf_tree):
    harness = leaf_tree('<ListenForCommand name="listen"/>', speech=RaisingSpeech())
    harness.tick(2)
    assert harness.status("listen") == S.FAILURE
    assert "microphone unplugged" in harness.node("listen").feedback_message
    assert harness.value("/interaction/failure") == "not_understood"


def test_parse_command_uses_the_real_parser(leaf_tree, scene2):
    from vgpn_bt.language.parser import CommandParser

    parser = CommandParser(vocabulary=scene2.vocabulary())
    harness = leaf_tree('<ParseCommand name="parse"/>', parser=parser)
    for text, canonical, reason in (
        ("go to that black chair", "goto(chair, black, that)", None),
        ("turn 90 degrees left", "turn(left, 90, degree)", None),
        ("go to the giraffe", None, "no_such_object"),
        ("what a lovely day", None, "not_understood"),
    ):
        harness.set("/speech/transcript", text)
        harness.set("/interaction/failure", None)
        harness.tick(2)
        assert harness.value("/command/canonical") == canonical
        assert harness.value("/interaction/failure") == reason
        assert harness.value("/command/parse_ms") >= 0.0
        assert harness.status("parse") == (S.SUCCESS if canonical else S.FAILURE)
    assert harness.value("/interaction/failure_fields") == {}
    harness.set("/speech/transcript", "go to the giraffe")
    harness.tick(2)
    assert harness.value("/interaction/failure_fields") == {"object": "giraffe"}


@pytest.mark.parametrize(("instruction", "needed"), [
    (Instruction(action="goto", object="chair", demonstrative="that"), True),
    (Instruction(action="goto", object="bed", demonstrative="that"), False),
    (Instruction(action="goto", demonstrative="there"), True),
    (Instruction(action="move", direction="forward"), False),
])
def test_pointing_needed_follows_the_decision(leaf_tree, scene2, instruction, needed):
    harness = leaf_tree('<PointingNeeded name="needed"/>', decision=decision,
                        semantic_map=scene2)
    harness.set("/command/instruction", instruction)
    harness.tick()
    assert harness.status("needed") == (S.SUCCESS if needed else S.FAILURE)
    assert harness.value("/pointing/needed") is needed


def test_is_action_and_transcript_is(leaf_tree):
    harness = leaf_tree('<Sequence name="s"><IsAction name="is_turn" action="turn"/>'
                        '<TranscriptIs name="yes" words="yes|yes please"/></Sequence>')
    harness.set("/command/instruction", Instruction(action="turn", direction="left"))
    harness.set("/speech/transcript", "Yes  please")
    harness.tick()
    assert harness.status("s") == S.SUCCESS
    harness.set("/speech/transcript", "no")
    harness.tick()
    assert harness.status("yes") == S.FAILURE
    harness.set("/command/instruction", None)
    harness.tick()
    assert harness.status("is_turn") == S.FAILURE


def test_say_formats_the_failure_fields_and_records_prompts(leaf_tree, prompts):
    harness = leaf_tree('<Sequence name="s"><Say name="say" prompt="no_such_object"/>'
                        '<SayFailure name="say_failure"/></Sequence>')
    harness.set("/interaction/failure", "where_pointing")
    harness.set("/interaction/failure_fields", {"object": "giraffe"})
    harness.tick(3)
    assert harness.status("s") == S.SUCCESS
    assert harness.speaker.spoken == [prompts.text("no_such_object", object="giraffe"),
                                      prompts.text("where_pointing")]
    assert "giraffe" in harness.speaker.spoken[0]
    assert harness.value("/interaction/prompt_keys") == ["no_such_object", "where_pointing"]
    assert harness.value("/interaction/prompts") == harness.speaker.spoken


def test_say_failure_with_an_unknown_reason_still_says_something(leaf_tree):
    harness = leaf_tree('<SayFailure name="say_failure"/>')
    harness.set("/interaction/failure", "no_such_prompt_key")
    harness.tick(2)
    assert harness.speaker.spoken == ["Sorry, something went wrong."]


def test_begin_clears_the_previous_interaction_and_end_marks_it(leaf_tree):
    harness = leaf_tree('<Sequence name="s"><BeginInteraction name="begin"/>'
                        '<EndInteraction name="end"/></Sequence>')
    harness.set("/command/canonical", "goto(door)")
    harness.set("/interaction/failure", "unreachable")
    harness.tick()
    assert harness.value("/command/canonical") is None
    assert harness.value("/interaction/failure") is None
    assert harness.value("/interaction/id") == 1
    assert harness.value("/interaction/done") == 1
    harness.tick()
    assert harness.value("/interaction/id") == 2
    assert harness.value("/interaction/prompts") == []


def test_failure_is_and_set_failure(leaf_tree):
    harness = leaf_tree('<Sequence name="s"><SetFailure name="set" reason="unreachable"/>'
                        '<FailureIs name="is" reason="unreachable"/>'
                        '<FailureIs name="is_not" reason="cant_see_you"/></Sequence>')
    harness.tick()
    assert harness.status("is") == S.SUCCESS
    assert harness.status("is_not") == S.FAILURE


def test_capture_frame_and_estimate_pointing_with_the_rendered_person(leaf_tree, scene2):
    scene = PointingScene(scene2, robot_pose=(0.8, 3.2, 0.35), person=(3.0, 4.3))
    scene.point_at((2.0, 2.5))
    harness = leaf_tree('<Sequence name="s"><CaptureFrame name="capture"/>'
                        '<EstimatePointing name="estimate"/></Sequence>', **scene.services())
    harness.tick()
    assert harness.status("capture") == S.RUNNING
    harness.tick()
    assert harness.status("capture") == S.SUCCESS
    assert harness.value("/perception/frame").depth_mm.shape == (480, 640)
    assert harness.value("/perception/T_map_camera").shape == (4, 4)
    assert harness.status("estimate") == S.RUNNING
    harness.tick()
    assert harness.status("s") == S.SUCCESS
    point = harness.value("/pointing/floor_point")
    assert math.dist(point, (2.0, 2.5)) < 0.25
    assert harness.value("/pointing/used") is True
    assert len(harness.value("/perception/people")) == 1


class DeadCamera:
    T_base_camera = None

    def grab(self, timeout_s=1.0):
        raise TimeoutError(f"no frame within {timeout_s} s")


def test_capture_frame_failure_names_it(leaf_tree):
    harness = leaf_tree('<CaptureFrame name="capture" timeout="0.2"/>', camera=DeadCamera())
    harness.tick(2)
    assert harness.status("capture") == S.FAILURE
    assert "no frame within 0.2 s" in harness.node("capture").feedback_message
    assert harness.value("/interaction/failure") == "device_fault"
    assert harness.value("/interaction/failure_fields") == {"device": "camera"}


def test_decide_target_floor_point_source_ignores_the_words(leaf_tree, scene2):
    class Pointing:
        floor_point = (2.0, 2.0)
        ray_origin = (3.0, 4.3, 1.6)
        ray_direction = (-0.4, -0.9, -0.6)

    harness = leaf_tree('<DecideTarget name="decide" source="floor_point"/>',
                        decision=decision, semantic_map=scene2)
    harness.set("/command/instruction", Instruction(action="goto", object="bed"))
    harness.set("/pointing/result", Pointing())
    harness.tick(2)
    target = harness.value("/target/target")
    assert target.kind == "point" and (target.x, target.y) == (2.0, 2.0)
    assert isinstance(harness.value("/target/goal"), Pose2D)


def test_decide_target_failures_carry_their_prompt(leaf_tree, scene2):
    harness = leaf_tree('<DecideTarget name="decide"/>', decision=decision, semantic_map=scene2)
    harness.set("/command/instruction", Instruction(action="goto", object="chair"))
    harness.tick(2)
    assert harness.status("decide") == S.FAILURE
    assert harness.value("/interaction/failure") in ("ambiguous", "where_pointing")


def test_navigate_sends_watches_and_cancels_on_preemption(leaf_tree):
    harness = leaf_tree('<Navigate name="go"/>')
    harness.set("/target/goal", Pose2D(1.0, 2.0, 0.0))
    harness.tick(2)
    assert harness.status("go") == S.RUNNING
    assert harness.navigation.goals == [("goal", Pose2D(1.0, 2.0, 0.0))]
    assert harness.value("/navigation/status") == "following"
    harness.tree.root.stop(S.INVALID)  # what a higher priority does
    assert harness.navigation.cancels == 1
    assert harness.mode == "interacting"


def test_navigate_without_goal_fails_unreachable(leaf_tree):
    harness = leaf_tree('<Navigate name="go"/>')
    harness.tick()
    assert harness.status("go") == S.FAILURE
    assert harness.value("/interaction/failure") == "unreachable"
    assert harness.navigation.goals == []


@pytest.mark.parametrize(("reason", "prompt"), [
    ("no_path", "unreachable"), ("bumped", "bumped"), ("no_progress", "unreachable"),
    ("cliff", "cliff"), ("wheel_drop", "wheel_drop"), ("no_odometry", "device_fault"),
])
def test_navigate_failure_reasons(leaf_tree, reason, prompt):
    harness = leaf_tree('<Sequence name="s"><Navigate name="go"/>'
                        '<AlwaysSuccess name="after"/></Sequence>')
    harness.set("/target/goal", Pose2D(1.0, 2.0, 0.0))
    harness.tick()
    harness.navigation.abort(reason)
    harness.tick()
    assert harness.status("go") == S.FAILURE
    assert harness.value("/navigation/result") == reason
    assert harness.value("/interaction/failure") == prompt
    if prompt == "device_fault":  # its prompt names the device
        assert harness.value("/interaction/failure_fields")["device"] == "base"


def test_navigation_result_is(leaf_tree):
    harness = leaf_tree('<NavigationResultIs name="no_path" reasons="no_path|start_blocked"/>')
    for result, status in (("start_blocked", S.SUCCESS), ("no_progress", S.FAILURE),
                           (None, S.FAILURE)):
        harness.set("/navigation/result", result)
        harness.tick()
        assert harness.status("no_path") == status


def test_turn_and_move_by_constants_or_the_instruction(leaf_tree):
    harness = leaf_tree('<Sequence name="s"><TurnBy name="turn" angle_deg="-45"/>'
                        '<MoveBy name="move"/><TurnBy name="around"/></Sequence>')
    harness.set("/command/instruction", Instruction(action="turn", direction="around"))
    harness.tick()
    harness.navigation.succeed()
    harness.set("/command/instruction",
                Instruction(action="move", direction="backward", amount=0.5, unit="meter"))
    harness.tick()
    harness.navigation.succeed()
    harness.set("/command/instruction", Instruction(action="turn", direction="around"))
    harness.tick()
    harness.navigation.succeed()
    harness.tick()
    assert harness.status("s") == S.SUCCESS
    goals = harness.navigation.goals
    assert goals[0] == ("turn", pytest.approx(-math.pi / 4))
    assert goals[1] == ("move", pytest.approx(-0.5))
    assert goals[2] == ("turn", pytest.approx(math.pi))


def test_stop_cancels_and_commands_zero(leaf_tree):
    harness = leaf_tree('<Stop name="stop"/>')
    harness.navigation.send_goal(Pose2D(1.0, 1.0))
    harness.tick()
    assert harness.status("stop") == S.SUCCESS
    assert harness.base.velocities == [(0.0, 0.0)]
    assert harness.navigation.status == "canceled"


def test_stop_goes_through_the_safety_gate_and_leaves_a_back_off_alone(leaf_tree):
    from vgpn_bt.navigation.safety import SafetyMonitor
    from vgpn_bt.testing import FakeBase, ScriptedNavigation

    base = FakeBase()
    navigation = ScriptedNavigation()
    navigation.safety = SafetyMonitor(base, extend_s=0.0)
    base.add_listener(navigation.safety.on_event)  # events only: no back-off thread here
    harness = leaf_tree('<Stop name="stop"/>', base=base, navigation=navigation)
    base.emit(BumperEvent(bumper="centre", pressed=True, stamp=0.0))
    assert base.velocities == [(0.0, 0.0)]  # the monitor's own stop on the edge
    harness.tick(3)
    assert harness.status("stop") == S.SUCCESS
    assert base.velocities == [(0.0, 0.0)], "Stop cut into the monitor's back-off"
    base.emit(BumperEvent(bumper="centre", pressed=False, stamp=0.1))
    harness.tick()
    assert base.velocities == [(0.0, 0.0), (0.0, 0.0)]  # the gate is open again


def test_robot_state_latches_hazards_and_drives_the_mode(leaf_tree):
    harness = leaf_tree('<Sequence name="s"><RobotStateToBlackboard name="state"/>'
                        '<IsSafe name="safe"/></Sequence>')
    harness.tick()
    assert harness.value("/robot/mode") == "ready"
    assert harness.value("/base/hazards") == []
    assert harness.value("/base/connection") == "streaming"
    assert harness.value("/robot/pose") == Pose2D(0.0, 0.0, 0.0)
    # a bump pressed and released between two ticks still trips the estop
    harness.base.emit(BumperEvent(bumper="left", pressed=True, stamp=0.0))
    harness.base.emit(BumperEvent(bumper="left", pressed=False, stamp=0.01))
    harness.tick()
    assert harness.value("/base/tripped") == ["bumper:left"]
    assert harness.value("/base/hazards") == []
    assert harness.value("/robot/mode") == "estop"
    assert harness.status("safe") == S.FAILURE
    harness.services.mode.clear()
    harness.base.emit(CliffEvent(sensor="right", detected=True, adc=10, stamp=1.0))
    harness.base.emit(WheelDropEvent(wheel="left", dropped=True, stamp=1.0))
    harness.tick()
    assert harness.value("/base/hazards") == ["cliff:right", "wheel_drop:left"]
    assert harness.value("/robot/mode") == "estop"


def test_wait_until_clear_releases_the_estop(leaf_tree):
    harness = leaf_tree('<ReactiveSequence name="s"><RobotStateToBlackboard name="state"/>'
                        '<IsMode name="estopped" mode="estop"/>'
                        '<WaitUntilClear name="wait"/></ReactiveSequence>')
    harness.base.emit(BumperEvent(bumper="right", pressed=True, stamp=0.0))
    harness.tick(2)
    assert harness.status("wait") == S.RUNNING
    harness.base.emit(BumperEvent(bumper="right", pressed=False, stamp=0.5))
    harness.tick()
    assert harness.status("wait") == S.SUCCESS
    assert harness.mode == "ready"


def test_a_device_recovering_during_an_estop_leaves_the_robot_in_estop(leaf_tree):
    # A bumper held pressed, then the base's link drops and comes back: the fault clears, the
    # hazard has not, and the robot must not be "ready" for a single tick in between.
    health = {"base": True}
    harness = leaf_tree('<Sequence name="s"><RobotStateToBlackboard name="state"/>'
                        '<IsSafe name="safe"/></Sequence>',
                        health={"base": lambda: health["base"]})
    harness.base.emit(BumperEvent(bumper="right", pressed=True, stamp=0.0))
    harness.tick()
    assert harness.mode == "estop"
    health["base"] = False
    harness.tick()
    assert harness.mode == "fault"
    health["base"] = True
    harness.tick()
    assert harness.mode == "estop" and harness.status("safe") == S.FAILURE
    assert harness.value("/base/hazards") == ["bumper:right"]


def test_device_healthy(leaf_tree):
    health = {"camera": True}
    harness = leaf_tree('<Sequence name="s"><RobotStateToBlackboard name="state"/>'
                        '<DeviceHealthy name="camera_ok" device="camera"/></Sequence>',
                        health={"camera": lambda: health["camera"]})
    harness.tick()
    assert harness.status("camera_ok") == S.SUCCESS
    health["camera"] = False
    harness.tick()
    assert harness.status("camera_ok") == S.FAILURE
    assert harness.mode == "fault"


def test_a_worker_job_is_cancelled_when_preempted(leaf_tree):
    started = threading.Event()

    class Listening:
        def wait_for_wake(self, cancel):
            started.set()
            return True

        def listen(self, cancel):
            return Transcript(text="stop", ok=True, error=None, stt_ms=0.0)

    harness = leaf_tree('<WaitForWakeWord name="wake"/>', speech=Listening())
    harness.hold_jobs = True
    harness.tick()
    node = harness.node("wake")
    future = node._future
    cancel = node._cancel
    harness.tree.root.stop(S.INVALID)
    assert future.cancelled() and cancel.is_set()
    assert harness.executor.run_pending() == 0
    assert not started.is_set()
