"""Drive a square closed-loop on odometry: the Kobuki demo and an end-to-end driver check.

Each side is "turn on the spot to face the next corner, then drive to it": both phases are
proportional controllers on the odometry pose with speed limits, a creep speed near the goal and
an acceleration limit, so the same code is safe on a real base. Works with anything that has
``set_velocity(linear, angular)`` and ``odometry()`` (the ``KobukiDriver``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

from drivers.kobuki.kinematics import wrap_angle
from drivers.kobuki.odometry import Odometry


@dataclass(frozen=True)
class SquareResult:
    """Attributes:
    start, end: odometry poses (x, y, theta) before and after.
    duration_s: wall time of the whole square.
    corners: the odometry pose reached at each corner.
    """

    start: tuple[float, float, float]
    end: tuple[float, float, float]
    duration_s: float
    corners: tuple[tuple[float, float, float], ...]


class SquareDriver:
    """Closed-loop square on odometry.

    Args:
        base: has ``set_velocity(linear, angular)`` and ``odometry() -> Odometry``.
        side_m: side length; positive sides turn left (counter-clockwise square).
        linear_speed: cruise speed m/s.
        angular_speed: turning speed rad/s.
        acceleration: m/s^2 limit on changes of the linear command (angular: 4x in rad/s^2).
        period_s: control period.
        position_tolerance_m, heading_tolerance_rad: when a phase is done.
        on_tick: called with the odometry every control step (e.g. to print once a second).
    """

    def __init__(
        self,
        base,
        *,
        side_m: float = 1.0,
        linear_speed: float = 0.3,
        angular_speed: float = 1.2,
        acceleration: float = 1.0,
        period_s: float = 0.02,
        position_tolerance_m: float = 0.003,
        heading_tolerance_rad: float = math.radians(0.3),
        on_tick: Callable[[Odometry], None] | None = None,
    ) -> None:
        self.base = base
        self.side_m = side_m
        self.linear_speed = linear_speed
        self.angular_speed = angular_speed
        self.acceleration = acceleration
        self.period_s = period_s
        self.position_tolerance_m = position_tolerance_m
        self.heading_tolerance_rad = heading_tolerance_rad
        self.on_tick = on_tick
        self._command = (0.0, 0.0)

    def run(self, *, timeout_s: float = 120.0) -> SquareResult:
        """Drive the square and stop.

        Raises:
            TimeoutError: if it takes longer than ``timeout_s`` (the base is stopped first).
        """
        started = time.monotonic()
        self._deadline = started + timeout_s
        odometry = self.base.odometry()
        start = (odometry.x, odometry.y, odometry.theta)
        corners = []
        x, y, heading = start
        try:
            for _ in range(4):
                x += self.side_m * math.cos(heading)
                y += self.side_m * math.sin(heading)
                self._turn_to(math.atan2(y - self.base.odometry().y, x - self.base.odometry().x))
                self._drive_to(x, y)
                pose = self.base.odometry()
                corners.append((pose.x, pose.y, pose.theta))
                heading = wrap_angle(heading + math.copysign(math.pi / 2.0, self.side_m))
            self._turn_to(start[2])
        finally:
            self.base.set_velocity(0.0, 0.0)
        end = self.base.odometry()
        return SquareResult(start, (end.x, end.y, end.theta), time.monotonic() - started,
                            tuple(corners))  # fmt: skip

    def _turn_to(self, heading: float) -> None:
        while True:
            odometry = self._tick()
            error = wrap_angle(heading - odometry.theta)
            if abs(error) < self.heading_tolerance_rad:
                self._send(0.0, 0.0, ramp=False)
                self._settle()
                return
            rate = max(0.1, min(self.angular_speed, 4.0 * abs(error)))
            self._send(0.0, math.copysign(rate, error))

    def _drive_to(self, x: float, y: float) -> None:
        odometry = self.base.odometry()
        direction = math.atan2(y - odometry.y, x - odometry.x)
        while True:
            odometry = self._tick()
            dx, dy = x - odometry.x, y - odometry.y
            remaining = dx * math.cos(direction) + dy * math.sin(direction)
            if remaining < self.position_tolerance_m:
                self._send(0.0, 0.0, ramp=False)
                self._settle()
                return
            speed = max(0.03, min(self.linear_speed, 2.5 * remaining))
            bearing = math.atan2(dy, dx) if remaining > 0.05 else direction
            self._send(speed, max(-0.5, min(0.5, 2.0 * wrap_angle(bearing - odometry.theta))))

    def _tick(self) -> Odometry:
        if time.monotonic() > self._deadline:
            raise TimeoutError("the square took too long; the base was stopped")
        time.sleep(self.period_s)
        odometry = self.base.odometry()
        if self.on_tick is not None:
            self.on_tick(odometry)
        return odometry

    def _settle(self) -> None:
        """Hold zero for a few frames so that the last motion is in the odometry."""
        for _ in range(3):
            self._tick()
            self.base.set_velocity(0.0, 0.0)

    def _send(self, linear: float, angular: float, *, ramp: bool = True) -> None:
        if ramp:
            step = self.acceleration * self.period_s
            last_linear, last_angular = self._command
            linear = max(last_linear - step, min(last_linear + step, linear))
            angular = max(last_angular - 4 * step, min(last_angular + 4 * step, angular))
        self._command = (linear, angular)
        self.base.set_velocity(linear, angular)
