"""Typed edge events and the detector that raises each exactly once per edge (KC event_manager).

The detector starts from "nothing pressed, nothing detected", as kobuki_core does, so a bumper
already pressed when the stream starts gives one ``pressed`` event. The battery level and the
charger state give one event on the first reading and one on every change after that.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from drivers.kobuki.battery import BatteryLevel, BatteryStatus
from drivers.kobuki.feedback import BasicSensorData, CliffADC

_SIDES = ((0x01, "right"), (0x02, "centre"), (0x04, "left"))
_WHEELS = ((0x01, "right"), (0x02, "left"))


@dataclass(frozen=True)
class BumperEvent:
    bumper: str  # "left", "centre" or "right"
    pressed: bool
    stamp: float


@dataclass(frozen=True)
class CliffEvent:
    sensor: str  # "left", "centre" or "right"
    detected: bool
    adc: int | None  # the sensor's ADC reading in the same frame, when present
    stamp: float


@dataclass(frozen=True)
class WheelDropEvent:
    wheel: str  # "left" or "right"
    dropped: bool
    stamp: float


@dataclass(frozen=True)
class ButtonEvent:
    button: int  # 0, 1 or 2 (B0..B2)
    pressed: bool
    stamp: float


@dataclass(frozen=True)
class ChargerEvent:
    previous: str | None  # "discharging", "charging", "charged" (None: first reading)
    state: str
    source: str | None  # "adapter", "dock" or None
    stamp: float


@dataclass(frozen=True)
class BatteryEvent:
    previous: BatteryLevel | None  # None: first reading
    level: BatteryLevel
    voltage: float
    percent: float
    stamp: float


@dataclass(frozen=True)
class ConnectionEvent:
    previous: str
    state: str  # disconnected / connecting / identifying / streaming / stale / faulted
    reason: str
    stamp: float


KobukiEvent = (
    BumperEvent | CliffEvent | WheelDropEvent | ButtonEvent | ChargerEvent | BatteryEvent
    | ConnectionEvent
)  # fmt: skip


class EdgeDetector:
    """Turns successive sensor readings into edge events."""

    def __init__(self) -> None:
        self._bumper = self._cliff = self._wheel_drop = self._buttons = 0
        self._charger: tuple[str, str | None] | None = None
        self._battery: BatteryLevel | None = None

    def feed(
        self,
        basic: BasicSensorData,
        *,
        battery: BatteryStatus,
        cliff_adc: CliffADC | None,
        stamp: float,
    ) -> list:
        """Events for the change from the previous reading to this one, in a fixed order."""
        events: list = []
        for bit, side in _SIDES:
            if (basic.bumper ^ self._bumper) & bit:
                events.append(BumperEvent(side, bool(basic.bumper & bit), stamp))
        for bit, side in _SIDES:
            if (basic.cliff ^ self._cliff) & bit:
                adc = None
                if cliff_adc is not None:
                    adc = {"right": cliff_adc.right, "centre": cliff_adc.central,
                           "left": cliff_adc.left}[side]  # fmt: skip
                events.append(CliffEvent(side, bool(basic.cliff & bit), adc, stamp))
        for bit, wheel in _WHEELS:
            if (basic.wheel_drop ^ self._wheel_drop) & bit:
                events.append(WheelDropEvent(wheel, bool(basic.wheel_drop & bit), stamp))
        for index in range(3):
            if (basic.buttons ^ self._buttons) & (1 << index):
                events.append(ButtonEvent(index, bool(basic.buttons & (1 << index)), stamp))
        charger = (battery.charger, battery.source)
        if charger != self._charger:
            previous = self._charger[0] if self._charger else None
            events.append(ChargerEvent(previous, battery.charger, battery.source, stamp))
        if battery.level != self._battery:
            events.append(BatteryEvent(self._battery, battery.level, battery.voltage,
                                       battery.percent, stamp))  # fmt: skip
        self._bumper, self._cliff = basic.bumper, basic.cliff
        self._wheel_drop, self._buttons = basic.wheel_drop, basic.buttons
        self._charger, self._battery = charger, battery.level
        return events


def notify(listeners: Iterable[Callable[[object], None]], event: object) -> None:
    """Call each listener with ``event``; one that raises is logged and the others still hear."""
    for listener in listeners:
        try:
            listener(event)
        except Exception:
            logging.getLogger(__name__).exception("kobuki listener %r failed on %r",
                                                  listener, event)
