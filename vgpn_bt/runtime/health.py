"""Device health checks for the tree's guard (``/robot/health``)."""

from __future__ import annotations

import time
from collections.abc import Callable


class DebouncedHealth:
    """Unhealthy only after ``check()`` has been false for ``grace_s`` without a break.

    A device that misses a beat under load (a camera frame late) is failing for a moment; the
    robot should stop for a lost device, not for a blip.

    Args:
        check: returns True while the device is usable.
        grace_s: how long a failing check is tolerated.
        clock: monotonic seconds.
    """

    def __init__(self, check: Callable[[], bool], *, grace_s: float = 0.5,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.check = check
        self.grace_s = grace_s
        self.clock = clock
        self._failing_since: float | None = None

    def __call__(self) -> bool:
        if self.check():
            self._failing_since = None
            return True
        now = self.clock()
        if self._failing_since is None:
            self._failing_since = now
        return now - self._failing_since < self.grace_s


def base_streaming(base: object, *, grace_s: float,
                   clock: Callable[[], float] = time.monotonic) -> Callable[[], bool]:
    """The Kobuki driver's link is usable: streaming, or stale for less than ``grace_s`` since
    its last good frame (a blip). A port that went away (disconnected, reopening, identifying)
    or a faulted link is unusable at once: the operating system, not a timer, said so.

    Args:
        base: the ``KobukiDriver`` (``connection.state``, ``odometry().stamp``).
        grace_s: how long after the last good frame a stale link still counts as usable;
            the builder gives half the navigation's ``odometry_timeout_s``, so that the guard
            has faulted the robot ("my base is not working") before a goal gives up on the
            silent base (which the motion leaves would explain as "I can't get there").
        clock: monotonic seconds, the clock the driver stamps frames with.
    """

    def usable() -> bool:
        state = base.connection.state
        if state == "streaming":
            return True
        if state != "stale":
            return False
        try:
            last_frame = base.odometry().stamp
        except Exception:  # noqa: BLE001 - a base that cannot even answer is not usable
            return False
        return clock() - last_frame < grace_s

    return usable


def listener_alive(listener: object, *, clock: Callable[[], float] = time.monotonic
                   ) -> Callable[[], bool]:
    """The speech listener hears: its source is not lost and its thread runs. A lost source
    (the microphone unplugged, being reopened) is unusable at once and usable again as soon as
    it reopens; a dead thread after the debounce. Either way the robot is deaf.

    Args:
        listener: the ``vgpn_bt.speech.listener.Listener``.
        clock: monotonic seconds.
    """
    thread_alive = DebouncedHealth(lambda: listener.running, clock=clock)

    def usable() -> bool:
        return thread_alive() and not listener.source_lost

    return usable
