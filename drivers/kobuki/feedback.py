"""Feedback sub-payloads (robot -> host), fact sheet §3.

Each record keeps the raw fields exactly as sent (so it re-encodes byte for byte) and offers the
SI conversions as properties. :data:`FEEDBACK_RECORDS` maps a sub-payload id to its record type.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from typing import ClassVar

from drivers.kobuki.protocol import Record

CENTIDEGREE_TO_RAD = math.pi / 18000.0
GYRO_DIGIT_TO_DPS = 0.00875
ADC_TO_V = 3.3 / 4095.0

# Bit masks of the basic sensor fields.
BUMPER_RIGHT, BUMPER_CENTRE, BUMPER_LEFT = 0x01, 0x02, 0x04
WHEEL_DROP_RIGHT, WHEEL_DROP_LEFT = 0x01, 0x02
CLIFF_RIGHT, CLIFF_CENTRE, CLIFF_LEFT = 0x01, 0x02, 0x04
CHARGER_ADAPTER = 0x10
CHARGER_DISCHARGING, CHARGER_CHARGED, CHARGER_CHARGING = 0, 2, 6


@dataclass(frozen=True)
class BasicSensorData(Record):
    """id 1: timestamp, bumpers, wheel drops, cliffs, encoders, PWM, buttons, charger, battery."""

    ID: ClassVar[int] = 1
    KEY: ClassVar[str] = "basic_sensor"
    REPEATS: ClassVar[bool] = False  # the millisecond timestamp
    LENGTH: ClassVar[int] = 15
    LAYOUT: ClassVar[struct.Struct] = struct.Struct("<HBBBHHbbBBBB")

    timestamp_ms: int
    bumper: int
    wheel_drop: int
    cliff: int
    left_encoder: int
    right_encoder: int
    left_pwm: int
    right_pwm: int
    buttons: int
    charger: int
    battery: int
    over_current: int

    @property
    def battery_v(self) -> float:
        """Battery voltage in volts (the raw byte is 0.1 V)."""
        return self.battery / 10.0

    @property
    def charging(self) -> bool:
        """True while the charger reports "charging" (dock or adapter)."""
        return self.charger & 0x0F == CHARGER_CHARGING

    @property
    def charged(self) -> bool:
        """True while the charger reports "charged" (dock or adapter)."""
        return self.charger & 0x0F == CHARGER_CHARGED

    def to_json(self) -> dict:
        fields = dict(self.__dict__)
        fields["battery_v"] = fields.pop("battery") / 10.0
        return {key: fields[key] for key in _BASIC_KEYS}


_BASIC_KEYS = (
    "timestamp_ms", "bumper", "wheel_drop", "cliff", "left_encoder", "right_encoder",
    "left_pwm", "right_pwm", "buttons", "charger", "battery_v", "over_current",
)  # fmt: skip


@dataclass(frozen=True)
class DockingIR(Record):
    """id 3: the three docking IR receivers (flag bytes, NEAR/FAR x LEFT/CENTER/RIGHT)."""

    ID: ClassVar[int] = 3
    KEY: ClassVar[str] = "docking_ir"
    LENGTH: ClassVar[int] = 3
    LAYOUT: ClassVar[struct.Struct] = struct.Struct("<BBB")

    right: int
    central: int
    left: int


@dataclass(frozen=True)
class Inertia(Record):
    """id 4: firmware-integrated heading and its rate (0.01 degree, 0.01 degree/s)."""

    ID: ClassVar[int] = 4
    KEY: ClassVar[str] = "inertia"
    LENGTH: ClassVar[int] = 7
    LAYOUT: ClassVar[struct.Struct] = struct.Struct("<hh3s")

    angle: int
    angle_rate: int
    unused: bytes = b"\x00\x00\x00"

    @property
    def angle_rad(self) -> float:
        """Heading in radians (not offset-corrected)."""
        return self.angle * CENTIDEGREE_TO_RAD

    @property
    def angle_rate_rad_s(self) -> float:
        """Yaw rate in rad/s."""
        return self.angle_rate * CENTIDEGREE_TO_RAD

    def to_json(self) -> dict:
        return {"angle_deg": self.angle / 100.0, "angle_rate_dps": self.angle_rate / 100.0}


@dataclass(frozen=True)
class CliffADC(Record):
    """id 5: the floor-facing PSD readings, 12-bit ADC counts."""

    ID: ClassVar[int] = 5
    KEY: ClassVar[str] = "cliff_adc"
    LENGTH: ClassVar[int] = 6
    LAYOUT: ClassVar[struct.Struct] = struct.Struct("<HHH")

    right: int
    central: int
    left: int

    @property
    def volts(self) -> tuple[float, float, float]:
        """(right, central, left) in volts."""
        return (self.right * ADC_TO_V, self.central * ADC_TO_V, self.left * ADC_TO_V)


@dataclass(frozen=True)
class MotorCurrent(Record):
    """id 6: motor currents, one byte each in 10 mA (the driver's reading; §3)."""

    ID: ClassVar[int] = 6
    KEY: ClassVar[str] = "current"
    LENGTH: ClassVar[int] = 2
    LAYOUT: ClassVar[struct.Struct] = struct.Struct("<BB")

    left: int
    right: int

    @property
    def left_a(self) -> float:
        return self.left / 100.0

    @property
    def right_a(self) -> float:
        return self.right / 100.0

    def to_json(self) -> dict:
        return {"left_a": self.left_a, "right_a": self.right_a}


# Legacy 2-byte version values the C++ driver maps (KC hardware.hpp, firmware.cpp).
_LEGACY_HARDWARE = {104: (1, 0, 4)}
_LEGACY_FIRMWARE = {123: (1, 0, 0), 10100: (1, 1, 0), 110: (1, 1, 0), 10101: (1, 1, 1),
                    111: (1, 1, 1)}  # fmt: skip


@dataclass(frozen=True)
class _Version(Record):
    """Shared layout of ids 10 and 11: patch, minor, major, 0 (legacy: one uint16)."""

    LENGTH: ClassVar[int] = 4
    LAYOUT: ClassVar[struct.Struct] = struct.Struct("<BBBB")
    _LEGACY: ClassVar[dict[int, tuple[int, int, int]]] = {}

    patch: int
    minor: int
    major: int
    reserved: int = 0

    @classmethod
    def accepts_length(cls, length: int) -> bool:
        return length in (2, 4)

    @classmethod
    def from_data(cls, data: bytes | memoryview):
        if len(data) == 2:
            # An unmapped legacy value stays 0.0.0, which the compatibility check refuses (§8).
            major, minor, patch = cls._LEGACY.get(int.from_bytes(data, "little"), (0, 0, 0))
            return cls(patch, minor, major)
        return super().from_data(data)

    @property
    def version(self) -> tuple[int, int, int]:
        """(major, minor, patch)."""
        return (self.major, self.minor, self.patch)

    def __str__(self) -> str:
        return f"{self.major}.{self.minor}.{self.patch}"

    def to_json(self) -> dict:
        return {"major": self.major, "minor": self.minor, "patch": self.patch}


@dataclass(frozen=True)
class HardwareVersion(_Version):
    """id 10 (on request)."""

    ID: ClassVar[int] = 10
    KEY: ClassVar[str] = "hardware_version"
    _LEGACY: ClassVar[dict[int, tuple[int, int, int]]] = _LEGACY_HARDWARE


@dataclass(frozen=True)
class FirmwareVersion(_Version):
    """id 11 (on request)."""

    ID: ClassVar[int] = 11
    KEY: ClassVar[str] = "firmware_version"
    _LEGACY: ClassVar[dict[int, tuple[int, int, int]]] = _LEGACY_FIRMWARE


_SAMPLE_LAYOUTS = [struct.Struct(f"<{3 * count}h") for count in range(9)]
_SAMPLE_SLICES = [[slice(k, k + 3) for k in range(0, 3 * count, 3)] for count in range(9)]


@dataclass(frozen=True)
class ThreeAxisGyro(Record):
    """id 13: raw L3G4200D samples (sensor axes), 2 + 6*N data bytes, N <= 8 in the C++ driver.

    ``samples`` holds ``(x, y, z)`` raw signed digits per sample, oldest first.
    """

    ID: ClassVar[int] = 13
    KEY: ClassVar[str] = "gyro"
    REPEATS: ClassVar[bool] = False  # the sample frame id
    LENGTH: ClassVar[None] = None
    MAX_SAMPLES: ClassVar[int] = 8

    frame_id: int
    samples: tuple[tuple[int, int, int], ...]

    @classmethod
    def accepts_length(cls, length: int) -> bool:
        return length >= 2 and (length - 2) % 6 == 0 and (length - 2) // 6 <= cls.MAX_SAMPLES

    @classmethod
    def from_data(cls, data: bytes | memoryview):
        count, rest = divmod(len(data) - 2, 6)
        if rest or not 0 <= count <= cls.MAX_SAMPLES:
            raise ValueError(f"gyro: expected 2 + 6*N (N <= 8) data bytes, got {len(data)}")
        if data[1] != 3 * count:
            raise ValueError(f"gyro: followed_data_length {data[1]} does not match {3 * count}")
        values = _SAMPLE_LAYOUTS[count].unpack_from(data, 2)
        return cls(data[0], tuple(map(values.__getitem__, _SAMPLE_SLICES[count])))

    def data(self) -> bytes:
        flat = [value for sample in self.samples for value in sample]
        return bytes([self.frame_id, len(flat)]) + struct.pack(f"<{len(flat)}h", *flat)

    @property
    def rates_rad_s(self) -> tuple[tuple[float, float, float], ...]:
        """Samples in the robot frame (x fwd, y left, z up) in rad/s: x = -raw_y, y = raw_x."""
        scale = math.radians(GYRO_DIGIT_TO_DPS)
        return tuple((-y * scale, x * scale, z * scale) for x, y, z in self.samples)

    def to_json(self) -> dict:
        return {"frame_id": self.frame_id, "samples": [list(sample) for sample in self.samples]}


@dataclass(frozen=True)
class GeneralPurposeInput(Record):
    """id 16: digital inputs (bits 0-3) and four 12-bit analog inputs."""

    ID: ClassVar[int] = 16
    KEY: ClassVar[str] = "gp_input"
    LENGTH: ClassVar[int] = 16
    LAYOUT: ClassVar[struct.Struct] = struct.Struct("<8H")

    digital: int
    analog: tuple[int, int, int, int]
    unused: tuple[int, int, int] = (0, 0, 0)

    @classmethod
    def from_data(cls, data: bytes | memoryview):
        if len(data) != cls.LENGTH:
            raise ValueError(f"gp_input: expected 16 data bytes, got {len(data)}")
        values = cls.LAYOUT.unpack_from(data)
        return cls(values[0], values[1:5], values[5:8])

    def data(self) -> bytes:
        return self.LAYOUT.pack(self.digital, *self.analog, *self.unused)

    @property
    def analog_v(self) -> tuple[float, ...]:
        return tuple(value * ADC_TO_V for value in self.analog)

    def to_json(self) -> dict:
        return {"digital": self.digital, "analog": list(self.analog)}


@dataclass(frozen=True)
class UniqueDeviceId(Record):
    """id 19: three uint32, printed ``udid0-udid1-udid2``."""

    ID: ClassVar[int] = 19
    KEY: ClassVar[str] = "udid"
    LENGTH: ClassVar[int] = 12
    LAYOUT: ClassVar[struct.Struct] = struct.Struct("<III")

    udid0: int
    udid1: int
    udid2: int

    def __str__(self) -> str:
        return f"{self.udid0}-{self.udid1}-{self.udid2}"

    def to_json(self) -> dict:
        return {"udid": [self.udid0, self.udid1, self.udid2]}


@dataclass(frozen=True)
class ControllerInfo(Record):
    """id 21: wheel PID gains, each sent as gain x 1000 (type 0 factory, 1 user)."""

    ID: ClassVar[int] = 21
    KEY: ClassVar[str] = "controller_info"
    LENGTH: ClassVar[int] = 13
    LAYOUT: ClassVar[struct.Struct] = struct.Struct("<BIII")

    type: int
    p: int
    i: int
    d: int

    @property
    def gains(self) -> tuple[float, float, float]:
        """(Kp, Ki, Kd)."""
        return (self.p / 1000.0, self.i / 1000.0, self.d / 1000.0)

    def to_json(self) -> dict:
        kp, ki, kd = self.gains
        return {"type": self.type, "p": kp, "i": ki, "d": kd}


@dataclass(frozen=True)
class Eeprom(Record):
    """id 15: internal, not in the public spec; kept so it is not counted as unknown."""

    ID: ClassVar[int] = 15
    KEY: ClassVar[str] = "eeprom"
    LENGTH: ClassVar[int] = 17
    LAYOUT: ClassVar[struct.Struct] = struct.Struct("<B16s")

    frame_id: int
    contents: bytes

    def to_json(self) -> dict:
        return {"frame_id": self.frame_id, "hex": self.contents.hex()}


FEEDBACK_RECORDS: dict[int, type[Record]] = {
    record.ID: record
    for record in (
        BasicSensorData, DockingIR, Inertia, CliffADC, MotorCurrent, HardwareVersion,
        FirmwareVersion, ThreeAxisGyro, Eeprom, GeneralPurposeInput, UniqueDeviceId,
        ControllerInfo,
    )
}  # fmt: skip
