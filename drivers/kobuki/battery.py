"""Battery percentage and level from the basic sensor record (fact sheet §9, KC battery.cpp).

kobuki_core overwrites its global capacity with the present voltage whenever the charger says
"charged"; we keep the configured capacity instead, so that the percentage does not depend on
charging history.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from drivers.kobuki.feedback import (
    CHARGER_ADAPTER,
    CHARGER_CHARGED,
    CHARGER_CHARGING,
)

CAPACITY_V = 16.5
LOW_V = 14.0
DANGEROUS_V = 13.2


class BatteryLevel(StrEnum):
    """kobuki_core's battery levels, most to least charged."""

    MAXIMUM = "maximum"
    HEALTHY = "healthy"
    LOW = "low"
    DANGEROUS = "dangerous"


@dataclass(frozen=True)
class BatteryStatus:
    """Attributes:
    voltage: volts.
    percent: 0..100 (5 % at the dangerous voltage, 100 % at capacity).
    level: see :class:`BatteryLevel`.
    charger: "discharging", "charging" or "charged".
    source: "adapter", "dock", or None while discharging.
    """

    voltage: float
    percent: float
    level: BatteryLevel
    charger: str
    source: str | None


def charger_state(charger: int) -> tuple[str, str | None]:
    """(state, source) of the raw charger byte: 6 = dock charging, 22 = adapter charging..."""
    state = {CHARGER_CHARGING: "charging", CHARGER_CHARGED: "charged"}.get(
        charger & 0x0F, "discharging"
    )
    if state == "discharging":
        return state, None
    return state, "adapter" if charger & CHARGER_ADAPTER else "dock"


def battery_status(
    *,
    voltage: float,
    charger: int,
    capacity_v: float = CAPACITY_V,
    low_v: float = LOW_V,
    dangerous_v: float = DANGEROUS_V,
) -> BatteryStatus:
    """Percentage and level of the battery.

    Args:
        voltage: battery voltage in volts.
        charger: the raw charger byte of the basic sensor record.
        capacity_v, low_v, dangerous_v: the thresholds (kobuki_core defaults).

    Returns:
        The battery status.
    """
    percent = 5.0 + 95.0 * (voltage - dangerous_v) / (capacity_v - dangerous_v)
    percent = max(0.0, min(100.0, percent))
    state, source = charger_state(charger)
    if state == "charged":
        level = BatteryLevel.MAXIMUM
    elif voltage > low_v:
        level = BatteryLevel.HEALTHY
    elif voltage > dangerous_v:
        level = BatteryLevel.LOW
    else:
        level = BatteryLevel.DANGEROUS
    return BatteryStatus(voltage, percent, level, state, source)
