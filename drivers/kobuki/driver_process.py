"""The Kobuki driver in a process of its own, so that its reader and its stops keep the base's time.

Measured (``benchmarks/driver_timing.py``, 100 interactions with audio and the pose network): a
:class:`~drivers.kobuki.driver.KobukiDriver` in the robot's process shares the interpreter lock
with the speech decoder, the pose network and the plots, which hold it for long stretches; its
reader then left frames in the port for up to 1.3 s, and a bumper frame waited up to 0.2 s for
the driver's own stop. :class:`KobukiDriverProcess` runs the same KobukiDriver, unchanged, in a
child process (:mod:`drivers.child_process`) that does nothing else, and speaks its interface:

* commands (``set_velocity``, ``play_sound``...) and state (``snapshot``, ``odometry``) are
  requests to the child (a round trip of a fraction of a millisecond);
* edge events and connection changes reach ``add_listener`` callbacks on the host's event
  thread, in order; :attr:`connection` mirrors the child's state as of the latest change;
* everything that protects the base happens in the child without the host: the hazard stop,
  the watchdog (a host too busy or too silent to renew its command within 0.6 s gets its base
  stopped), the stale stop and the zero written on every fault; a host that dies closes the
  sockets, and the child stops the base and exits.
"""

from __future__ import annotations

import logging
import threading
import time
from typing import Any

from drivers.child_process import ChildProcess, serve
from drivers.kobuki.driver import KobukiDriver
from drivers.kobuki.events import ConnectionEvent, notify
from drivers.kobuki.kinematics import velocity_to_arc

log = logging.getLogger(__name__)

#: KobukiDriver methods the host may call (each a request to the child).
_CALLS = frozenset({
    "start", "stop", "wait_until_streaming", "set_velocity", "odometry", "reset_odometry",
    "snapshot", "frame_timing", "play_sound", "play_tone", "set_led", "set_digital_outputs",
    "set_power_rail", "set_controller_gain", "request_controller_gain",
})  # fmt: skip
#: How long a command or a state request may wait for the child: beyond it the caller hears
#: ChildGone (the child's watchdog has stopped the base 0.6 s after the last command anyway).
_CONTROL_TIMEOUT_S = 1.0
_STOP_TIMEOUT_S = 5.0
#: Beyond the caller's own timeout, how long a wait_until_streaming request may take to answer.
_WAIT_MARGIN_S = 5.0
#: (first, longest) wait between attempts to start a driver process that died.
_RESTART_BACKOFF_S = (0.1, 2.0)


class ConnectionMirror:
    """The child's connection lifecycle as of the latest :class:`ConnectionEvent` (read-only).

    It trails the child by the event's trip (the child decides; the host is told).
    """

    def __init__(self) -> None:
        self.state = "disconnected"
        self.reason = ""
        self._changed = threading.Condition()

    def update(self, event: ConnectionEvent) -> None:
        with self._changed:
            self.state, self.reason = event.state, event.reason
            self._changed.notify_all()

    def wait_for(self, state: str, timeout: float) -> bool:
        """Whether the mirror shows ``state`` within ``timeout`` seconds."""
        with self._changed:
            return self._changed.wait_for(lambda: self.state == state, timeout)


