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
  fake's state (``command_log``, ``frames_sent``...) are requests to the child
  (:class:`drivers.child_process.ChildProcess`).

The constructor takes FakeKobuki's arguments; the ``collision`` callback must be picklable (it is
sent to the child). If the host dies, the child sees its socket close and stops.
"""

from __future__ import annotations

import functools
import mmap
import os
import shutil
import struct
import tempfile
from typing import Any

from drivers.child_process import ChildProcess, serve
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
_READ_ATTEMPTS = 1000  # a writer killed mid-write leaves the counter odd: do not spin for ever
_STATE_FILE = "state"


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
        self._link_dir = tempfile.mkdtemp(prefix="fake-kobuki-")
        self._state = SharedBaseState(os.path.join(self._link_dir, _STATE_FILE), create=True)
        self._state.write(tuple(float(v) for v in options.get("pose", (0.0, 0.0, 0.0))), (0, 0))
        self._child = ChildProcess(__name__, {**options, "link_dir": self._link_dir},
                                   name="fake-kobuki")
        self._final: tuple[tuple[float, float, float], tuple[int, int]] | None = None

    # ----------------------------------------------------------------- lifecycle

    def start(self) -> FakeKobukiProcess:
        """Start the child and wait until its pty is there. Returns self.

        Raises:
            the child's exception (e.g. ValueError for a bad argument), or ChildGone.
        """
        if not self._child.running:
            self._child.start()
        return self

    def stop(self) -> None:
        """Stop the child (the pty and the symlink go with it) and remove the link directory.

        The pose and command stay readable: they are the last ones the child published.
        """
        self._child.stop()
        if self._final is None:
            self._final = self._state.read()
            self._state.close()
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
    def pid(self) -> int | None:
        """The child's process id (None when it is not running)."""
        return self._child.pid

    @property
    def true_pose(self) -> tuple[float, float, float]:
        """(x, y, theta) in the world frame, as of the child's latest step."""
        return self._published()[0]

    @property
    def commanded(self) -> tuple[int, int]:
        """The last base-control command the child received: (speed mm/s, radius mm)."""
        return self._published()[1]

    @property
    def moving(self) -> bool:
        return self.commanded[0] != 0

    @property
    def log_commands(self) -> bool:
        return self._child.request("get", "log_commands")

    @log_commands.setter
    def log_commands(self, enabled: bool) -> None:
        self._child.request("set", "log_commands", (bool(enabled),))

    def _published(self) -> tuple[tuple[float, float, float], tuple[int, int]]:
        return self._state.read() if self._final is None else self._final

    def __getattr__(self, name: str) -> Any:
        if name in _CALLS:
            return functools.partial(self._call, name)
        if name in _ATTRIBUTES:
            return self._child.request("get", name)
        raise AttributeError(f"{type(self).__name__} has no attribute {name!r}")

    def _call(self, name: str, *args: Any, **kwargs: Any) -> Any:
        return self._child.request("call", name, args, kwargs)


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


def _build(options: dict, emit) -> tuple[_SharedStateKobuki, str]:
    state = SharedBaseState(os.path.join(options["link_dir"], _STATE_FILE))
    fake = _SharedStateKobuki(state, **options)
    fake.start()
    return fake, fake.port


def _answer(fake: _SharedStateKobuki, kind: str, name: str, args: tuple, kwargs: dict) -> Any:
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


def _close(fake: _SharedStateKobuki) -> None:
    fake.stop()
    fake._shared.close()


if __name__ == "__main__":
    raise SystemExit(serve(_build, _answer, _close))
