"""The microphone unplugged and plugged back (issue 14 item 7): the real MicrophoneSource on a
fake PortAudio device (``fake_portaudio``), the real listener and recogniser.

While the device is gone the robot is deaf: the microphone's health is false at once, and what
was being said is dropped, not taken for a command. Once it is back the listener has reopened
it (with back-off) and hears again. End to end, in what ``vgpn sim SCENARIO`` builds with
audio: a lost microphone stops the base, says so once to someone in an interaction (or only
logs it), and the robot is back to waiting for the wake word when the device returns, where a
spoken command works.
"""

import sys
import time

import py_trees
import pytest

from vgpn_bt.config import load_config
from vgpn_bt.perception.estimator import OracleEstimator
from vgpn_bt.runtime.assembly import DEFAULT_CONFIG, RuntimeBuilder, start_base
from vgpn_bt.runtime.health import listener_alive
from vgpn_bt.runtime.runner import blackboard_value
from vgpn_bt.runtime.simulation import scenario_config
from vgpn_bt.sim.scenario import load_scenario
from vgpn_bt.sim.world import SimWorld
from vgpn_bt.speech.audio import MicrophoneSource
from vgpn_bt.speech.listener import LIVE_REOPEN_BACKOFF_S, Listener
from vgpn_bt.speech.recognizer import SpeechRecognizer
from vgpn_bt.speech.synthetic import FLITE_SLT, silence, synthesize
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
from .fake_portaudio import FakePortAudio

MICROPHONE_FAULT = prompt("device_fault", device="microphone")


def wait_for(condition, *, what: str, tries: int = 200) -> None:
    """Poll ``condition()`` every 50 ms; fails (no timing assertion) if it never holds."""
    for _ in range(tries):
        if condition():
            return
        time.sleep(0.05)
    raise AssertionError(f"not {what} after {tries} tries")


def events_until(listener, kind: str) -> list:
    events = []
    while not events or events[-1].kind != kind:
        event = listener.next_event(timeout=30.0)
        assert event is not None, f"no {kind} event; got {events}"
        events.append(event)
    return events


def lost_logged(caplog) -> list[str]:
    return [record.getMessage() for record in caplog.records
            if record.name == "vgpn_bt.speech.listener" and "audio source is lost" in
            record.getMessage()]


