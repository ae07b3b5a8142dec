"""The fake Kobuki in a process of its own, so that its timing is the base's, not the host's.

A :class:`~drivers.kobuki.fake_firmware.FakeKobuki` run as a thread of the process it serves
shares that process's interpreter lock: while the host's Python is busy (the pose network, speech,
rendering) the fake is starved as well, streams late and bursts, and a host-side timing fault
looks like a base-side one. The real base streams every 20 ms whatever the host does; so does
:class:`FakeKobukiProcess`. It speaks the same interface as :class:`FakeKobuki`:

* :attr:`true_pose`, :attr:`commanded` and :attr:`moving` are read from a small memory-mapped
  file the child rewrites on every step and every command (a sequence counter makes each read
  consistent; cheap enough for a renderer to read every frame);
* fault injection (``set_bumper``, ``stream_noise``, ``disconnect``...) and the rest of the
  fake's state (``command_log``, ``frames_sent``...) go over a socket to the child.

The child is ``python -m drivers.kobuki.fake_process`` (a plain subprocess, not
:mod:`multiprocessing`'s spawn, which re-imports the caller's main script). The constructor takes
FakeKobuki's arguments; the ``collision`` callback must be picklable (it is sent to the child). If
the host dies, the child sees its socket close and stops.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import mmap
import os
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import threading
from multiprocessing.connection import Connection
from typing import Any

from drivers.kobuki.fake_firmware import FakeKobuki

#: FakeKobuki methods forwarded to the child as they are.
_CALLS = frozenset({
    "inject_garbage", "corrupt_checksums", "wrong_sub_payload_length", "pause_stream",
    "stream_noise", "disconnect", "set_firmware_version", "set_bumper", "set_cliff",
    "set_wheel_drop", "set_buttons", "set_charger", "set_battery_voltage",
})  # fmt: skip
#: FakeKobuki state read from the child (a copy, taken under the fake's lock).
_ATTRIBUTES = frozenset({
    "gp_output", "sounds", "commands_received", "last_command_time", "command_log",
    "frames_sent", "gains", "slave_name", "hazard_log", "log_commands",
})  # fmt: skip
_START_TIMEOUT_S = 30.0
_REQUEST_TIMEOUT_S = 10.0
_READ_ATTEMPTS = 1000  # a writer killed mid-write leaves the counter odd: do not spin for ever


class SharedBaseState:
    """The child's pose and command in a memory-mapped file: one writer, any number of readers.

    Layout: a sequence counter (odd while a write is under way), x, y, theta, speed, radius.
    """

    _LAYOUT = struct.Struct("<Q3d2i")

    def __init__(self, path: str, *, create: bool = False) -> None:
        if create:
            with open(path, "wb") as file:
                file.write(bytes(self._LAYOUT.size))
        with open(path, "r+b") as file:
            self._map = mmap.mmap(file.fileno(), self._LAYOUT.size)
        self._sequence = 0

    def write(self, pose: tuple[float, float, float], command: tuple[int, int]) -> None:
        self._sequence += 1  # odd: being written
        self._map[0:8] = struct.pack("<Q", self._sequence)
        self._map[8:] = self._LAYOUT.pack(0, *pose, *command)[8:]
        self._sequence += 1
        self._map[0:8] = struct.pack("<Q", self._sequence)

    def read(self) -> tuple[tuple[float, float, float], tuple[int, int]]:
        for _ in range(_READ_ATTEMPTS):
            sequence, x, y, theta, speed, radius = self._LAYOUT.unpack(self._map)
            if sequence % 2 == 0 and struct.unpack("<Q", self._map[0:8])[0] == sequence:
                break  # not torn by a write under way
        return (x, y, theta), (speed, radius)

    def close(self) -> None:
        self._map.close()


class FakeKobukiProcess:
    """A :class:`FakeKobuki` in a child process, with the same interface.

    Args:
        **options: FakeKobuki's keyword arguments (``link_dir`` is this object's own).
    """

    def __init__(self, **options: Any) -> None:
        if "link_dir" in options:
            raise TypeError("FakeKobukiProcess chooses its own link_dir")
        self._options = options
        self._link_dir = tempfile.mkdtemp(prefix="fake-kobuki-")
        self._state = SharedBaseState(os.path.join(self._link_dir, "state"), create=True)
        self._state.write(tuple(float(v) for v in options.get("pose", (0.0, 0.0, 0.0))), (0, 0))
        self._process: subprocess.Popen | None = None
        self._conn: Connection | None = None
        self._conn_lock = threading.Lock()

    # ----------------------------------------------------------------- lifecycle

    def start(self) -> FakeKobukiProcess:
        """Start the child and wait until its pty is there. Returns self.

        Raises:
            RuntimeError: the child did not come up (with its error, when it sent one).
        """
        if self._process is not None:
            return self
        ours, theirs = socket.socketpair()
        self._process = subprocess.Popen(
            [sys.executable, "-m", __name__, "--control-fd", str(theirs.fileno()),
             "--link-dir", self._link_dir],
            pass_fds=(theirs.fileno(),), stdin=subprocess.DEVNULL,
        )  # fmt: skip
        theirs.close()
        self._conn = Connection(ours.detach())
        self._conn.send(self._options)
        if not self._conn.poll(_START_TIMEOUT_S):
            self.stop()
            raise RuntimeError(f"the fake Kobuki did not start in {_START_TIMEOUT_S:.0f} s")
        status, detail = self._conn.recv()
        if status != "ready":
            self.stop()
            raise RuntimeError(f"the fake Kobuki did not start: {detail}")
        return self

    def stop(self) -> None:
        """Stop the child (the pty and the symlink go with it) and remove the link directory."""
        process, conn, self._process, self._conn = self._process, self._conn, None, None
        if conn is not None:
            with self._conn_lock, contextlib.suppress(OSError, EOFError):
                conn.send(("stop", "", ((), {})))
            conn.close()
        if process is not None:
            try:
                process.wait(timeout=3.0)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(timeout=1.0)
        shutil.rmtree(self._link_dir, ignore_errors=True)

    def __enter__(self) -> FakeKobukiProcess:
        return self.start()

    def __exit__(self, *exc_info) -> None:
        self.stop()

    # ----------------------------------------------------------------- state

    @property
    def port(self) -> str:
        """The path the host opens: a symlink to the child's current pty slave."""
        return os.path.join(self._link_dir, "kobuki")

    @property
    def true_pose(self) -> tuple[float, float, float]:
        """(x, y, theta) in the world frame, as of the child's latest step."""
        return self._state.read()[0]

    @property
    def commanded(self) -> tuple[int, int]:
        """The last base-control command the child received: (speed mm/s, radius mm)."""
        return self._state.read()[1]

    @property
    def moving(self) -> bool:
        return self.commanded[0] != 0

    @property
    def log_commands(self) -> bool:
        return self._request("get", "log_commands")

    @log_commands.setter
    def log_commands(self, enabled: bool) -> None:
        self._request("set", "log_commands", (bool(enabled),))

    def __getattr__(self, name: str) -> Any:
        if name in _CALLS:
            return functools.partial(self._call, name)
        if name in _ATTRIBUTES:
            return self._request("get", name)
        raise AttributeError(f"{type(self).__name__} has no attribute {name!r}")

    def _call(self, name: str, *args: Any, **kwargs: Any) -> Any:
        return self._request("call", name, args, kwargs)

    def _request(self, kind: str, name: str, args: tuple = (), kwargs: dict | None = None) -> Any:
        with self._conn_lock:
            conn = self._conn
            if conn is None:
                raise RuntimeError("the fake Kobuki is not running")
            conn.send((kind, name, (args, kwargs or {})))
            if not conn.poll(_REQUEST_TIMEOUT_S):
                raise RuntimeError(f"the fake Kobuki did not answer {name!r}")
            status, value = conn.recv()
        if status == "error":
            raise value
        return value


