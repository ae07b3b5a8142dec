"""The serial port under the driver: open (with errors that say what to do), read, write, close.

A plain device (``/dev/kobuki``, a pty) is waited on with one select() and read and written
through its descriptor, about a third of pyserial's per-call cost at 50 frames/s; pyserial URL
handlers (``loop://``, ``spy://`` which logs what it reads, ``socket://``) keep pyserial's own
read and write. The driver owns the locking.
"""

from __future__ import annotations

import errno
import os
import select

import serial

from drivers.kobuki.errors import KobukiError, PortNotFound, PortOpenFailed, PortPermissionDenied
from drivers.kobuki.protocol import BAUDRATE


class SerialLink:
    """An open port. Use :meth:`open`.

    Args:
        name: the device path or pyserial URL (for messages).
        port: the open pyserial port.
    """

    def __init__(self, name: str, port: serial.SerialBase) -> None:
        self.name = name
        self._port = port
        self._fd = port.fileno() if type(port) is serial.Serial else None

    @classmethod
    def open(cls, name: str, *, baudrate: int = BAUDRATE, read_timeout_s: float) -> SerialLink:
        """Open ``name`` 8N1 and discard what was buffered before.

        Raises:
            PortNotFound, PortPermissionDenied, PortOpenFailed: the message names the port and
                says what to do.
        """
        try:
            port = serial.serial_for_url(
                name, baudrate=baudrate, bytesize=8, parity="N", stopbits=1,
                timeout=read_timeout_s, write_timeout=0.5, do_not_open=True,
            )  # fmt: skip
            port.open()
        except (serial.SerialException, OSError, ValueError) as error:
            raise open_error(name, error) from error
        port.reset_input_buffer()
        return cls(name, port)

    def read_chunk(self, timeout_s: float) -> bytes:
        """Whatever has arrived, waiting up to ``timeout_s`` for the first byte.

        Raises:
            serial.SerialException, OSError, TypeError, AttributeError: the port went away.
        """
        if self._fd is None:
            return self._port.read(self._port.in_waiting or 1)
        readable, _, _ = select.select([self._fd], [], [], timeout_s)
        if not readable:
            return b""
        data = os.read(self._fd, 4096)
        if not data:
            raise serial.SerialException("the device reports data but returns none (unplugged?)")
        return data

    def bytes_waiting(self) -> bool:
        """Whether unread bytes wait in the port (True when it cannot tell: read them first)."""
        try:
            if self._fd is None:
                return self._port.in_waiting > 0
            readable, _, _ = select.select([self._fd], [], [], 0.0)
        except (serial.SerialException, OSError, ValueError):
            return True  # the next read reports the loss
        return bool(readable)

    def write(self, frame: bytes) -> None:
        """Write one frame.

        Raises:
            serial.SerialException, OSError: the write failed.
        """
        # A plain device is written directly (its fd is non-blocking; a 10..19-byte frame
        # always fits the output buffer of a live port).
        written = 0 if self._fd is None else os.write(self._fd, frame)
        if written < len(frame):
            self._port.write(frame[written:])

    def close(self) -> None:
        """Close the port (a tty's close lets written bytes drain).

        Raises:
            serial.SerialException, OSError: closing failed.
        """
        self._port.close()


def open_error(name: str, error: Exception) -> KobukiError:
    """The driver's error for a port that would not open, from pyserial's or the OS's."""
    code = getattr(error, "errno", None)
    if code is None and isinstance(error.__context__, OSError):
        code = error.__context__.errno
    if code == errno.ENOENT or (code is None and "No such file" in str(error)):
        return PortNotFound(name)
    if code in (errno.EACCES, errno.EPERM) or "Permission denied" in str(error):
        return PortPermissionDenied(name)
    return PortOpenFailed(name, str(error))
