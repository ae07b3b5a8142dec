"""Odometry (encoder wrap, gyro heading, reset), (v, w) conversion, battery, edge events."""

import math

import pytest

from drivers.kobuki.battery import BatteryLevel, battery_status
from drivers.kobuki.events import (
    BatteryEvent,
    BumperEvent,
    ButtonEvent,
    ChargerEvent,
    CliffEvent,
    EdgeDetector,
    WheelDropEvent,
)
from drivers.kobuki.feedback import BasicSensorData, CliffADC
from drivers.kobuki.kinematics import TICK_TO_M, arc_to_velocity, velocity_to_arc
from drivers.kobuki.odometry import DiffDriveOdometry, encoder_delta

TICKS_PER_M = 1.0 / TICK_TO_M


def test_encoder_delta_wraps_both_ways():
    assert encoder_delta(5, 65530) == 11
    assert encoder_delta(65530, 5) == -11
    assert encoder_delta(1000, 1000) == 0


def test_straight_line_across_the_encoder_wrap():
    odometry = DiffDriveOdometry(use_imu_heading=False)
    start = 65536 - 3000
    odometry.update(timestamp_ms=65500, left_encoder=start, right_encoder=start, stamp=0.0)
    ticks = round(0.5 * TICKS_PER_M)  # 0.5 m, crossing 65535 -> 0 on both wheels
    step = ticks // 10
    position, stamp_ms = start, 65500
    for k in range(10):
        position = (position + step) & 0xFFFF
        stamp_ms = (stamp_ms + 20) & 0xFFFF  # the firmware clock wraps too
        pose = odometry.update(timestamp_ms=stamp_ms, left_encoder=position,
                               right_encoder=position, stamp=0.02 * (k + 1))  # fmt: skip
    assert pose.x == pytest.approx(10 * step * TICK_TO_M, abs=1e-9)
    assert pose.y == pytest.approx(0.0, abs=1e-12) and pose.theta == pytest.approx(0.0)
    assert pose.linear_velocity == pytest.approx(step * TICK_TO_M / 0.02)


def test_reverse_driving_across_zero():
    odometry = DiffDriveOdometry(use_imu_heading=False)
    odometry.update(timestamp_ms=0, left_encoder=100, right_encoder=100, stamp=0.0)
    pose = odometry.update(timestamp_ms=20, left_encoder=65436, right_encoder=65436, stamp=0.02)
    assert pose.x == pytest.approx(-200 * TICK_TO_M)
    assert pose.linear_velocity < 0


def test_encoder_heading_for_a_spin():
    odometry = DiffDriveOdometry(use_imu_heading=False)
    odometry.update(timestamp_ms=0, left_encoder=0, right_encoder=0, stamp=0.0)
    # A quarter turn: each wheel travels (pi/2) * b/2.
    ticks = round(math.pi / 2 * 0.115 * TICKS_PER_M)
    pose = odometry.update(timestamp_ms=1000, left_encoder=(-ticks) & 0xFFFF,
                           right_encoder=ticks, stamp=1.0)  # fmt: skip
    assert pose.theta == pytest.approx(math.pi / 2, abs=2e-4)
    assert math.hypot(pose.x, pose.y) == pytest.approx(0.0, abs=1e-9)
    assert pose.angular_velocity == pytest.approx(math.pi / 2, abs=2e-4)


def test_gyro_heading_is_offset_to_the_first_reading_and_reset_recaptures_it():
    odometry = DiffDriveOdometry()
    first = math.radians(37.0)
    odometry.update(timestamp_ms=0, left_encoder=0, right_encoder=0, stamp=0.0,
                    gyro_angle=first, gyro_rate=0.0)  # fmt: skip
    assert odometry.pose.theta == pytest.approx(0.0)
    pose = odometry.update(timestamp_ms=20, left_encoder=0, right_encoder=0, stamp=0.02,
                           gyro_angle=first + 0.3, gyro_rate=0.25)  # fmt: skip
    assert pose.theta == pytest.approx(0.3) and pose.angular_velocity == pytest.approx(0.25)
    odometry.reset()
    assert odometry.pose.theta == 0.0 and odometry.pose.x == 0.0
    pose = odometry.update(timestamp_ms=40, left_encoder=1000, right_encoder=1000, stamp=0.04,
                           gyro_angle=first + 0.3, gyro_rate=0.0)  # fmt: skip
    assert pose.theta == pytest.approx(0.0)
    assert pose.x == pytest.approx(1000 * TICK_TO_M) and pose.y == pytest.approx(0.0)


def test_gyro_heading_wraps_past_pi():
    odometry = DiffDriveOdometry()
    odometry.update(timestamp_ms=0, left_encoder=0, right_encoder=0, stamp=0.0,
                    gyro_angle=math.radians(-170.0))  # fmt: skip
    pose = odometry.update(timestamp_ms=20, left_encoder=0, right_encoder=0, stamp=0.02,
                           gyro_angle=math.radians(175.0))  # fmt: skip
    assert pose.theta == pytest.approx(math.radians(-15.0))


