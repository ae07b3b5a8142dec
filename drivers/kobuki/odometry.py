"""Wheel odometry from encoder ticks, heading from the gyro (fact sheet §7).

Encoder deltas are taken modulo 2^16 and read as int16 (wrap and reverse driving both work as
long as a wheel turns less than 32768 ticks, about 2.8 m, between two frames). By default the
heading is the firmware's gyro heading minus the first reading (re-captured on reset), as
kobuki_core and kobuki_ros do; with ``use_imu_heading=False`` it is integrated from the encoders.
Positions are integrated with the mid-point heading of each step.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

from drivers.kobuki.kinematics import TICK_TO_M, WHEELBASE_M, wrap_angle


@dataclass(frozen=True)
class Odometry:
    """The base's pose in its odometry frame and its velocities.

    Attributes:
        x, y: position in metres.
        theta: heading in radians, wrapped to [-pi, pi).
        linear_velocity: m/s along the base's x axis.
        angular_velocity: rad/s, positive counter-clockwise.
        stamp: host monotonic time (s) of the frame this comes from (0.0 before any frame).
    """

    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0
    linear_velocity: float = 0.0
    angular_velocity: float = 0.0
    stamp: float = 0.0


def encoder_delta(current: int, previous: int) -> int:
    """Ticks travelled between two uint16 encoder readings, as a signed int16."""
    return ((current - previous + 0x8000) & 0xFFFF) - 0x8000


class DiffDriveOdometry:
    """Integrates encoder (and gyro) readings into an :class:`Odometry` (thread-safe).

    Args:
        use_imu_heading: take the heading and yaw rate from the gyro (default) rather than
            from the encoder difference.
    """

    def __init__(self, *, use_imu_heading: bool = True) -> None:
        self.use_imu_heading = use_imu_heading
        self._lock = threading.Lock()
        self._previous: tuple[int, int, int] | None = None
        self._gyro_offset: float | None = None
        self._gyro_angle: float | None = None
        self._pose = Odometry()

    @property
    def pose(self) -> Odometry:
        with self._lock:
            return self._pose

    def update(
        self,
        *,
        timestamp_ms: int,
        left_encoder: int,
        right_encoder: int,
        stamp: float,
        gyro_angle: float | None = None,
        gyro_rate: float | None = None,
    ) -> Odometry:
        """Add one feedback frame.

        Args:
            timestamp_ms: the firmware's uint16 millisecond clock.
            left_encoder, right_encoder: uint16 accumulated ticks.
            stamp: host monotonic time of the frame.
            gyro_angle: the firmware heading in radians (not offset-corrected), if in the frame.
            gyro_rate: the firmware yaw rate in rad/s, if in the frame.

        Returns:
            The updated odometry.
        """
        with self._lock:
            if gyro_angle is not None:
                self._gyro_angle = gyro_angle
                if self._gyro_offset is None:
                    self._gyro_offset = gyro_angle
            pose = self._pose
            if self._previous is None:
                self._previous = (timestamp_ms, left_encoder, right_encoder)
                self._pose = Odometry(pose.x, pose.y, self._heading(pose.theta, 0.0), 0.0, 0.0,
                                      stamp)  # fmt: skip
                return self._pose
            last_ms, last_left, last_right = self._previous
            self._previous = (timestamp_ms, left_encoder, right_encoder)
            left = encoder_delta(left_encoder, last_left) * TICK_TO_M
            right = encoder_delta(right_encoder, last_right) * TICK_TO_M
            distance = (left + right) / 2.0
            theta = self._heading(pose.theta, (right - left) / WHEELBASE_M)
            turned = wrap_angle(theta - pose.theta)
            middle = pose.theta + turned / 2.0
            x = pose.x + distance * math.cos(middle)
            y = pose.y + distance * math.sin(middle)
            dt = encoder_delta(timestamp_ms, last_ms) / 1000.0
            linear, angular = pose.linear_velocity, pose.angular_velocity
            if dt > 0:
                linear = distance / dt
                angular = turned / dt
            if self.use_imu_heading and gyro_rate is not None:
                angular = gyro_rate
            self._pose = Odometry(x, y, theta, linear, angular, stamp)
            return self._pose

    def reset(self) -> None:
        """Back to (0, 0, 0); the gyro offset is re-captured from the latest gyro reading."""
        with self._lock:
            self._gyro_offset = self._gyro_angle
            self._pose = Odometry(stamp=self._pose.stamp)

    def _heading(self, previous: float, encoder_turn: float) -> float:
        if self.use_imu_heading and self._gyro_angle is not None:
            return wrap_angle(self._gyro_angle - self._gyro_offset)
        return wrap_angle(previous + encoder_turn)
