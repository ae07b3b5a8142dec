"""Command sub-payloads (host -> robot), fact sheet §4.

The reference driver sends one command sub-payload per frame; :func:`command_frame` does the
same. :data:`COMMAND_RECORDS` maps a command id to its record type (the fake firmware decodes
what the host sends with it).
"""

from __future__ import annotations

import struct
import threading
from dataclasses import dataclass
from typing import ClassVar

from drivers.kobuki.protocol import Record, build_frame

# Request-extra flags.
REQUEST_HARDWARE_VERSION = 0x01
REQUEST_FIRMWARE_VERSION = 0x02
REQUEST_UDID = 0x08
REQUEST_IDENTITY = REQUEST_HARDWARE_VERSION | REQUEST_FIRMWARE_VERSION | REQUEST_UDID

# General-purpose output bits (the command is absolute: every write sets all 16 bits).
DIGITAL_OUTPUT_MASK = 0x000F
POWER_3V3, POWER_5V, POWER_12V_5A, POWER_12V_1A5 = 0x0010, 0x0020, 0x0040, 0x0080
POWER_MASK = 0x00F0
LED1_RED, LED1_GREEN, LED2_RED, LED2_GREEN = 0x0100, 0x0200, 0x0400, 0x0800
LED1_MASK, LED2_MASK = 0x0300, 0x0C00
RAILS_ON_DEFAULT = POWER_MASK

SOUND_SEQUENCES = ("on", "off", "recharge", "button", "error", "cleaning_start", "cleaning_end")
_NOTE_PERIOD = 0.00000275


@dataclass(frozen=True)
class BaseControl(Record):
    """id 1: drive an arc: speed (mm/s) and radius (mm); 0 = straight, 1 = spin in place."""

    ID: ClassVar[int] = 1
    KEY: ClassVar[str] = "base_control"
    LENGTH: ClassVar[int] = 4
    LAYOUT: ClassVar[struct.Struct] = struct.Struct("<hh")

    speed: int
    radius: int


@dataclass(frozen=True)
class Sound(Record):
    """id 3: a tone. ``note`` = 1 / (f * 0.00000275) with f in Hz; duration in ms."""

    ID: ClassVar[int] = 3
    KEY: ClassVar[str] = "sound"
    LENGTH: ClassVar[int] = 3
    LAYOUT: ClassVar[struct.Struct] = struct.Struct("<HB")

    note: int
    duration_ms: int

    @classmethod
    def tone(cls, *, frequency_hz: float, duration_s: float) -> Sound:
        """A tone of ``frequency_hz`` for ``duration_s`` (clamped to the byte ranges).

        Raises:
            ValueError: for a non-positive frequency.
        """
        if frequency_hz <= 0:
            raise ValueError(f"tone frequency must be positive, got {frequency_hz} Hz")
        note = min(0xFFFF, round(1.0 / (frequency_hz * _NOTE_PERIOD)))
        return cls(note, max(0, min(255, round(duration_s * 1000.0))))


@dataclass(frozen=True)
class SoundSequence(Record):
    """id 4: one of the built-in sequences (index into :data:`SOUND_SEQUENCES`)."""

    ID: ClassVar[int] = 4
    KEY: ClassVar[str] = "sound_sequence"
    LENGTH: ClassVar[int] = 1
    LAYOUT: ClassVar[struct.Struct] = struct.Struct("<B")

    sequence: int

    @classmethod
    def named(cls, name: str) -> SoundSequence:
        """The sequence called ``name`` (``on``, ``off``, ``recharge``, ``button``, ``error``...).

        Raises:
            ValueError: for an unknown name.
        """
        try:
            return cls(SOUND_SEQUENCES.index(name))
        except ValueError:
            raise ValueError(f"unknown sound sequence {name!r}; one of {SOUND_SEQUENCES}") from None


@dataclass(frozen=True)
class RequestExtra(Record):
    """id 9: ask for hardware version (0x01), firmware version (0x02), UDID (0x08)."""

    ID: ClassVar[int] = 9
    KEY: ClassVar[str] = "request_extra"
    LENGTH: ClassVar[int] = 2
    LAYOUT: ClassVar[struct.Struct] = struct.Struct("<H")

    flags: int


