"""The Kobuki driver's exceptions. Every message names the port and says what to do."""

from __future__ import annotations

UDEV_HINT = (
    "install the udev rule (sudo cp drivers/kobuki/60-kobuki.rules /etc/udev/rules.d/ && "
    "sudo udevadm control --reload-rules && sudo udevadm trigger)"
)


class KobukiError(Exception):
    """Base of every driver error."""


class PortNotFound(KobukiError):
    """The port path does not exist."""

    def __init__(self, port: str) -> None:
        hint = (
            f"/dev/kobuki only exists with the udev rule: {UDEV_HINT}; or pass the device itself"
            if port == "/dev/kobuki"
            else "check the path; the Kobuki is usually /dev/kobuki (with the udev rule) or"
        )
        super().__init__(
            f"no serial port at {port}: is the Kobuki plugged in (USB) and switched on? {hint} "
            f"(ls -l /dev/serial/by-id/ lists it as usb-Yujin_Robot_iClebo_Kobuki_... -> ttyUSBn)"
        )
        self.port = port


class PortPermissionDenied(KobukiError):
    """The user may not open the port."""

    def __init__(self, port: str) -> None:
        super().__init__(
            f"permission denied opening {port}: add yourself to the dialout group with "
            f"'sudo usermod -aG dialout $USER' and log out and back in, or {UDEV_HINT} "
            f"(it makes the port group dialout, mode 0666)"
        )
        self.port = port


class PortOpenFailed(KobukiError):
    """The port exists but could not be opened or configured."""

    def __init__(self, port: str, detail: str) -> None:
        super().__init__(
            f"could not open {port}: {detail}; check that no other program (another driver, "
            f"a serial console) holds it"
        )
        self.port = port


class NotAKobuki(KobukiError):
    """Bytes arrive, but no valid Kobuki frame among them."""

    def __init__(self, port: str, *, seconds: float, bytes_seen: int, checksum_errors: int):
        super().__init__(
            f"{port} sends data ({bytes_seen} bytes, {checksum_errors} bad checksums) but no "
            f"valid Kobuki frame in {seconds:.1f} s: this is not a Kobuki's stream. Check the "
            f"port (ls -l /dev/serial/by-id/; the Kobuki's FTDI serial starts with 'kobuki'), "
            f"that nothing else writes to it, and the cable (keep USB under 2 m)"
        )
        self.port = port


class FirmwareIncompatible(KobukiError):
    """The firmware's major version is not 1 (fact sheet §8)."""

    def __init__(self, port: str, version: str) -> None:
        super().__init__(
            f"the Kobuki on {port} reports firmware {version}: this driver is incompatible with "
            f"it (it needs firmware major version 1; 1.1.4 and 1.2.0 are recommended). Flash a "
            f"1.x firmware (Yujin's firmware update tool) or use a driver for this firmware"
        )
        self.port = port
        self.version = version


class KobukiTimeout(KobukiError):
    """The stream did not reach the requested state in time."""


class CommandRefused(KobukiError):
    """A command the connected firmware does not support (e.g. gains before 1.2.0)."""
