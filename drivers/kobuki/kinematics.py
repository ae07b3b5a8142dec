"""Kobuki differential-drive constants and the (v, w) <-> (speed, radius) conversions (§5, §7)."""

from __future__ import annotations

import math

WHEELBASE_M = 0.230
WHEEL_RADIUS_M = 0.035
TICK_TO_M = 0.000085292090497737556558
M_TO_TICK = 1.0 / TICK_TO_M
MAX_LINEAR_M_S = 0.7
MAX_ANGULAR_RAD_S = math.pi

_INT16_MIN, _INT16_MAX = -32768, 32767
_BIAS_MM = WHEELBASE_M * 1000.0


def _clamp_int16(value: float) -> int:
    # C++ static_cast<short> after clamping: truncation toward zero.
    return int(max(_INT16_MIN, min(_INT16_MAX, value)))


def velocity_to_arc(linear: float, angular: float) -> tuple[int, int]:
    """kobuki_core's ``DiffDrive::velocityCommands``: (v m/s, w rad/s) -> (speed mm/s, radius mm).

    The cases are checked in kobuki_core's order; the speed is computed from the unclamped
    radius and both values are then clamped to int16 and truncated toward zero.

    Args:
        linear: forward velocity in m/s.
        angular: yaw rate in rad/s, positive counter-clockwise.

    Returns:
        (speed, radius) for a base-control command.

    Raises:
        ValueError: if either input is not finite (a robot must not move on nonsense).
    """
    if not (math.isfinite(linear) and math.isfinite(angular)):
        raise ValueError(f"velocity must be finite, got linear={linear}, angular={angular}")
    if abs(angular) < 1e-4:
        return _clamp_int16(1000.0 * linear), 0
    radius = 1000.0 * linear / angular
    if abs(linear) < 1e-4 or abs(radius) <= 1.0:
        return _clamp_int16(_BIAS_MM * angular / 2.0), 1
    if radius > 0:
        speed = (radius + _BIAS_MM / 2.0) * angular
    else:
        speed = (radius - _BIAS_MM / 2.0) * angular
    return _clamp_int16(speed), _clamp_int16(radius)


def arc_to_velocity(speed: int, radius: int) -> tuple[float, float]:
    """The firmware's reading of a base-control command: (speed, radius) -> (v m/s, w rad/s).

    R = 0 is a straight line, R = 1 a spin in place with ``speed`` = w*b/2; otherwise ``speed``
    is the outer wheel's speed and w = speed / (R + sign(R)*b/2).
    """
    if radius == 0:
        return speed / 1000.0, 0.0
    if radius == 1:
        return 0.0, 2.0 * speed / _BIAS_MM
    angular = speed / (radius + math.copysign(_BIAS_MM / 2.0, radius))
    return angular * radius / 1000.0, angular


def wheel_speeds(linear: float, angular: float) -> tuple[float, float]:
    """(left, right) wheel speeds in m/s for a body velocity."""
    half = WHEELBASE_M / 2.0
    return linear - angular * half, linear + angular * half


def wrap_angle(angle: float) -> float:
    """Wrap to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