@dataclass(frozen=True)
class GeneralPurposeOutput(Record):
    """id 12: digital outputs, external power rails and LEDs, all 16 bits at once."""

    ID: ClassVar[int] = 12
    KEY: ClassVar[str] = "gp_output"
    LENGTH: ClassVar[int] = 2
    LAYOUT: ClassVar[struct.Struct] = struct.Struct("<H")

    bits: int


@dataclass(frozen=True)
class SetControllerGain(Record):
    """id 13: wheel PID gains x 1000 (type 0 restores factory gains, 1 sets user gains)."""

    ID: ClassVar[int] = 13
    KEY: ClassVar[str] = "set_controller_gain"
    LENGTH: ClassVar[int] = 13
    LAYOUT: ClassVar[struct.Struct] = struct.Struct("<BIII")

    type: int
    p: int
    i: int
    d: int

    @classmethod
    def from_gains(cls, *, kp: float, ki: float, kd: float, user: bool = True):
        """Gains as real numbers (sent x 1000)."""
        return cls(1 if user else 0, round(kp * 1000), round(ki * 1000), round(kd * 1000))


@dataclass(frozen=True)
class GetControllerGain(Record):
    """id 14: ask for the gains; the reply is feedback id 21."""

    ID: ClassVar[int] = 14
    KEY: ClassVar[str] = "get_controller_gain"
    LENGTH: ClassVar[int] = 1
    LAYOUT: ClassVar[struct.Struct] = struct.Struct("<B")

    unused: int = 0


COMMAND_RECORDS: dict[int, type[Record]] = {
    record.ID: record
    for record in (
        BaseControl, Sound, SoundSequence, RequestExtra, GeneralPurposeOutput,
        SetControllerGain, GetControllerGain,
    )
}  # fmt: skip


def command_frame(command: Record) -> bytes:
    """One command as a complete frame (one sub-payload per frame, like the reference driver)."""
    return build_frame(command.encode())


class OutputRegister:
    """Shadow copy of the absolute general-purpose output word (thread-safe).

    Starts at 0x00F0 (all external power rails on, LEDs off, outputs low) and read-modify-writes
    it, so that changing an LED never switches the rails off.
    """

    def __init__(self, initial: int = RAILS_ON_DEFAULT) -> None:
        self._bits = initial & 0xFFFF
        self._lock = threading.Lock()

    @property
    def bits(self) -> int:
        return self._bits

    def update(self, *, mask: int, value: int) -> GeneralPurposeOutput:
        """Set the bits under ``mask`` to ``value`` and return the command to send."""
        with self._lock:
            self._bits = (self._bits & ~mask & 0xFFFF) | (value & mask)
            return GeneralPurposeOutput(self._bits)

    def led(self, index: int, colour: str) -> GeneralPurposeOutput:
        """LED ``index`` (1 or 2) to ``off``, ``red``, ``green`` or ``orange``.

        Raises:
            ValueError: for another index or colour.
        """
        colours = {"off": 0, "red": 1, "green": 2, "orange": 3}
        if index not in (1, 2) or colour not in colours:
            raise ValueError(f"LED must be 1 or 2 and colour one of {list(colours)}")
        shift = 8 if index == 1 else 10
        return self.update(mask=0x3 << shift, value=colours[colour] << shift)

    def digital_outputs(self, values: tuple[bool, bool, bool, bool]) -> GeneralPurposeOutput:
        """Digital outputs ch0..ch3."""
        value = sum(1 << k for k, on in enumerate(values) if on)
        return self.update(mask=DIGITAL_OUTPUT_MASK, value=value)

    def power(self, *, rail: int, on: bool) -> GeneralPurposeOutput:
        """Switch one external power rail (``POWER_3V3`` ... ``POWER_12V_1A5``).

        Raises:
            ValueError: if ``rail`` is not one power bit.
        """
        if rail not in (POWER_3V3, POWER_5V, POWER_12V_5A, POWER_12V_1A5):
            raise ValueError(f"not a power rail bit: {rail:#06x}")
        return self.update(mask=rail, value=rail if on else 0)
