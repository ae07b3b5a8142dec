"""Device health checks for the tree's guard (``/robot/health``)."""

from __future__ import annotations

import time
from collections.abc import Callable


class DebouncedHealth:
    """Unhealthy only after ``check()`` has been false for ``grace_s`` without a break.

    A serial link that misses one 20 ms frame under load is ``stale`` for a moment; the robot
    should stop for a lost base, not for a blip (the driver's own watchdog stops the wheels
    after 0.6 s without commands anyway).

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


def base_streaming(base: object) -> Callable[[], bool]:
    """The Kobuki driver's link is streaming (debounced)."""
    return DebouncedHealth(lambda: base.connection.state == "streaming")


def listener_alive(listener: object, *, clock: Callable[[], float] = time.monotonic
                   ) -> Callable[[], bool]:
    """The speech listener's thread is running (debounced): a dead one leaves the robot deaf.

    Args:
        listener: the ``vgpn_bt.speech.listener.Listener``.
        clock: monotonic seconds.
    """
    return DebouncedHealth(lambda: listener.running, clock=clock)
