"""Driver behaviour under faults, through a real pty against the fake firmware."""

import errno
import gc
import math
import threading
import time

import pytest
import serial

from drivers.kobuki.commands import BaseControl, command_frame
from drivers.kobuki.driver import KobukiDriver
from drivers.kobuki.errors import (
    CommandRefused,
    FirmwareIncompatible,
    KobukiTimeout,
    NotAKobuki,
    PortNotFound,
    PortPermissionDenied,
)
from drivers.kobuki.events import (
    BatteryEvent,
    BumperEvent,
    ButtonEvent,
    ChargerEvent,
    CliffEvent,
    ConnectionEvent,
    WheelDropEvent,
)
from drivers.kobuki.fake_firmware import FakeKobuki
from drivers.kobuki.feedback import BasicSensorData
from drivers.kobuki.serial_link import open_error

from .conftest import wait_for


class Recorder:
    """Collects events from the driver's thread."""

    def __init__(self):
        self.events = []
        self.lock = threading.Lock()

    def __call__(self, event):
        with self.lock:
            self.events.append(event)

    def of(self, kind):
        with self.lock:
            return [event for event in self.events if isinstance(event, kind)]

    def states(self):
        return [event.state for event in self.of(ConnectionEvent)]



def frames_seen(driver):
    return driver.snapshot().stats.frames


def test_the_fake_has_no_command_watchdog(fake):
    # Like the real firmware: one command and it keeps driving (so the driver's watchdog matters).
    with serial.Serial(fake.port, 115200, timeout=0.1) as port:
        port.write(command_frame(BaseControl(200, 0)))
        assert wait_for(lambda: fake.commanded == (200, 0))
        time.sleep(1.0)
        assert fake.commanded == (200, 0)
        assert fake.true_pose[0] > 0.15


def test_watchdog_stops_the_base(fake):
    # A generous stale limit: on a loaded machine a brief "stale" also zeroes the target.
    with KobukiDriver(fake.port, stale_after_s=2.0) as driver:
        driver.wait_until_streaming(timeout=5.0)
        fake.log_commands = True
        driver.set_velocity(0.2, 0.0)
        assert wait_for(lambda: fake.commanded == (200, 0), timeout=1.0)
        assert not driver.snapshot().watchdog_tripped
        assert wait_for(lambda: fake.commanded == (0, 0), timeout=3.0)
        assert driver.snapshot().watchdog_tripped and driver.connection.state == "streaming"
        frames = fake.frames_sent
        assert wait_for(lambda: fake.frames_sent >= frames + 10)
        sent = [(command.speed, command.radius) for _, command in list(fake.command_log)]
        first = sent.index((200, 0))  # before it: the idle zero resent after each frame
        sent = sent[first:]
        stopped_at = sent.index((0, 0))
        # The command was held (resent after frames) until the watchdog, then only zero, ever.
        assert stopped_at >= 2 and set(sent[:stopped_at]) == {(200, 0)}
        assert set(sent[stopped_at:]) == {(0, 0)} and len(sent) - stopped_at >= 10
        x = fake.true_pose[0]
        frames = fake.frames_sent
        assert wait_for(lambda: fake.frames_sent >= frames + 10)
        assert fake.true_pose[0] == x


def test_fresh_commands_keep_the_base_moving(driver, fake):
    for _ in range(20):
        driver.set_velocity(0.1, 0.0)
        time.sleep(0.05)
    assert fake.commanded == (100, 0)
    assert not driver.snapshot().watchdog_tripped


def test_velocity_is_resent_after_each_frame(driver, fake):
    driver.set_velocity(0.0, 0.5)
    before, frames_before = fake.commands_received, fake.frames_sent
    time.sleep(0.3)
    frames = fake.frames_sent - frames_before
    assert frames >= 10 and fake.commands_received - before >= 0.8 * frames
    assert fake.commanded == (57, 1)  # 115 mm * 0.5 rad/s, spin in place


def test_nonsense_velocity_is_refused_and_nothing_moves(driver, fake):
    with pytest.raises(ValueError):
        driver.set_velocity(math.inf, 0.0)
    time.sleep(0.1)
    assert fake.commanded == (0, 0)


