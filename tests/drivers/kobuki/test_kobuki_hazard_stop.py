"""The driver's own hazard stop, through a real pty against the fake firmware.

A listener plays a sound the moment it hears of a hazard edge: that command frame marks, in the
order the fake received its commands, where the driver had handled the hazard frame. Everything
after the mark was decided with the hazard known.
"""

import threading
import time

import pytest

from drivers.kobuki.commands import BaseControl, SoundSequence
from drivers.kobuki.driver import KobukiDriver
from drivers.kobuki.events import BumperEvent, CliffEvent, WheelDropEvent
from drivers.kobuki.kinematics import arc_to_velocity, velocity_to_arc

from .conftest import wait_for

FORWARD = velocity_to_arc(0.2, 0.0)
BACK_OFF = velocity_to_arc(-0.1, 0.4)
SPIN = velocity_to_arc(0.0, 0.5)

HAZARDS = {
    "bumper": ("set_bumper", 0b010, BumperEvent, "pressed"),
    "cliff": ("set_cliff", 0b100, CliffEvent, "detected"),
    "wheel_drop": ("set_wheel_drop", 0b01, WheelDropEvent, "dropped"),
}


class HazardMarker:
    """Plays ``on`` when the hazard appears and ``off`` when it clears (from the reader thread)."""

    def __init__(self, driver, kind, field):
        self.driver, self.kind, self.field = driver, kind, field
        self.edges = []

    def __call__(self, event):
        if isinstance(event, self.kind):
            active = getattr(event, self.field)
            self.edges.append(active)
            self.driver.play_sound("on" if active else "off")



def after_mark(fake, name):
    """(base-control commands before, after) the first ``name`` sound the fake received."""
    received = list(fake.received)
    mark = received.index(SoundSequence.named(name))
    controls = [(c.speed, c.radius) for c in received if isinstance(c, BaseControl)]
    before = sum(isinstance(c, BaseControl) for c in received[:mark])
    return controls[:before], controls[before:]


def marked(fake, name):
    return SoundSequence.named(name) in list(fake.received)


def wait_frames(fake, count, *, renew=None):
    """Let the fake send ``count`` more frames, calling ``renew()`` meanwhile if given."""
    target = fake.frames_sent + count
    while fake.frames_sent < target:
        if renew is not None:
            renew()
        time.sleep(0.02)


def forward(arc):
    return arc_to_velocity(*arc)[0] > 1e-9


@pytest.fixture
def held_driver(recording_fake):
    # One set_velocity holds (a long watchdog), so the driver's resend after each frame is the
    # only source of base-control commands; a generous stale limit keeps a busy CI streaming.
    driver = KobukiDriver(recording_fake.port, watchdog_s=60.0, stale_after_s=2.0).start()
    driver.wait_until_streaming(timeout=5.0)
    yield driver
    driver.stop()


@pytest.mark.parametrize("hazard", ["bumper", "cliff"])
def test_bumper_or_cliff_stops_forward_motion_until_released(held_driver, recording_fake, hazard):
    fake, driver = recording_fake, held_driver
    setter, bits, kind, field = HAZARDS[hazard]
    marker = HazardMarker(driver, kind, field)
    driver.add_listener(marker)
    driver.set_velocity(0.2, 0.0)
    assert wait_for(lambda: fake.commanded == FORWARD)
    getattr(fake, setter)(bits)
    assert wait_for(lambda: marked(fake, "on"))
    wait_frames(fake, 10)
    before, after = after_mark(fake, "on")
    # Listeners heard of the hazard before that frame's (stopped) velocity was sent.
    assert before[-1] == FORWARD
    assert len(after) >= 5 and set(after) == {(0, 0)}
    assert driver.snapshot().commanded == (0, 0)
    x = fake.true_pose[0]
    wait_frames(fake, 5)
    assert fake.true_pose[0] == x
    getattr(fake, setter)(0)
    assert wait_for(lambda: marked(fake, "off"))
    wait_frames(fake, 5)
    _, released = after_mark(fake, "off")
    # The target was kept: forward again from the frame that shows the release, unasked.
    assert len(released) >= 3 and set(released) == {FORWARD}
    assert marker.edges == [True, False]


def test_reverse_and_turning_go_through_a_pressed_bumper(recording_fake):
    fake = recording_fake
    with KobukiDriver(fake.port) as driver:
        driver.wait_until_streaming(timeout=5.0)
        marker = HazardMarker(driver, BumperEvent, "pressed")
        driver.add_listener(marker)
        stop = threading.Event()
        command = [(0.2, 0.0)]

        def keep_commanding():  # a controller renewing its command well inside the watchdog
            while not stop.is_set():
                driver.set_velocity(*command[0])
                time.sleep(0.02)

        renewer = threading.Thread(target=keep_commanding, daemon=True)
        renewer.start()
        try:
            assert wait_for(lambda: fake.commanded == FORWARD)
            fake.set_bumper(0b001)
            assert wait_for(lambda: marked(fake, "on"))
            wait_frames(fake, 5)
            command[0] = (-0.1, 0.4)  # the safety back-off
            assert wait_for(lambda: fake.commanded == BACK_OFF)
            start_x = fake.true_pose[0]
            wait_frames(fake, 10)
            assert fake.true_pose[0] < start_x
            command[0] = (0.2, 0.5)  # forward while turning: only the turn is left
            assert wait_for(lambda: fake.commanded == SPIN)
            wait_frames(fake, 5)
            _, after = after_mark(fake, "on")
            assert not [arc for arc in after if forward(arc)]
            assert {(0, 0), BACK_OFF, SPIN} <= set(after)
            command[0] = (0.2, 0.0)
            fake.set_bumper(0)
            assert wait_for(lambda: marked(fake, "off"))
            assert wait_for(lambda: fake.commanded == FORWARD)
        finally:
            stop.set()
            renewer.join(timeout=2.0)
    assert marker.edges == [True, False]


def test_wheel_drop_sends_zero_whatever_the_command(held_driver, recording_fake):
    fake, driver = recording_fake, held_driver
    marker = HazardMarker(driver, WheelDropEvent, "dropped")
    driver.add_listener(marker)
    driver.set_velocity(0.2, 0.0)
    assert wait_for(lambda: fake.commanded == FORWARD)
    fake.set_wheel_drop(0b10)
    assert wait_for(lambda: marked(fake, "on"))
    wait_frames(fake, 5)
    for linear, angular in ((-0.1, 0.4), (0.0, 0.5), (0.2, 0.0)):
        driver.set_velocity(linear, angular)
        wait_frames(fake, 3)
    before, after = after_mark(fake, "on")
    assert before[-1] == FORWARD
    assert len(after) >= 9 and set(after) == {(0, 0)}
    fake.set_wheel_drop(0)
    assert wait_for(lambda: marked(fake, "off"))
    wait_frames(fake, 5)
    _, released = after_mark(fake, "off")
    assert len(released) >= 3 and set(released) == {FORWARD}


def test_a_hazard_already_present_at_start_never_lets_the_base_move_forward(recording_fake):
    fake = recording_fake
    fake.set_bumper(0b100)
    with KobukiDriver(fake.port, watchdog_s=60.0, stale_after_s=2.0) as driver:
        driver.wait_until_streaming(timeout=5.0)
        driver.set_velocity(0.3, 0.0)
        wait_frames(fake, 10)
        controls = [(c.speed, c.radius) for c in list(fake.received) if isinstance(c, BaseControl)]
        assert controls and not [arc for arc in controls if forward(arc)]
        assert fake.true_pose == (0.0, 0.0, 0.0)