@pytest.mark.timeout(120)
@pytest.mark.parametrize("lost_read", ["raise", "empty"])
def test_the_listener_reopens_an_unplugged_microphone_and_drops_what_it_cut_off(
        monkeypatch, caplog, lost_read):
    portaudio = FakePortAudio(lost_read=lost_read)
    monkeypatch.setitem(sys.modules, "sounddevice", portaudio)
    microphone = MicrophoneSource()
    microphone.open()
    listener = Listener(microphone, SpeechRecognizer(), reopen_backoff_s=LIVE_REOPEN_BACKOFF_S)
    healthy = listener_alive(listener)
    command = synthesize("turn left", FLITE_SLT)
    with listener:
        portaudio.say([silence(0.5), synthesize("hey robot", FLITE_SLT), silence(0.3),
                       command[: len(command) // 2]])  # cut off mid-word by the unplug
        assert events_until(listener, "woke")
        portaudio.unplug()
        wait_for(lambda: not healthy(), what="unhealthy")
        assert listener.source_lost and listener.running
        assert len(lost_logged(caplog)) == 1  # one line says the robot is deaf, and why
        time.sleep(1.0)  # reopening fails meanwhile: still deaf, said once
        assert not healthy()
        assert len(lost_logged(caplog)) == 1
        assert portaudio.opened == 1
        portaudio.plug()
        wait_for(healthy, what="healthy again")
        assert portaudio.opened == 2
        portaudio.say([silence(0.5), synthesize("hey robot", FLITE_SLT), silence(0.3), command,
                       silence(1.5)])
        events = events_until(listener, "transcript")
        assert [event.kind for event in events] == ["woke", "transcript"]  # no half command
        assert events[-1].transcript.text == "turn left"
        assert healthy()
    assert not listener.running


@pytest.mark.timeout(60)
def test_a_microphone_closed_by_its_owner_ends_the_listener_and_is_not_reopened(monkeypatch):
    portaudio = FakePortAudio()
    monkeypatch.setitem(sys.modules, "sounddevice", portaudio)
    microphone = MicrophoneSource()
    listener = Listener(microphone, SpeechRecognizer(), reopen_backoff_s=LIVE_REOPEN_BACKOFF_S)
    listener.start()
    wait_for(lambda: portaudio.opened == 1, what="opened")
    microphone.close()
    (stopped,) = events_until(listener, "stopped")
    assert stopped.error is None
    assert not listener.source_lost
    assert portaudio.opened == 1
    listener.stop()


@pytest.fixture
def sim_audio_runtime_for(tmp_path, monkeypatch):
    """``sim_audio_runtime_for(scenario, lost_read)`` is (world, runtime, portaudio) as
    ``vgpn sim SCENARIO`` builds them with audio, not yet ticked, except that the simulated
    user's voice reaches the listener through a microphone: the real MicrophoneSource on a
    fake PortAudio device (what the user says goes in with ``portaudio.say``). All of it is
    closed after the test."""
    opened: list[dict] = []

    def build(scenario_path, lost_read="raise"):
        portaudio = FakePortAudio(lost_read=lost_read)
        monkeypatch.setitem(sys.modules, "sounddevice", portaudio)
        scenario = load_scenario(scenario_path)
        config = scenario_config(load_config(DEFAULT_CONFIG), scenario)
        world = SimWorld.from_scenario(scenario, T_base_camera=config.T_base_camera,
                                       wake_phrase=config.wake_phrase, tts_dir=tmp_path / "user")
        parts = {"world": world}
        opened.append(parts)
        parts["base"] = start_base(world.port)
        parts["microphone"] = MicrophoneSource()
        parts["microphone"].open()
        parts["runtime"] = RuntimeBuilder(config).build(
            base=parts["base"], camera=world.camera, audio=parts["microphone"],
            estimator=OracleEstimator(world.camera.true_people),
            semantic_map=world.semantic_map, occupancy=world.occupancy,
            play=False, tts_dir=tmp_path / "tts",
        )
        return world, parts["runtime"], portaudio

    yield build
    for parts in opened:  # the microphone first (the listener's read returns), as vgpn run
        if "microphone" in parts:
            parts["microphone"].close()
        if "runtime" in parts:
            parts["runtime"].close()
        if "base" in parts:
            parts["base"].stop()
        parts["world"].close()
    py_trees.blackboard.Blackboard.clear()


def microphone_usable() -> bool:
    return py_trees.blackboard.Blackboard.storage["/robot/health"]["microphone"]


def speak(world, portaudio, utterance: str) -> None:
    """The user says the wake phrase and ``utterance`` into the microphone."""
    portaudio.say(world.user.chunks(utterance))


def spoken_command_works(runtime, world, portaudio, utterance: str = "turn left") -> None:
    """The next command, said into the microphone, is carried out; the robot waits again."""
    def goal_id() -> int:
        result = runtime.navigation.result
        return 0 if result is None else result.goal_id

    before = goal_id()
    speak(world, portaudio, utterance)
    tick_until(runtime, lambda: goal_id() > before
               and runtime.navigation.result.reason == "arrived", max_ticks=600,
               what=f"arrived after {utterance!r}")
    tick_until(runtime, lambda: waiting_for_wake_word(runtime), max_ticks=100,
               what="waiting for the wake word again")
    assert blackboard_value("/speech/transcript") == utterance  # heard through the microphone
    assert world.kobuki.commanded == (0, 0)


@pytest.mark.timeout(240)
@pytest.mark.parametrize("lost_read", ["raise", "empty"])
def test_the_microphone_unplugged_mid_goal_stops_the_base_says_so_and_recovers(
        sim_audio_runtime_for, lost_read):
    world, runtime, portaudio = sim_audio_runtime_for(SCENARIOS / "move_forward.yaml",
                                                      lost_read)
    start = Pose2D(*world.true_pose())
    speak(world, portaudio, "go forward 2 meters")
    tick_until(runtime, lambda: Pose2D(*world.true_pose()).distance_to(start) > 0.1
               and world.kobuki.moving, max_ticks=600, what="moving")
    portaudio.unplug()
    tick_until(runtime, lambda: world.kobuki.commanded == (0, 0), max_ticks=40, what="zero")
    assert stands_still(world)
    tick_until(runtime, lambda: MICROPHONE_FAULT in spoken(runtime), max_ticks=100,
               what="the microphone fault explained")
    tick_for(runtime, 20)  # unplugged for a while: reopening fails, nothing moves or is said
    assert not microphone_usable()
    assert runtime.services.mode.state == "fault"
    assert world.kobuki.commanded == (0, 0)
    assert stands_still(world)
    portaudio.plug()
    tick_until(runtime, lambda: waiting_for_wake_word(runtime)
               and runtime.services.mode.state == "ready", max_ticks=200,
               what="waiting for the wake word")
    tick_for(runtime, 20)  # nothing resumes
    assert spoken(runtime) == [MICROPHONE_FAULT]  # the right prompt, once
    assert microphone_usable()
    assert world.kobuki.commanded == (0, 0)
    assert stands_still(world)
    spoken_command_works(runtime, world, portaudio)


@pytest.mark.timeout(240)
def test_the_microphone_unplugged_while_waiting_is_logged_and_heard_again_once_back(
        sim_audio_runtime_for, caplog):
    world, runtime, portaudio = sim_audio_runtime_for(SCENARIOS / "move_forward.yaml")
    start = world.true_pose()
    tick_until(runtime, lambda: waiting_for_wake_word(runtime), max_ticks=100,
               what="waiting for the wake word")
    portaudio.unplug()
    tick_until(runtime, lambda: runtime.services.mode.state == "fault", max_ticks=40,
               what="faulted")
    tick_for(runtime, 20)
    assert not microphone_usable()
    assert spoken(runtime) == []  # nobody is talking to it: a log line, not a prompt
    assert len(lost_logged(caplog)) == 1
    portaudio.plug()
    tick_until(runtime, lambda: waiting_for_wake_word(runtime)
               and runtime.services.mode.state == "ready", max_ticks=200,
               what="waiting for the wake word")
    assert world.true_pose() == start
    spoken_command_works(runtime, world, portaudio)