def test_link_loss_goes_stale_and_recovers(driver, fake):
    recorder = Recorder()
    driver.add_listener(recorder)
    driver.set_velocity(0.1, 0.0)
    fake.pause_stream(0.4)
    assert wait_for(lambda: driver.connection.state == "stale", timeout=1.0)
    assert wait_for(lambda: driver.connection.state == "streaming", timeout=2.0)
    assert recorder.states()[-2:] == ["stale", "streaming"]
    stale = [event for event in recorder.of(ConnectionEvent) if event.state == "stale"][-1]
    assert stale.previous == "streaming" and "no good frame" in stale.reason


def test_disconnect_and_reconnect(driver, fake):
    recorder = Recorder()
    driver.add_listener(recorder)
    driver.set_velocity(0.2, 0.0)
    assert wait_for(lambda: fake.commanded == (200, 0), timeout=1.0)
    first_pty = fake.slave_name
    fake.disconnect(downtime_s=0.4)
    assert wait_for(lambda: driver.connection.state == "disconnected", timeout=1.0)
    assert fake.commanded == (200, 0)  # unplugged, the base drives on
    driver.wait_until_streaming(timeout=5.0)
    states = recorder.states()
    assert "disconnected" in states and states[-3:] == ["connecting", "identifying", "streaming"]
    assert fake.slave_name and fake.port  # same path, possibly another pty behind it
    frames = frames_seen(driver)
    assert wait_for(lambda: frames_seen(driver) > frames + 5)
    assert first_pty  # the original pty existed
    # The base kept driving while unplugged (no firmware watchdog); the driver stops it on
    # reconnection and does not resume the old command.
    assert fake.commanded == (0, 0)


def test_firmware_major_other_than_one_is_refused():
    with FakeKobuki(firmware_version=(2, 0, 1)) as fake:
        driver = KobukiDriver(fake.port).start()
        try:
            with pytest.raises(FirmwareIncompatible, match=r"firmware 2\.0\.1") as error:
                driver.wait_until_streaming(timeout=3.0)
            assert fake.port in str(error.value) and "major version 1" in str(error.value)
            assert driver.connection.state == "faulted"
            driver.set_velocity(0.3, 0.0)
            time.sleep(0.2)
            assert fake.commanded == (0, 0) and fake.true_pose == (0.0, 0.0, 0.0)
        finally:
            driver.stop()


def test_firmware_refused_after_a_reflash_and_reconnect(driver, fake):
    fake.set_firmware_version((0, 9, 0))
    fake.disconnect(downtime_s=0.2)
    assert wait_for(lambda: driver.connection.state == "faulted", timeout=5.0)
    with pytest.raises(FirmwareIncompatible):
        driver.wait_until_streaming(timeout=0.1)


def test_garbage_bad_checksums_and_wrong_lengths_do_not_break_the_stream(driver, fake):
    recorder = Recorder()
    driver.add_listener(recorder)
    before = driver.snapshot().stats
    fake.wrong_sub_payload_length(2, sub_payload_id=BasicSensorData.ID)
    time.sleep(0.1)
    fake.inject_garbage(b"\xaa\x55\x40" + bytes(range(50)))
    fake.corrupt_checksums(3)
    time.sleep(0.3)
    after = driver.snapshot().stats
    assert after.checksum_errors - before.checksum_errors >= 4  # 3 corrupted + the fake header
    assert after.malformed - before.malformed == 2
    assert after.bytes_discarded - before.bytes_discarded >= 53 + 3 * 81
    # The stream never broke (a busy machine might still see a brief "stale").
    assert driver.connection.state == "streaming"
    assert not {"disconnected", "faulted"} & set(recorder.states())


