"""The fake firmware in a process of its own: the same interface, timing of its own."""

import random
import subprocess
import sys
from pathlib import Path

import pytest

from drivers.kobuki.driver import KobukiDriver
from drivers.kobuki.fake_process import FakeKobukiProcess, SharedBaseState

from .conftest import wait_for

ROOT = Path(__file__).resolve().parents[3]


def pid_alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as stat:  # a zombie waiting for its reaper is gone too
            return stat.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False



@pytest.fixture
def process_fake():
    fake = FakeKobukiProcess(pose=(1.0, 2.0, 0.5)).start()
    yield fake
    fake.stop()


def test_it_drives_like_the_thread_fake(process_fake):
    fake = process_fake
    assert fake.true_pose == (1.0, 2.0, 0.5)
    with KobukiDriver(fake.port, stale_after_s=2.0) as driver:
        driver.wait_until_streaming(timeout=10.0)
        fake.log_commands = True
        assert fake.log_commands
        driver.set_velocity(0.2, 0.0)
        assert wait_for(lambda: fake.commanded == (200, 0) and fake.moving)
        assert wait_for(lambda: fake.true_pose[0] > 1.05)
        fake.set_bumper(0b010)  # forwarded to the child; the driver's hazard stop answers
        assert wait_for(lambda: fake.commanded == (0, 0))
        hazards = fake.hazard_log
        assert hazards[-1][1:] == (0b010, 0, 0)
        assert any(command.speed == 0 and arrival >= hazards[-1][0]
                   for arrival, command in fake.command_log)
        fake.set_bumper(0)
    assert fake.frames_sent > 10
    last = fake.true_pose
    fake.stop()
    assert fake.true_pose == last and fake.commanded == (0, 0)  # the last published, kept
    with pytest.raises(AttributeError):
        fake.no_such_thing  # noqa: B018 - the proxy forwards only the fake's interface


def test_it_streams_while_the_host_process_is_busy(process_fake):
    # A thread fake shares the host's interpreter lock and stops streaming while the host holds
    # it (here: one long sort, which never releases it); the process fake does not.
    data = [random.random() for _ in range(2_000_000)]
    before = process_fake.frames_sent
    sorted(data)
    assert process_fake.frames_sent > before


def test_a_child_that_cannot_start_says_why(process_fake):
    with pytest.raises(ValueError, match="slip must be"):
        FakeKobukiProcess(slip=2.0).start()
    process_fake.disconnect(downtime_s=0.2)  # still answering after a failed sibling
    assert wait_for(lambda: process_fake.slave_name != "")


def test_the_child_stops_when_the_host_goes_away():
    # A host that dies without a word (SIGKILL): the child sees its sockets close and stops.
    host = subprocess.run(
        [sys.executable, "-c", "import os, sys; from drivers.kobuki.fake_process import "
         "FakeKobukiProcess; f = FakeKobukiProcess().start(); print(f.pid, flush=True); "
         "os.kill(os.getpid(), 9)"],
        capture_output=True, text=True, timeout=60, cwd=ROOT,
    )
    child = int(host.stdout.split()[0])
    assert wait_for(lambda: not pid_alive(child), timeout=10.0)


def test_shared_state_round_trips(tmp_path):
    writer = SharedBaseState(str(tmp_path / "state"), create=True)
    reader = SharedBaseState(str(tmp_path / "state"))
    for step in range(1000):
        writer.write((float(step), float(step), float(step)), (step, -step))
        (x, y, theta), (speed, radius) = reader.read()
        assert x == y == theta == speed == -radius == step
    writer.close()
    reader.close()
