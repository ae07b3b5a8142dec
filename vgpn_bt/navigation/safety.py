"""The safety monitor: bumper, cliff and wheel drop stop the base at once, then back it off.

It sits between whoever drives (the navigation service, a teleop) and the base, like the
Kobuki safety controller feeding a velocity multiplexer above navigation (fact sheet §10):

| condition (priority order)        | command                      |
|-----------------------------------|------------------------------|
| either wheel dropped              | v = 0, ω = 0 (held)          |
| centre bumper or centre cliff     | v = -0.1 m/s, ω = 0          |
| left bumper or left cliff         | v = -0.1 m/s, ω = -0.4 rad/s |
| right bumper or right cliff       | v = -0.1 m/s, ω = +0.4 rad/s |

The first edge is answered from the driver's event callback with an immediate zero command,
before anything else runs; the monitor's own 10 Hz thread then sends the back-off while the
condition holds and for ``extend_s`` after it clears (kobuki_ros'
``time_to_extend_bump_cliff_events``, default 0 there; 0.5 s here so that a bumper released by
the first millimetre of reversing still leaves a gap). While active, commands from the driver
of the robot are dropped.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from drivers.kobuki.events import BumperEvent, CliffEvent, WheelDropEvent

log = logging.getLogger(__name__)


class Base(Protocol):
    """What navigation needs from a base (the KobukiDriver offers all of it)."""

    def set_velocity(self, linear: float, angular: float) -> None: ...

    def odometry(self) -> Any: ...

    def snapshot(self) -> Any: ...

    def add_listener(self, callback: Callable[[object], None]) -> None: ...


@dataclass(frozen=True)
class SafetyTrip:
    """A hazard that stopped the base.

    Args:
        kind: "bumper", "cliff" or "wheel_drop".
        side: "left", "centre", "right" (wheel drop: "left"/"right").
        stamp: host monotonic time of the event.
    """

    kind: str
    side: str
    stamp: float


class SafetyMonitor:
    """Stops and backs off the base on bumper/cliff/wheel-drop events; gates other commands.

    Args:
        base: the base (events via ``add_listener``; commands via ``set_velocity``).
        backoff_speed: reversing speed (m/s, positive number).
        backoff_turn: turning rate while reversing from a side hit (rad/s).
        extend_s: how long to keep backing off after the condition clears.
        rate_hz: the back-off command rate.
    """

    def __init__(
        self,
        base: Base,
        *,
        backoff_speed: float = 0.1,
        backoff_turn: float = 0.4,
        extend_s: float = 0.5,
        rate_hz: float = 10.0,
    ) -> None:
        self.base = base
        self.backoff_speed = backoff_speed
        self.backoff_turn = backoff_turn
        self.extend_s = extend_s
        self.period = 1.0 / rate_hz
        self._lock = threading.RLock()
        self._bumpers: set[str] = set()
        self._cliffs: set[str] = set()
        self._dropped: set[str] = set()
        self._last_side = "centre"
        self._clear_at = 0.0
        self._trip_listeners: list[Callable[[SafetyTrip], None]] = []
        self.trips: list[SafetyTrip] = []
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # -- lifecycle --------------------------------------------------------------------

    def start(self) -> SafetyMonitor:
        """Subscribe to the base's events and start the back-off thread. Returns self."""
        if self._thread is None:
            self.base.add_listener(self.on_event)
            self._stop.clear()
            self._thread = threading.Thread(target=self._run, name="safety", daemon=True)
            self._thread.start()
        return self

    def stop(self) -> None:
        """Stop the thread and unsubscribe."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
            self._thread = None
        remove = getattr(self.base, "remove_listener", None)
        if remove is not None:
            remove(self.on_event)

    def add_trip_listener(self, callback: Callable[[SafetyTrip], None]) -> None:
        """Call ``callback(trip)`` (on the driver's thread) whenever a hazard stops the base."""
        self._trip_listeners.append(callback)

    # -- state ------------------------------------------------------------------------

    @property
    def hazard(self) -> bool:
        """A bumper pressed, a cliff seen or a wheel dropped, right now."""
        with self._lock:
            return bool(self._bumpers or self._cliffs or self._dropped)

    @property
    def wheel_dropped(self) -> bool:
        """A wheel is off the floor (the base stays stopped until it is back)."""
        with self._lock:
            return bool(self._dropped)

    @property
    def active(self) -> bool:
        """The monitor owns the base: a hazard now, or the back-off extension running."""
        with self._lock:
            return self.hazard or time.monotonic() < self._clear_at

    def command(self) -> tuple[float, float]:
        """The safety controller's command for the current condition."""
        with self._lock:
            if self._dropped:
                return 0.0, 0.0
            sides = self._bumpers | self._cliffs
            side = "centre" if "centre" in sides else next(iter(sides), self._last_side)
        if side == "left":
            return -self.backoff_speed, -self.backoff_turn
        if side == "right":
            return -self.backoff_speed, self.backoff_turn
        return -self.backoff_speed, 0.0

    # -- the velocity gate ------------------------------------------------------------

    def set_velocity(self, linear: float, angular: float) -> bool:
        """Forward a command to the base unless the monitor is active.

        Returns:
            True when it was sent.
        """
        with self._lock:
            if self.active:
                return False
            self.base.set_velocity(linear, angular)
            return True

    # -- events -----------------------------------------------------------------------

    def on_event(self, event: object) -> None:
        """The base's listener: update the hazards; stop at once on a new one."""
        trip = None
        with self._lock:
            if isinstance(event, BumperEvent):
                trip = self._update(
                    self._bumpers, event.bumper, event.pressed, "bumper", event.stamp
                )
            elif isinstance(event, CliffEvent):
                trip = self._update(
                    self._cliffs, event.sensor, event.detected, "cliff", event.stamp
                )
            elif isinstance(event, WheelDropEvent):
                trip = self._update(
                    self._dropped, event.wheel, event.dropped, "wheel_drop", event.stamp
                )
            else:
                return
            if trip is not None:
                self.base.set_velocity(0.0, 0.0)
                self.trips.append(trip)
            if not self.hazard:
                self._clear_at = time.monotonic() + self.extend_s
        if trip is not None:
            log.warning("safety: %s %s: stopping", trip.kind, trip.side)
            for listener in list(self._trip_listeners):
                try:
                    listener(trip)
                except Exception:
                    log.exception("safety trip listener %r failed", listener)

    def _update(
        self, flags: set[str], side: str, on: bool, kind: str, stamp: float
    ) -> SafetyTrip | None:
        if on:
            new = side not in flags
            flags.add(side)
            self._last_side = side
            return SafetyTrip(kind=kind, side=side, stamp=stamp) if new else None
        flags.discard(side)
        return None

    def _run(self) -> None:
        was_active = False
        while not self._stop.wait(self.period):
            with self._lock:
                active = self.active
                if active:
                    self.base.set_velocity(*self.command())
                elif was_active:
                    self.base.set_velocity(0.0, 0.0)
            was_active = active
