"""Fixtures: a fake Kobuki on a real pty and the real driver connected to it."""

import pytest

from drivers.kobuki.driver import KobukiDriver
from drivers.kobuki.fake_firmware import FakeKobuki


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
