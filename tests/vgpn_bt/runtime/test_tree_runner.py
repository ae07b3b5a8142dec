"""The tick loop: rate, change-only logging, snapshots, safe shutdown on signals."""

import json
import logging
import os
import signal
import threading
from concurrent.futures import ThreadPoolExecutor

import py_trees
import pytest

from vgpn_bt.behaviours.loader import load_tree
from vgpn_bt.behaviours.nodes import build_registry
from vgpn_bt.behaviours.services import Services
from vgpn_bt.runtime.mode import RobotMode
from vgpn_bt.runtime.runner import TreeRunner, summarise
from vgpn_bt.testing import FakeBase, ScriptedNavigation
from vgpn_bt.world.frames import Pose2D

TREE = """<root><BehaviorTree ID="T"><ReactiveSequence name="root">
  <RobotStateToBlackboard name="state"/>
  <Navigate name="go"/>
</ReactiveSequence></BehaviorTree></root>"""


class OrderedBase(FakeBase):
    def __init__(self, events):
        super().__init__()
        self.events = events

    def set_velocity(self, linear, angular):
        super().set_velocity(linear, angular)
        self.events.append(("base", linear, angular))


class OrderedNavigation(ScriptedNavigation):
    def __init__(self, events):
        super().__init__()
        self.events = events

    def cancel(self):
        self.events.append(("cancel",))
        return super().cancel()


@pytest.fixture
def runner(tmp_path):
    py_trees.blackboard.Blackboard.clear()
    events = []
    base = OrderedBase(events)
    services = Services(executor=ThreadPoolExecutor(max_workers=2), base=base,
                        navigation=OrderedNavigation(events), mode=RobotMode())
    loaded = load_tree(tmp_path / "t.xml", build_registry(services), text=TREE)
    runner = TreeRunner(loaded, services=services, rate_hz=100.0,
                        snapshot_path=tmp_path / "ticks.jsonl")
    py_trees.blackboard.Blackboard.set("/target/goal", Pose2D(1.0, 0.0, 0.0))
    runner.setup()
    runner.events = events
    yield runner
    runner.shutdown()
    py_trees.blackboard.Blackboard.clear()


def test_logs_only_what_changed(runner, caplog):
    caplog.set_level(logging.INFO, logger="vgpn_bt.runtime.runner")
    first = runner.tick()
    assert "go: INVALID -> RUNNING" in first
    assert "/navigation/status = following" in first
    # the mode the goal set is published on the next tick; then nothing changes
    assert runner.tick() == ["/robot/mode = navigating"]
    assert runner.tick() == []
    assert runner.tick() == []
    runner.services.navigation.succeed()
    changed = runner.tick()
    assert "go: RUNNING -> SUCCESS" in changed
    assert "/navigation/result = arrived" in changed
    logged = [record.getMessage() for record in caplog.records]
    assert sum("go: INVALID -> RUNNING" in line for line in logged) == 1


def test_records_a_snapshot_per_tick(runner, tmp_path):
    runner.tick()
    runner.tick()
    runner.shutdown()
    lines = (tmp_path / "ticks.jsonl").read_text().splitlines()
    assert len(lines) == 2
    record = json.loads(lines[1])
    assert record["tick"] == 2
    assert record["statuses"]["go"] == "RUNNING"
    assert record["blackboard"]["/robot/mode"] == "navigating"
    assert record["blackboard"]["/target/goal"] == {"x": 1.0, "y": 0.0, "theta": 0.0}


def test_runs_until_done_at_the_rate(runner):
    ticks = []
    reason = runner.run(until=lambda: len(ticks) >= 5 or ticks.append(1) is not None and False)
    assert reason == "done"
    assert runner.count == 6
    assert runner.services.mode.state == "shutdown"


@pytest.mark.parametrize("number", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_the_base_first(runner, number):
    timer = threading.Timer(0.2, os.kill, args=(os.getpid(), number))
    timer.start()
    reason = runner.run(max_duration_s=10.0)
    timer.join()
    assert reason == signal.Signals(number).name
    # the base is told to stop before anything else happens on shutdown
    shutdown_events = runner.events[-3:]
    assert shutdown_events[0] == ("base", 0.0, 0.0)
    assert ("cancel",) in shutdown_events
    assert runner.services.mode.state == "shutdown"
    assert signal.getsignal(number) is not runner._on_signal


def test_summarise_keeps_snapshots_small():
    import numpy as np

    assert summarise(np.zeros((480, 640))) == "array(480, 640)"
    assert summarise(list(range(20))) == "list[20]"
    assert summarise(float("nan")) == "nan"
    assert summarise(Pose2D(1.0, 2.0, 0.5)) == {"x": 1.0, "y": 2.0, "theta": 0.5}


def test_shutdown_cancels_a_job_blocked_on_the_world(tmp_path):
    from vgpn_bt.runtime.speech_input import TextSpeechInput

    py_trees.blackboard.Blackboard.clear()
    executor = ThreadPoolExecutor(max_workers=1)
    services = Services(executor=executor, speech=TextSpeechInput(), mode=RobotMode())
    text = '<root><BehaviorTree ID="T"><WaitForWakeWord name="wake"/></BehaviorTree></root>'
    runner = TreeRunner(load_tree(tmp_path / "t.xml", build_registry(services), text=text),
                        services=services, rate_hz=50.0)
    runner.setup()
    runner.run(until=lambda: runner.count >= 3)
    job = runner.loaded.node("wake")
    assert job.status == py_trees.common.Status.INVALID
    executor.shutdown(wait=True)  # returns: the blocked wait saw its cancel event
    py_trees.blackboard.Blackboard.clear()


def test_a_full_disk_ends_the_recording_not_the_robot(tmp_path, caplog):
    # /dev/full refuses every write with ENOSPC, as a full disk does.
    py_trees.blackboard.Blackboard.clear()
    services = Services(executor=ThreadPoolExecutor(max_workers=2), base=FakeBase(),
                        navigation=ScriptedNavigation(), mode=RobotMode())
    loaded = load_tree(tmp_path / "t.xml", build_registry(services), text=TREE)
    runner = TreeRunner(loaded, services=services, rate_hz=100.0, snapshot_path="/dev/full")
    py_trees.blackboard.Blackboard.set("/target/goal", Pose2D(1.0, 0.0, 0.0))
    runner.setup()
    caplog.set_level(logging.ERROR, logger="vgpn_bt.runtime.runner")
    try:
        reason = runner.run(until=lambda: runner.count >= 5, handle_signals=False)
    finally:
        services.executor.shutdown(wait=False)
    assert reason == "done" and runner.count == 5
    errors = [r.getMessage() for r in caplog.records if r.levelno == logging.ERROR]
    assert len(errors) == 1 and "/dev/full" in errors[0] and "No space left" in errors[0]