class KobukiDriverProcess:
    """A :class:`KobukiDriver` in a child process, with the same interface.

    Args:
        port: device path or pyserial URL (default ``/dev/kobuki``).
        **options: KobukiDriver's keyword arguments (watchdog_s, stale_after_s...).
    """

    def __init__(self, port: str = "/dev/kobuki", **options: Any) -> None:
        self.port = port
        self.connection = ConnectionMirror()
        self._listeners: list = []
        self._listeners_lock = threading.Lock()
        self._closing = threading.Event()
        self._child = ChildProcess(__name__, {"port": port, **options}, name="kobuki-driver",
                                   on_event=self._on_event, on_exit=self._on_child_exit,
                                   request_timeout_s=_CONTROL_TIMEOUT_S)

    # ----------------------------------------------------------------- lifecycle

    def start(self) -> KobukiDriverProcess:
        """Start the child and open the port there. Returns self.

        A no-op while running (after a fault the child's driver begins again).

        Raises:
            PortNotFound, PortPermissionDenied, PortOpenFailed: the port could not be opened
                (the child's error, of its own class); ChildGone: the child did not start.
        """
        self._closing.clear()
        if self._child.running:
            self._call("start", timeout_s=_STOP_TIMEOUT_S)
        else:
            self._child.start()
        return self

    def stop(self) -> None:
        """Send zero, close the port, stop the child (idempotent)."""
        self._closing.set()
        try:
            if self._child.running:
                self._call("stop", timeout_s=_STOP_TIMEOUT_S)
        finally:
            self._child.stop()

    def __enter__(self) -> KobukiDriverProcess:
        return self.start()

    def __exit__(self, *exc_info) -> None:
        self.stop()

    def wait_until_streaming(self, timeout: float = 5.0) -> None:
        """Block until the child's connection is ``streaming`` and :attr:`connection` shows it
        (the child's errors, see :meth:`KobukiDriver.wait_until_streaming`)."""
        self._call("wait_until_streaming", timeout, timeout_s=timeout + _WAIT_MARGIN_S)
        self.connection.wait_for("streaming", _WAIT_MARGIN_S)  # its event may still be on its way

    # ----------------------------------------------------------------- commands and state

    def set_velocity(self, linear: float, angular: float) -> None:
        """See :meth:`KobukiDriver.set_velocity`; a non-finite value is refused here first."""
        velocity_to_arc(linear, angular)
        self._call("set_velocity", float(linear), float(angular))

    def __getattr__(self, name: str) -> Any:
        if name in _CALLS:
            return lambda *args, **kwargs: self._call(name, *args, **kwargs)
        raise AttributeError(f"{type(self).__name__} has no attribute {name!r}")

    @property
    def pid(self) -> int | None:
        """The child's process id (None when it is not running)."""
        return self._child.pid

    def add_listener(self, callback) -> None:
        """``callback(event)`` for every edge event and connection change (the event thread)."""
        with self._listeners_lock:
            self._listeners.append(callback)

    def remove_listener(self, callback) -> None:
        with self._listeners_lock:
            self._listeners.remove(callback)

    def _call(self, name: str, *args: Any, timeout_s: float | None = None, **kwargs: Any) -> Any:
        options = {} if timeout_s is None else {"timeout_s": timeout_s}
        return self._child.request("call", name, args, kwargs, **options)

    def _on_child_exit(self) -> None:
        """The driver's process died (the event thread): the link is gone, say so, and start
        another, which stops the base as soon as it has the port (zero while identifying)."""
        event = ConnectionEvent(self.connection.state, "disconnected",
                                "the driver's process exited", time.monotonic())
        self._on_event(event)
        threading.Thread(target=self._restart, name="kobuki-driver-restart", daemon=True).start()

    def _restart(self) -> None:
        backoff = _RESTART_BACKOFF_S[0]
        while not self._closing.wait(backoff):
            try:
                self._child.start()
                return
            except Exception as error:  # noqa: BLE001 - keep trying until stopped
                log.warning("restarting the Kobuki driver's process: %s", error)
                backoff = min(2.0 * backoff, _RESTART_BACKOFF_S[1])

    def _on_event(self, event: object) -> None:
        if isinstance(event, ConnectionEvent):
            self.connection.update(event)
        with self._listeners_lock:
            listeners = list(self._listeners)
        notify(listeners, event)


def _build(options: dict, emit) -> tuple[KobukiDriver, str]:
    driver = KobukiDriver(options.pop("port"), **options)
    driver.add_listener(emit)
    driver.start()
    return driver, driver.port


def _answer(driver: KobukiDriver, kind: str, name: str, args: tuple, kwargs: dict) -> Any:
    if kind == "call" and name in _CALLS:
        result = getattr(driver, name)(*args, **kwargs)
        return None if result is driver else result  # start() returns the driver itself
    raise ValueError(f"unknown request {kind} {name!r}")


if __name__ == "__main__":
    raise SystemExit(serve(_build, _answer, KobukiDriver.stop))