def test_events_fire_once_per_edge(driver, fake):
    recorder = Recorder()
    driver.add_listener(recorder)
    fake.set_bumper(0b100)
    fake.set_cliff(0b001)
    fake.set_wheel_drop(0b10)
    fake.set_buttons(0b001)
    fake.set_charger(22)
    fake.set_battery_voltage(13.0)
    time.sleep(0.3)  # ~15 frames with everything held
    fake.set_bumper(0)
    fake.set_cliff(0)
    fake.set_wheel_drop(0)
    fake.set_buttons(0)
    fake.set_charger(0)
    fake.set_battery_voltage(16.0)
    time.sleep(0.3)
    assert [(e.bumper, e.pressed) for e in recorder.of(BumperEvent)] == [
        ("left", True), ("left", False)
    ]  # fmt: skip
    cliffs = recorder.of(CliffEvent)
    assert [(e.sensor, e.detected) for e in cliffs] == [("right", True), ("right", False)]
    assert cliffs[0].adc < 100 < cliffs[1].adc
    assert [(e.wheel, e.dropped) for e in recorder.of(WheelDropEvent)] == [
        ("left", True), ("left", False)
    ]  # fmt: skip
    assert [(e.button, e.pressed) for e in recorder.of(ButtonEvent)] == [(0, True), (0, False)]
    assert [(e.state, e.source) for e in recorder.of(ChargerEvent)] == [
        ("charging", "adapter"), ("discharging", None)
    ]  # fmt: skip
    assert [e.level.value for e in recorder.of(BatteryEvent)] == ["dangerous", "healthy"]


def test_collision_callback_stops_the_base_and_bumps():
    fake = FakeKobuki(collision=lambda x, y, theta: 0b010 if x > 0.15 else 0)
    with fake, KobukiDriver(fake.port) as driver:
        driver.wait_until_streaming(timeout=3.0)
        recorder = Recorder()
        driver.add_listener(recorder)
        end = time.monotonic() + 1.2
        while time.monotonic() < end:
            driver.set_velocity(0.3, 0.0)
            time.sleep(0.05)
        assert fake.true_pose[0] == pytest.approx(0.15, abs=0.001)
        # The driver's hazard stop holds the base at the wall; the bumper stays pressed while
        # the base rests against it: one press, no flicker.
        bumps = [(e.bumper, e.pressed) for e in recorder.of(BumperEvent)]
        assert bumps == [("centre", True)]
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            driver.set_velocity(-0.2, 0.0)
            time.sleep(0.05)
        assert fake.true_pose[0] < 0.1
        assert recorder.of(BumperEvent)[-1].pressed is False


def test_led_keeps_power_rails_and_gains_round_trip(driver, fake):
    driver.set_led(1, "green")
    assert wait_for(lambda: fake.gp_output == 0x02F0, timeout=1.0)
    driver.set_led(2, "red")
    assert wait_for(lambda: fake.gp_output == 0x06F0, timeout=1.0)
    driver.set_controller_gain(kp=120.0, ki=0.2, kd=3.0)
    driver.request_controller_gain()
    assert wait_for(lambda: driver.snapshot().controller_info is not None, timeout=1.0)
    assert driver.snapshot().controller_info.gains == pytest.approx((120.0, 0.2, 3.0))
    driver.play_sound("button")
    assert wait_for(lambda: fake.sounds == [3], timeout=1.0)


def test_gains_are_refused_on_old_firmware():
    with FakeKobuki(firmware_version=(1, 1, 4)) as fake, KobukiDriver(fake.port) as driver:
        driver.wait_until_streaming(timeout=3.0)
        with pytest.raises(CommandRefused, match="1.2.0"):
            driver.request_controller_gain()


def test_reset_odometry_through_the_driver(driver, fake):
    end = time.monotonic() + 0.6
    while time.monotonic() < end:
        driver.set_velocity(0.2, 0.6)
        time.sleep(0.05)
    driver.set_velocity(0.0, 0.0)
    time.sleep(0.1)
    assert driver.odometry().x > 0.05
    driver.reset_odometry()
    time.sleep(0.1)
    odometry = driver.odometry()
    assert (odometry.x, odometry.y) == (0.0, 0.0) and odometry.theta == pytest.approx(0, abs=1e-3)


