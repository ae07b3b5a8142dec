"""The driver against the fake firmware through a real pseudo-terminal."""

import time

import pytest


def drive_for(driver, *, linear, angular, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        driver.set_velocity(linear, angular)
        time.sleep(0.05)


@pytest.mark.timeout(30)
def test_identifies_and_streams(driver, fake):
    state = driver.snapshot()
    assert state.connection == "streaming"
    assert state.firmware_version.version == (1, 2, 0)
    assert state.hardware_version.version == (1, 0, 4)
    assert str(state.udid) == "97713968-842422349-1110581300"
    assert state.basic_sensor is not None and state.gyro is not None
    assert state.battery.voltage == pytest.approx(16.4)


@pytest.mark.timeout(30)
def test_odometry_follows_the_true_pose(driver, fake):
    drive_for(driver, linear=0.3, angular=0.5, seconds=1.5)
    driver.set_velocity(0.0, 0.0)
    time.sleep(0.3)
    odometry, true = driver.odometry(), fake.true_pose
    assert odometry.x == pytest.approx(true[0], abs=0.01)
    assert odometry.y == pytest.approx(true[1], abs=0.01)
    assert odometry.theta == pytest.approx(true[2], abs=0.005)