@pytest.mark.parametrize(
    ("linear", "angular", "expected"),
    [
        (0.3, 0.0, (300, 0)),
        (0.0, 1.0, (115, 1)),
        (0.0, -2.0, (-230, 1)),
        (0.2, 0.5, (int((400 + 115) * 0.5), 400)),
        (0.2, -0.5, (int((-400 - 115) * -0.5), -400)),
        (-0.2, 0.5, (int((-400 - 115) * 0.5), -400)),
        (0.5, 0.01, (int((50000 + 115) * 0.01), 32767)),  # radius clamped, speed from unclamped
        (0.0005, 1.0, (115, 1)),  # |R| <= 1 mm spins in place
        (100.0, 0.0, (32767, 0)),
    ],
)
def test_velocity_to_arc_is_kobuki_cores(linear, angular, expected):
    assert velocity_to_arc(linear, angular) == expected


@pytest.mark.parametrize(("linear", "angular"), [(0.3, 0.0), (0.0, 1.2), (0.25, 0.7), (-0.2, 0.4)])
def test_firmware_reading_inverts_the_conversion(linear, angular):
    v, w = arc_to_velocity(*velocity_to_arc(linear, angular))
    assert v == pytest.approx(linear, abs=2e-3) and w == pytest.approx(angular, abs=1e-2)


def test_non_finite_velocity_is_refused():
    with pytest.raises(ValueError, match="finite"):
        velocity_to_arc(float("nan"), 0.0)


def test_battery_percent_and_levels():
    assert battery_status(voltage=16.5, charger=0).percent == pytest.approx(100.0)
    assert battery_status(voltage=13.2, charger=0).percent == pytest.approx(5.0)
    assert battery_status(voltage=12.0, charger=0).percent == 0.0
    assert battery_status(voltage=14.1, charger=0).level is BatteryLevel.HEALTHY
    assert battery_status(voltage=14.0, charger=0).level is BatteryLevel.LOW
    assert battery_status(voltage=13.2, charger=0).level is BatteryLevel.DANGEROUS
    charged = battery_status(voltage=16.0, charger=18)
    assert charged.level is BatteryLevel.MAXIMUM and charged.source == "adapter"
    assert battery_status(voltage=15.0, charger=6).source == "dock"
    assert battery_status(voltage=15.0, charger=6).charger == "charging"


def basic(**fields):
    values = dict(timestamp_ms=0, bumper=0, wheel_drop=0, cliff=0, left_encoder=0,
                  right_encoder=0, left_pwm=0, right_pwm=0, buttons=0, charger=0, battery=160,
                  over_current=0)  # fmt: skip
    values.update(fields)
    return BasicSensorData(**values)


def run_detector(readings):
    detector, events = EdgeDetector(), []
    for k, reading in enumerate(readings):
        status = battery_status(voltage=reading.battery_v, charger=reading.charger)
        events += detector.feed(reading, battery=status, cliff_adc=CliffADC(10, 20, 30), stamp=k)
    return events


def test_each_edge_gives_exactly_one_event():
    readings = [basic()] * 3 + [basic(bumper=4, cliff=2)] * 5 + [basic(wheel_drop=1)] * 4
    readings += [basic(buttons=2)] * 2 + [basic(charger=6, battery=139)] * 3 + [basic()] * 3
    events = [e for e in run_detector(readings)]
    edges = [(type(e).__name__, *[v for k, v in e.__dict__.items() if k != "stamp"])
             for e in events]  # fmt: skip
    assert edges == [
        ("ChargerEvent", None, "discharging", None),
        ("BatteryEvent", None, BatteryLevel.HEALTHY, 16.0, pytest.approx(85.606, abs=0.01)),
        ("BumperEvent", "left", True),
        ("CliffEvent", "centre", True, 20),
        ("BumperEvent", "left", False),
        ("CliffEvent", "centre", False, 20),
        ("WheelDropEvent", "right", True),
        ("WheelDropEvent", "right", False),
        ("ButtonEvent", 1, True),
        ("ButtonEvent", 1, False),
        ("ChargerEvent", "discharging", "charging", "dock"),
        ("BatteryEvent", BatteryLevel.HEALTHY, BatteryLevel.LOW, 13.9,
         pytest.approx(battery_status(voltage=13.9, charger=6).percent)),
        ("ChargerEvent", "charging", "discharging", None),
        ("BatteryEvent", BatteryLevel.LOW, BatteryLevel.HEALTHY, 16.0,
         pytest.approx(85.606, abs=0.01)),
    ]  # fmt: skip
    assert {type(e) for e in events} == {
        BumperEvent,
        CliffEvent,
        WheelDropEvent,
        ButtonEvent,
        ChargerEvent,
        BatteryEvent,
    }