class _SharedStateKobuki(FakeKobuki):
    """The child's FakeKobuki, publishing its pose and command on every change."""

    def __init__(self, state: SharedBaseState, **options: Any) -> None:
        super().__init__(**options)
        self._shared = state

    def _publish(self) -> None:
        self._shared.write(self.true_pose, (self._speed, self._radius))

    def _step(self, dt: float) -> None:
        super()._step(dt)
        self._publish()

    def _execute(self, command, arrival: float) -> None:
        super()._execute(command, arrival)
        self._publish()


def _answer(fake: FakeKobuki, kind: str, name: str, args: tuple, kwargs: dict) -> Any:
    if kind == "call" and name in _CALLS:
        return getattr(fake, name)(*args, **kwargs)
    if kind == "get" and name in _ATTRIBUTES:
        with fake._lock:
            value = getattr(fake, name)
            return list(value) if isinstance(value, list) else value
    if kind == "set" and name == "log_commands":
        fake.log_commands = args[0]
        return None
    raise ValueError(f"unknown request {kind} {name!r}")


def main(argv: list[str] | None = None) -> int:
    """The child: run the fake, answer requests until told to stop or the host goes away."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--control-fd", type=int, required=True)
    parser.add_argument("--link-dir", required=True)
    args = parser.parse_args(argv)
    conn = Connection(args.control_fd)
    state = SharedBaseState(os.path.join(args.link_dir, "state"))
    try:
        fake = _SharedStateKobuki(state, link_dir=args.link_dir, **conn.recv())
        fake.start()
    except Exception as error:  # noqa: BLE001 - reported to the parent, which raises
        conn.send(("failed", f"{type(error).__name__}: {error}"))
        return 1
    conn.send(("ready", fake.port))
    try:
        while True:
            try:
                kind, name, (call_args, kwargs) = conn.recv()
            except (EOFError, OSError):
                break  # the host is gone
            if kind == "stop":
                break
            try:
                conn.send(("ok", _answer(fake, kind, name, call_args, kwargs)))
            except Exception as error:  # noqa: BLE001 - the parent re-raises it
                conn.send(("error", error))
    finally:
        fake.stop()
        state.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
