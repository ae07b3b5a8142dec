"""End to end: the real driver drives a 1 m square on odometry against the fake, through a pty."""

import math

import pytest

from drivers.kobuki.driver import KobukiDriver
from drivers.kobuki.fake_firmware import FakeKobuki
from drivers.kobuki.square import SquareDriver


@pytest.mark.timeout(60)
def test_square_closes_within_5_cm():
    fake = FakeKobuki(pose=(2.0, -1.0, 0.7), gyro_offset_deg=-123.4)
    with fake, KobukiDriver(fake.port) as driver:
        driver.wait_until_streaming(timeout=5.0)
        driver.reset_odometry()
        start = fake.true_pose
        result = SquareDriver(driver, side_m=1.0, linear_speed=0.6, angular_speed=2.0).run(
            timeout_s=40.0
        )
        end = fake.true_pose
    assert math.hypot(end[0] - start[0], end[1] - start[1]) < 0.05
    assert abs(math.remainder(end[2] - start[2], math.tau)) < math.radians(2.0)
    corner_distances = [
        math.hypot(b[0] - a[0], b[1] - a[1])
        for a, b in zip(result.corners, result.corners[1:], strict=False)
    ]
    assert corner_distances == pytest.approx([1.0, 1.0, 1.0], abs=0.02)
    # Odometry agrees with the truth, expressed in the frame of the start pose.
    dx, dy = end[0] - start[0], end[1] - start[1]
    cos, sin = math.cos(start[2]), math.sin(start[2])
    assert result.end[:2] == pytest.approx((cos * dx + sin * dy, -sin * dx + cos * dy), abs=0.005)
