"""Fixtures: a fake Kobuki on a real pty and the real driver connected to it; ``wait_for``."""

import time

import pytest

from drivers.kobuki.driver import KobukiDriver
from drivers.kobuki.fake_firmware import FakeKobuki


def wait_for(predicate, timeout: float = 5.0) -> bool:
    """Whether ``predicate()`` becomes true within ``timeout`` seconds (polled every 10 ms): the
    fake and the driver run on threads or processes of their own."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.01)
    return predicate()


@pytest.fixture
def fake():
    kobuki = FakeKobuki(gyro_offset_deg=37.5).start()
    yield kobuki
    kobuki.stop()


@pytest.fixture
def driver(fake):
    kobuki_driver = KobukiDriver(fake.port).start()
    kobuki_driver.wait_until_streaming(timeout=5.0)
    yield kobuki_driver
    kobuki_driver.stop()


class RecordingKobuki(FakeKobuki):
    """The fake firmware, also keeping every command it executes, in the order they arrived."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.received = []

    def _execute(self, command, arrival):
        self.received.append(command)
        super()._execute(command, arrival)


@pytest.fixture
def recording_fake():
    kobuki = RecordingKobuki().start()
    yield kobuki
    kobuki.stop()
