"""An object served from a child process of its own: requests over one socket, events over another.

A device whose timing must not depend on the host's Python (the Kobuki driver's reader and its
safety stops; the fake Kobuki's 20 ms stream) runs in ``python -m <module>``: a plain subprocess,
not :mod:`multiprocessing`'s spawn, which re-imports the caller's main script. The host side is a
:class:`ChildProcess`; the child's ``main`` calls :func:`serve`.

* **requests**: ``request(kind, name, args, kwargs)`` -> the child's ``answer(...)``, or its
  exception raised again in the host (a :class:`RemoteError` unless :func:`register_error`
  named the class);
* **events**: the child's ``emit(event)`` never blocks the child (a queue and a sender thread);
  the host's ``on_event`` runs on a thread of its own, in order;
* **logs**: the child's log records (INFO and above) are logged again in the host, under the
  same logger names, so they land wherever the host's logging sends its own;
* if the host dies, the child sees its sockets close and stops; if the child dies, requests
  raise :class:`ChildGone`.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import logging
import queue
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any

log = logging.getLogger(__name__)

START_TIMEOUT_S = 30.0
REQUEST_TIMEOUT_S = 10.0


@dataclass(frozen=True)
class LogLine:
    """A log record of the child's, on its way to the host's logging."""

    logger: str
    level: int
    message: str


class _ForwardLogs(logging.Handler):
    def __init__(self, emit: Callable[[Any], None]) -> None:
        super().__init__(level=logging.INFO)
        self._emit = emit

    def emit(self, record: logging.LogRecord) -> None:
        message = record.getMessage()
        if record.exc_info:
            message += "\n" + logging.Formatter().formatException(record.exc_info)
        self._emit(LogLine(record.name, record.levelno, message))


class ChildGone(RuntimeError):
    """The child process is not running (never started, stopped, or died)."""


class RemoteError(RuntimeError):
    """An exception in the child whose class the host does not rebuild."""


def encode_error(error: BaseException) -> tuple[str, str, dict]:
    """(``module:QualName``, message, picklable attributes): exceptions with custom constructors
    do not unpickle, so the class is named and rebuilt instead."""
    kind = type(error)
    fields = {key: value for key, value in vars(error).items()
              if isinstance(value, str | int | float | bool | tuple | type(None))}
    return f"{kind.__module__}:{kind.__qualname__}", str(error), fields


def decode_error(encoded: tuple[str, str, dict]) -> Exception:
    """The exception :func:`encode_error` described, of its own class (with its attributes)
    when that is an Exception, else a :class:`RemoteError`."""
    path, message, fields = encoded
    module_name, _, qualname = path.partition(":")
    try:
        kind: Any = importlib.import_module(module_name)
        for part in qualname.split("."):
            kind = getattr(kind, part)
    except (ImportError, AttributeError):
        kind = None
    if not (isinstance(kind, type) and issubclass(kind, Exception)):
        return RemoteError(f"{path}: {message}")
    error = kind.__new__(kind)
    Exception.__init__(error, message)  # the message as raised; no custom __init__ re-run
    vars(error).update(fields)
    return error


class ChildProcess:
    """The host's side of an object served by ``python -m module`` (see :func:`serve`).

    Args:
        module: the child's module (its ``main()`` calls :func:`serve`).
        options: sent to the child's ``build`` (picklable).
        name: for thread names and messages.
        on_event: called with each event the child emits (on the host's event thread).
        on_exit: called (on the event thread) when the child's end closes without
            :meth:`stop` having been asked: the child died.
        request_timeout_s: how long :meth:`request` waits for an answer unless told otherwise.
    """

    def __init__(self, module: str, options: dict, *, name: str,
                 on_event: Callable[[Any], None] | None = None,
                 on_exit: Callable[[], None] | None = None,
                 request_timeout_s: float = REQUEST_TIMEOUT_S) -> None:
        self.module = module
        self.name = name
        self.request_timeout_s = request_timeout_s
        self._options = options
        self._on_event = on_event
        self._on_exit = on_exit
        self._process: subprocess.Popen | None = None
        self._requests: Connection | None = None
        self._events: Connection | None = None
        self._lock = threading.Lock()
        self._sequence = 0
        self._stopping = False
        self._event_thread: threading.Thread | None = None

    @property
    def running(self) -> bool:
        return self._process is not None and self._process.poll() is None

    @property
    def pid(self) -> int | None:
        return None if self._process is None else self._process.pid

    def start(self) -> Any:
        """Start the child (a dead one's remains are cleared first); returns what its
        ``build`` reported as ready.

        Raises:
            the child's exception if ``build`` failed (rebuilt in this process), or
            ChildGone: it exited or did not come up within START_TIMEOUT_S.
        """
        if self._process is not None:
            self.stop()
        self._stopping = False
        requests_ours, requests_theirs = socket.socketpair()
        events_ours, events_theirs = socket.socketpair()
        fds = (requests_theirs.fileno(), events_theirs.fileno())
        self._process = subprocess.Popen(
            [sys.executable, "-m", self.module, "--requests-fd", str(fds[0]),
             "--events-fd", str(fds[1])],
            pass_fds=fds, stdin=subprocess.DEVNULL,
        )  # fmt: skip
        requests_theirs.close()
        events_theirs.close()
        self._requests = Connection(requests_ours.detach())
        self._events = Connection(events_ours.detach())
        self._event_thread = threading.Thread(target=self._dispatch_events, daemon=True,
                                              args=(self._events,), name=f"{self.name}-events")
        self._event_thread.start()
        try:
            self._requests.send(self._options)
            if not self._requests.poll(START_TIMEOUT_S):
                raise ChildGone(f"{self.name} did not start in {START_TIMEOUT_S:.0f} s")
            status, value = self._requests.recv()
        except (EOFError, OSError):
            self.stop()
            raise ChildGone(f"{self.name} exited while starting") from None
        except ChildGone:
            self.stop()
            raise
        if status != "ready":
            self.stop()
            raise decode_error(value)
        return value

    def request(self, kind: str, name: str, args: tuple = (), kwargs: dict | None = None,
                *, timeout_s: float | None = None) -> Any:
        """Ask the child; its answer, or its exception raised here.

        Each request is numbered: the late answer of one that timed out is dropped, never
        taken for the answer of the next.

        Raises:
            ChildGone: the child is not running or did not answer within ``timeout_s``.
        """
        with self._lock:
            conn = self._requests
            if conn is None:
                raise ChildGone(f"{self.name} is not running")
            self._sequence += 1
            timeout_s = self.request_timeout_s if timeout_s is None else timeout_s
            deadline = time.monotonic() + timeout_s
            try:
                conn.send((self._sequence, kind, name, args, kwargs or {}))
                while True:
                    if not conn.poll(max(0.0, deadline - time.monotonic())):
                        raise ChildGone(f"{self.name} did not answer {name!r} in "
                                        f"{timeout_s:.1f} s")
                    sequence, status, value = conn.recv()
                    if sequence == self._sequence:
                        break
            except (EOFError, OSError) as error:
                raise ChildGone(f"{self.name} went away: {error}") from None
        if status == "error":
            raise decode_error(value)
        return value

    def stop(self, *, timeout_s: float = 3.0) -> None:
        """Ask the child to stop, wait for it (kill it if it does not), close the sockets.

        Safe from the event thread (an ``on_event`` or ``on_exit`` callback) too.
        """
        self._stopping = True
        process, self._process = self._process, None
        with self._lock:
            requests, self._requests = self._requests, None
            if requests is not None:
                with contextlib.suppress(OSError, EOFError):
                    requests.send((0, "stop", "", (), {}))
                    if requests.poll(timeout_s):
                        requests.recv()
                requests.close()
        if process is not None:
            try:
                process.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                log.warning("%s did not stop in %.1f s: killed", self.name, timeout_s)
                process.kill()
                process.wait(timeout=1.0)
        thread, self._event_thread = self._event_thread, None
        if thread is not None and thread is not threading.current_thread():
            thread.join(timeout=timeout_s)
        events, self._events = self._events, None
        if events is not None:
            events.close()

    def _dispatch_events(self, events: Connection) -> None:
        while True:
            try:
                event = events.recv()
            except (EOFError, OSError):
                break  # the child's end closed
            if isinstance(event, LogLine):
                logging.getLogger(event.logger).log(event.level, "%s", event.message)
                continue
            if self._on_event is None:
                continue
            try:
                self._on_event(event)
            except Exception:
                log.exception("%s: the event handler failed on %r", self.name, event)
        if not self._stopping and events is self._events and self._on_exit is not None:
            log.error("%s exited unexpectedly", self.name)
            try:
                self._on_exit()
            except Exception:
                log.exception("%s: the exit handler failed", self.name)


Build = Callable[[dict, Callable[[Any], None]], tuple[Any, Any]]
Answer = Callable[[Any, str, str, tuple, dict], Any]


def serve(build: Build, answer: Answer, close: Callable[[Any], None],
          argv: list[str] | None = None) -> int:
    """The child's main loop: build the object, answer requests, stop when told or orphaned.

    Args:
        build: ``build(options, emit) -> (obj, ready_value)``; ``emit(event)`` sends an event
            to the host without ever blocking the caller.
        answer: ``answer(obj, kind, name, args, kwargs) -> value`` for each request.
        close: ``close(obj)`` on the way out, whatever ended the loop.
        argv: the command line (default ``sys.argv[1:]``).
    """
    parser = argparse.ArgumentParser()
    parser.add_argument("--requests-fd", type=int, required=True)
    parser.add_argument("--events-fd", type=int, required=True)
    args = parser.parse_args(argv)
    requests = Connection(args.requests_fd)
    outbox: queue.SimpleQueue = queue.SimpleQueue()
    sender = threading.Thread(target=_send_events, args=(outbox, Connection(args.events_fd)),
                              name="events", daemon=True)
    sender.start()
    root = logging.getLogger()
    root.addHandler(_ForwardLogs(outbox.put))
    root.setLevel(logging.INFO)
    threading.excepthook = lambda hook: root.error(
        "thread %s died", hook.thread.name if hook.thread else "?",
        exc_info=(hook.exc_type, hook.exc_value, hook.exc_traceback))
    try:
        obj, ready = build(requests.recv(), outbox.put)
    except Exception as error:  # noqa: BLE001 - reported to the host, which raises it
        requests.send(("failed", encode_error(error)))
        return 1
    requests.send(("ready", ready))
    try:
        while True:
            try:
                sequence, kind, name, call_args, kwargs = requests.recv()
            except (EOFError, OSError):
                break  # the host is gone
            if kind == "stop":
                break
            try:
                reply = (sequence, "ok", answer(obj, kind, name, call_args, kwargs))
            except Exception as error:  # noqa: BLE001 - the host re-raises it
                reply = (sequence, "error", encode_error(error))
            requests.send(reply)
    finally:
        close(obj)
        outbox.put(None)
        sender.join(timeout=2.0)
        with contextlib.suppress(OSError, EOFError):
            requests.send((0, "stopped", None))
    return 0


def _send_events(outbox: queue.SimpleQueue, events: Connection) -> None:
    while (event := outbox.get()) is not None:
        try:
            events.send(event)
        except (OSError, EOFError):
            return  # the host is gone
    events.close()