def test_stream_that_is_not_a_kobuki():
    with FakeKobuki() as fake:
        fake.stream_noise()
        driver = KobukiDriver(fake.port, not_kobuki_after_s=0.5).start()
        try:
            with pytest.raises(NotAKobuki) as error:
                driver.wait_until_streaming(timeout=3.0)
            message = str(error.value)
            assert fake.port in message and "not a Kobuki" in message
            assert "/dev/serial/by-id" in message
        finally:
            driver.stop()


def test_silent_port_times_out_with_advice():
    with FakeKobuki() as fake:
        fake.pause_stream(10.0)
        with KobukiDriver(fake.port) as driver:
            with pytest.raises(KobukiTimeout, match="switched on") as error:
                driver.wait_until_streaming(timeout=0.5)
            assert fake.port in str(error.value)


def test_wrong_port_path(tmp_path):
    port = str(tmp_path / "no-such-kobuki")
    driver = KobukiDriver(port)
    with pytest.raises(PortNotFound) as error:
        driver.start()
    assert port in str(error.value) and "plugged in" in str(error.value)
    assert driver.connection.state == "disconnected"
    with pytest.raises(PortNotFound, match="udev rule"):
        KobukiDriver("/dev/kobuki").start() if not _exists("/dev/kobuki") else _skip()


def _exists(path):
    import os

    return os.path.exists(path)


def _skip():
    pytest.skip("this machine has a /dev/kobuki")


def test_permission_error_is_mapped_to_dialout_advice():
    # pyserial wraps the OSError of open(2) in SerialException with its errno (EACCES).
    error = open_error("/dev/ttyUSB7", serial.SerialException(errno.EACCES, "could not open port"))
    assert isinstance(error, PortPermissionDenied)
    assert "/dev/ttyUSB7" in str(error) and "sudo usermod -aG dialout $USER" in str(error)


def test_pyserial_url_is_accepted(fake, tmp_path):
    # spy:// wraps the real port and hex-dumps the traffic: the driver reads through pyserial.
    log_file = tmp_path / "spy.log"
    driver = KobukiDriver(f"spy://{fake.port}?file={log_file}").start()
    driver.wait_until_streaming(timeout=3.0)
    driver.set_velocity(0.1, 0.0)
    assert wait_for(lambda: fake.commanded == (100, 0), timeout=1.0)
    driver.stop()
    del driver
    gc.collect()  # spy:// closes (flushes) its log only when the port object goes away
    text = log_file.read_text()
    assert "TX   0000  AA 55 06 01 04 64 00 00  00 67" in text  # the base-control frame, as sent
    assert "RX" in text


def test_restart_after_a_fault_and_stop_from_a_listener():
    with FakeKobuki(firmware_version=(3, 0, 0)) as fake:
        driver = KobukiDriver(fake.port).start()
        with pytest.raises(FirmwareIncompatible):
            driver.wait_until_streaming(timeout=3.0)
        fake.set_firmware_version((1, 2, 0))
        driver.start()  # after a fault, start() begins again
        driver.wait_until_streaming(timeout=3.0)
        stopped = threading.Event()

        def stop_on_bump(event):
            if isinstance(event, BumperEvent):
                driver.stop()
                stopped.set()

        driver.add_listener(stop_on_bump)
        fake.set_bumper(0b001)
        assert stopped.wait(timeout=2.0)
        assert wait_for(lambda: driver.connection.state == "disconnected", timeout=1.0)


def test_slip_fools_the_encoders_but_not_the_gyro():
    fake = FakeKobuki(slip=0.2, gyro_offset_deg=10.0)
    with fake, KobukiDriver(fake.port) as driver:
        driver.wait_until_streaming(timeout=3.0)
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            driver.set_velocity(0.2, 0.8)
            time.sleep(0.05)
        driver.set_velocity(0.0, 0.0)
        time.sleep(0.1)
        odometry, true = driver.odometry(), fake.true_pose
    travelled = math.hypot(true[0], true[1])
    assert travelled > 0.1
    assert math.hypot(odometry.x, odometry.y) == pytest.approx(travelled / 0.8, rel=0.05)
    assert odometry.theta == pytest.approx(true[2], abs=0.003)  # heading from the gyro
