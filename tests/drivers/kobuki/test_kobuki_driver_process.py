"""The Kobuki driver in a process of its own: the same interface, and stops that do not wait for
the host. Against the fake firmware in its own process, as in the simulator."""

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from drivers.child_process import ChildGone
from drivers.kobuki.driver_process import KobukiDriverProcess
from drivers.kobuki.errors import PortNotFound
from drivers.kobuki.events import BumperEvent, ConnectionEvent
from drivers.kobuki.fake_process import FakeKobukiProcess

from .conftest import wait_for

ROOT = Path(__file__).resolve().parents[3]
#: Long enough that the host's interpreter lock is held well past the driver's 0.6 s watchdog.
_RNG = random.Random(3)
GIL_HOG = [_RNG.random() for _ in range(3_000_000)]


def hold_the_interpreter() -> float:
    """Hold this process's interpreter lock (one long sort never releases it, ~1 s); returns
    the middle of that time (monotonic). A thread of this process waiting for the lock runs at
    the end of it; a zero that arrived before the middle was not waiting for this process."""
    started = time.monotonic()
    sorted(GIL_HOG)
    return (started + time.monotonic()) / 2.0



@pytest.fixture
def fake():
    kobuki = FakeKobukiProcess().start()
    yield kobuki
    kobuki.stop()


@pytest.fixture
def driver(fake):
    base = KobukiDriverProcess(fake.port, watchdog_s=60.0).start()
    base.wait_until_streaming(timeout=10.0)
    yield base
    base.stop()


def test_it_speaks_the_drivers_interface(driver, fake):
    events = []
    driver.add_listener(events.append)
    assert driver.connection.state == "streaming"
    driver.set_velocity(0.2, 0.0)
    assert wait_for(lambda: fake.commanded == (200, 0))
    assert wait_for(lambda: driver.odometry().x > 0.02)
    state = driver.snapshot()
    assert state.connection == "streaming" and state.commanded == (200, 0)
    assert state.firmware_version is not None
    fake.set_bumper(0b010)
    assert wait_for(lambda: any(isinstance(e, BumperEvent) and e.pressed for e in events))
    assert wait_for(lambda: fake.commanded == (0, 0))  # the child's own hazard stop
    fake.set_bumper(0)
    assert wait_for(lambda: driver.frame_timing()["n"] > 10)
    with pytest.raises(ValueError):
        driver.set_velocity(float("nan"), 0.0)
    driver.stop()
    assert driver.connection.state == "disconnected"
    assert [e.state for e in events if isinstance(e, ConnectionEvent)][-1] == "disconnected"


def test_a_missing_port_is_the_drivers_own_error(tmp_path):
    with pytest.raises(PortNotFound, match="no-such-kobuki"):
        KobukiDriverProcess(str(tmp_path / "no-such-kobuki")).start()


def test_the_hazard_stop_does_not_wait_for_a_busy_host(driver, fake):
    driver.set_velocity(0.2, 0.0)
    assert wait_for(lambda: fake.commanded == (200, 0))
    fake.log_commands = True
    fake.set_bumper(0b010)
    middle = hold_the_interpreter()  # the host can do nothing meanwhile
    pressed = [sent for sent, bumper, _, _ in fake.hazard_log if bumper][-1]
    zeros = [arrival for arrival, command in fake.command_log
             if command.speed == 0 and arrival >= pressed]
    assert zeros and zeros[0] < middle, "the zero waited for the host"
    fake.set_bumper(0)


def test_the_watchdog_stops_the_base_of_a_host_gone_quiet(fake):
    with KobukiDriverProcess(fake.port, watchdog_s=0.3) as driver:
        driver.wait_until_streaming(timeout=10.0)
        driver.set_velocity(0.2, 0.0)
        assert wait_for(lambda: fake.commanded == (200, 0))
        fake.log_commands = True
        middle = hold_the_interpreter()  # no renewal can be sent meanwhile
        zeros = [arrival for arrival, command in fake.command_log if command.speed == 0]
        assert zeros and zeros[0] < middle, "the watchdog waited for the host"


def test_a_host_that_dies_leaves_its_base_stopped(fake):
    host = subprocess.Popen(
        [sys.executable, "-c",
         "import sys, time; from drivers.kobuki.driver_process import KobukiDriverProcess; "
         "d = KobukiDriverProcess(sys.argv[1], watchdog_s=60.0).start(); "
         "d.wait_until_streaming(10.0); d.set_velocity(0.2, 0.0); print('moving', flush=True); "
         "time.sleep(60)", fake.port],
        stdout=subprocess.PIPE, text=True, cwd=ROOT,
    )
    try:
        assert host.stdout.readline().strip() == "moving"
        assert wait_for(lambda: fake.commanded == (200, 0))
        host.kill()  # no shutdown code runs in the host
        host.wait(timeout=5.0)
        assert wait_for(lambda: fake.commanded == (0, 0), timeout=10.0)
    finally:
        host.kill()
        host.wait(timeout=5.0)


def test_a_driver_process_that_dies_is_replaced_and_the_base_stopped(driver, fake):
    events = []
    driver.add_listener(events.append)
    driver.set_velocity(0.2, 0.0)
    assert wait_for(lambda: fake.commanded == (200, 0))
    first = driver.pid
    os.kill(first, signal.SIGKILL)  # nothing of the child's shutdown runs
    assert wait_for(lambda: any(isinstance(e, ConnectionEvent) and e.state == "disconnected"
                                and "exited" in e.reason for e in events))
    # Its successor opens the port and writes zero while it identifies the base.
    assert wait_for(lambda: fake.commanded == (0, 0), timeout=10.0)
    assert wait_for(lambda: driver.connection.state == "streaming", timeout=10.0)
    assert driver.pid != first
    before = fake.true_pose
    time.sleep(0.3)
    assert fake.true_pose == before


def test_a_late_answer_is_never_taken_for_the_next_one(fake):
    fake.pause_stream(60.0)  # the port opens, but the base never identifies
    with KobukiDriverProcess(fake.port) as driver:
        with pytest.raises(ChildGone):
            driver._call("wait_until_streaming", 0.5, timeout_s=0.1)
        time.sleep(0.8)  # the child's answer to it (a KobukiTimeout) arrives meanwhile
        state = driver.snapshot()
        assert state.connection == "identifying"
