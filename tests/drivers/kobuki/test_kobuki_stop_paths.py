"""Every way the driver must stop the base, read from the fake firmware's side of the pty.

The fake keeps executing the last command it received, as the Kobuki does: a stop counts only
when a zero arrived there (``fake.commanded`` is what the fake decoded from the bytes on its
side), and the true pose then stands still.
"""

import time

import pytest

from drivers.kobuki.commands import BaseControl
from drivers.kobuki.driver import KobukiDriver
from drivers.kobuki.kinematics import velocity_to_arc

from .conftest import wait_for

FORWARD = velocity_to_arc(0.2, 0.0)



def drive_forward(driver, fake):
    driver.set_velocity(0.2, 0.0)
    assert wait_for(lambda: fake.commanded == FORWARD, timeout=1.0)


def stands_still(fake, seconds=0.3):
    """Whether the true pose does not change over ``seconds`` of the fake's own stepping."""
    before = fake.true_pose
    time.sleep(seconds)
    return fake.true_pose == before


def zeros_received(fake):
    return [c for _, c in list(fake.command_log) if c == BaseControl(0, 0)]


@pytest.fixture
def moving(fake):
    """A driver streaming with the base driving forward at 0.2 m/s (watchdog out of the way)."""
    driver = KobukiDriver(fake.port, watchdog_s=60.0).start()
    driver.wait_until_streaming(timeout=5.0)
    drive_forward(driver, fake)
    yield driver
    driver.stop()


@pytest.mark.parametrize("silence", ["noise", "pause"])
def test_a_stale_link_writes_zero(moving, fake, silence):
    # The receive line goes bad (noise: no valid frame; pause: nothing at all); the transmit
    # line still works, so the stop must be written, not merely decided.
    fake.log_commands = True
    if silence == "noise":
        fake.stream_noise(True)
    else:
        fake.pause_stream(60.0)
    assert wait_for(lambda: moving.connection.state == "stale", timeout=2.0)
    assert wait_for(lambda: fake.commanded == (0, 0), timeout=1.0)
    assert stands_still(fake)


def test_zero_is_written_again_and_again_while_stale(moving, fake):
    # One zero can be lost on a real line; while the link is not streaming it is repeated.
    fake.stream_noise(True)
    assert wait_for(lambda: moving.connection.state == "stale", timeout=2.0)
    fake.log_commands = True
    assert wait_for(lambda: len(zeros_received(fake)) >= 5, timeout=2.0)
    assert {c for _, c in list(fake.command_log) if isinstance(c, BaseControl)} == {
        BaseControl(0, 0)
    }


def test_a_command_while_stale_writes_zero(moving, fake):
    fake.stream_noise(True)
    assert wait_for(lambda: moving.connection.state == "stale", timeout=2.0)
    fake.log_commands = True
    moving.set_velocity(0.2, 0.0)  # not streaming: the base must not take this
    time.sleep(0.2)
    sent = {c for _, c in list(fake.command_log) if isinstance(c, BaseControl)}
    assert sent == {BaseControl(0, 0)} and fake.commanded == (0, 0)


def test_the_watchdog_writes_zero(fake):
    with KobukiDriver(fake.port, watchdog_s=0.3, stale_after_s=2.0) as driver:
        driver.wait_until_streaming(timeout=5.0)
        drive_forward(driver, fake)
        assert wait_for(lambda: driver.snapshot().watchdog_tripped, timeout=2.0)
        assert wait_for(lambda: fake.commanded == (0, 0), timeout=1.0)
        assert stands_still(fake)


def test_stop_writes_zero(moving, fake):
    moving.stop()
    assert wait_for(lambda: fake.commanded == (0, 0), timeout=1.0)  # the fake reads on its own
    assert stands_still(fake)


def test_a_fault_after_a_reflash_leaves_the_base_stopped(moving, fake):
    # Unplugged while driving, the base drives on; plugged back in with incompatible firmware,
    # the driver faults -- and the base is stopped before it gives up the port.
    fake.set_firmware_version((2, 0, 0))
    fake.disconnect(downtime_s=0.3)
    assert wait_for(lambda: moving.connection.state == "faulted", timeout=5.0)
    assert wait_for(lambda: fake.commanded == (0, 0), timeout=1.0)
    assert stands_still(fake)


@pytest.mark.parametrize(
    ("hazard", "bits"), [("set_bumper", 0b010), ("set_cliff", 0b001), ("set_wheel_drop", 0b01)]
)
def test_a_hazard_writes_zero(moving, fake, hazard, bits):
    getattr(fake, hazard)(bits)
    assert wait_for(lambda: fake.commanded == (0, 0), timeout=1.0)
    assert moving.connection.state == "streaming"
    assert stands_still(fake)


def test_the_port_is_checked_for_waiting_frames_before_the_link_is_called_stale(driver, fake):
    # A reader kept from running (here: held off the driver's lock, which it needs for every
    # frame) while frames pile up in the pty has not lost the link. Asked to judge the link
    # past the stale limit, the driver looks at the port first and finds them; only twice the
    # limit is a verdict whatever waits (bytes that never make a frame must not defer it).
    with driver._lock:
        frames = fake.frames_sent
        assert wait_for(lambda: fake.frames_sent >= frames + 3, timeout=1.0)
        last_frame = driver.snapshot().stamp
        driver._check_timers(last_frame + 1.5 * driver.stale_after_s)
        assert driver.connection.state == "streaming"
        driver._check_timers(last_frame + 2.5 * driver.stale_after_s)
        assert driver.connection.state == "stale"


def test_an_exception_in_the_reader_faults_the_driver_and_writes_zero(moving, fake):
    def broken(**kwargs):
        raise RuntimeError("injected: odometry failed")

    moving._odometry.update = broken  # the next frame's handling raises in the reader thread
    assert wait_for(lambda: moving.connection.state == "faulted", timeout=2.0)
    assert wait_for(lambda: fake.commanded == (0, 0), timeout=1.0)
    assert stands_still(fake)
