"""Codec and packet finder: round trips, hand-built frames, resynchronisation, never raising."""

import math
from functools import reduce

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drivers.kobuki.commands import (
    COMMAND_RECORDS,
    LED1_GREEN,
    RAILS_ON_DEFAULT,
    BaseControl,
    GeneralPurposeOutput,
    GetControllerGain,
    OutputRegister,
    RequestExtra,
    SetControllerGain,
    Sound,
    SoundSequence,
    command_frame,
)
from drivers.kobuki.feedback import (
    FEEDBACK_RECORDS,
    BasicSensorData,
    CliffADC,
    ControllerInfo,
    DockingIR,
    Eeprom,
    FirmwareVersion,
    GeneralPurposeInput,
    HardwareVersion,
    Inertia,
    MotorCurrent,
    ThreeAxisGyro,
    UniqueDeviceId,
)
from drivers.kobuki.packet_finder import PacketFinder
from drivers.kobuki.protocol import build_frame, xor_checksum

u8 = st.integers(0, 0xFF)
i8 = st.integers(-128, 127)
u16 = st.integers(0, 0xFFFF)
i16 = st.integers(-32768, 32767)
u32 = st.integers(0, 0xFFFFFFFF)

FEEDBACK_STRATEGIES = {
    BasicSensorData: st.builds(BasicSensorData, u16, u8, u8, u8, u16, u16, i8, i8, u8, u8, u8, u8),
    DockingIR: st.builds(DockingIR, u8, u8, u8),
    Inertia: st.builds(Inertia, i16, i16, st.binary(min_size=3, max_size=3)),
    CliffADC: st.builds(CliffADC, u16, u16, u16),
    MotorCurrent: st.builds(MotorCurrent, u8, u8),
    HardwareVersion: st.builds(HardwareVersion, u8, u8, u8, u8),
    FirmwareVersion: st.builds(FirmwareVersion, u8, u8, u8, u8),
    ThreeAxisGyro: st.builds(
        ThreeAxisGyro, u8, st.lists(st.tuples(i16, i16, i16), max_size=8).map(tuple)
    ),
    Eeprom: st.builds(Eeprom, u8, st.binary(min_size=16, max_size=16)),
    GeneralPurposeInput: st.builds(
        GeneralPurposeInput, u16, st.tuples(u16, u16, u16, u16), st.tuples(u16, u16, u16)
    ),
    UniqueDeviceId: st.builds(UniqueDeviceId, u32, u32, u32),
    ControllerInfo: st.builds(ControllerInfo, u8, u32, u32, u32),
}
COMMAND_STRATEGIES = {
    BaseControl: st.builds(BaseControl, i16, i16),
    Sound: st.builds(Sound, u16, u8),
    SoundSequence: st.builds(SoundSequence, u8),
    RequestExtra: st.builds(RequestExtra, u16),
    GeneralPurposeOutput: st.builds(GeneralPurposeOutput, u16),
    SetControllerGain: st.builds(SetControllerGain, u8, u32, u32, u32),
    GetControllerGain: st.builds(GetControllerGain, u8),
}


def naive_xor(data):
    return reduce(lambda a, b: a ^ b, data, 0)


def test_every_sub_payload_has_a_strategy():
    assert set(FEEDBACK_STRATEGIES) == set(FEEDBACK_RECORDS.values())
    assert set(COMMAND_STRATEGIES) == set(COMMAND_RECORDS.values())


@settings(max_examples=40, deadline=None, derandomize=True)
@given(data=st.data())
@pytest.mark.parametrize("record_type", list(FEEDBACK_STRATEGIES), ids=lambda t: t.KEY)
def test_feedback_round_trip(record_type, data):
    record = data.draw(FEEDBACK_STRATEGIES[record_type])
    finder = PacketFinder()
    frames = finder.feed(build_frame(record.encode()))
    assert [frame.records for frame in frames] == [(record,)]
    assert finder.stats.frames == 1 and finder.stats.malformed == 0


@settings(max_examples=40, deadline=None, derandomize=True)
@given(data=st.data())
@pytest.mark.parametrize("record_type", list(COMMAND_STRATEGIES), ids=lambda t: t.KEY)
def test_command_round_trip(record_type, data):
    record = data.draw(COMMAND_STRATEGIES[record_type])
    frames = PacketFinder(records=COMMAND_RECORDS).feed(command_frame(record))
    assert [frame.records for frame in frames] == [(record,)]


@given(data=st.binary(max_size=300))
@settings(max_examples=200, derandomize=True)
def test_checksum_matches_a_plain_xor(data):
    assert xor_checksum(data) == naive_xor(data)


HAND_BUILT = bytes.fromhex(
    "AA5534"
    "010F" "3412" "05" "02" "01" "FEFF" "0201" "9C" "64" "04" "16" "A5" "03"
    "0407" "D8DC" "DC05" "000000"
    "0D0E" "07" "06" "0100" "FEFF" "0300" "0080" "FF7F" "0000"
    "0B04" "00020100"
    "0702" "BEEF"
    "D3"
)  # fmt: skip


def test_hand_built_frame_decodes_to_known_values():
    assert naive_xor(HAND_BUILT[2:]) == 0
    (frame,) = PacketFinder().feed(HAND_BUILT)
    basic = frame.get(BasicSensorData)
    assert basic == BasicSensorData(
        timestamp_ms=0x1234, bumper=5, wheel_drop=2, cliff=1, left_encoder=65534,
        right_encoder=258, left_pwm=-100, right_pwm=100, buttons=4, charger=22, battery=165,
        over_current=3,
    )  # fmt: skip
    assert basic.battery_v == pytest.approx(16.5)
    assert basic.charging and not basic.charged
    inertia = frame.get(Inertia)
    assert inertia.angle == -9000 and inertia.angle_rate == 1500
    assert inertia.angle_rad == pytest.approx(-math.pi / 2)
    assert inertia.angle_rate_rad_s == pytest.approx(math.radians(15.0))
    gyro = frame.get(ThreeAxisGyro)
    assert gyro.frame_id == 7 and gyro.samples == ((1, -2, 3), (-32768, 32767, 0))
    scale = math.radians(0.00875)
    assert gyro.rates_rad_s[0] == pytest.approx((2 * scale, 1 * scale, 3 * scale))
    assert frame.get(FirmwareVersion).version == (1, 2, 0)
    assert [(u.id, u.data) for u in frame.unknown] == [(7, b"\xbe\xef")]
    assert frame.to_json()["basic_sensor"]["battery_v"] == pytest.approx(16.5)
    assert frame.to_json()["inertia"] == {"angle_deg": -90.0, "angle_rate_dps": 15.0}
    assert frame.to_json()["unknown_7"] == {"hex": "beef"}


def test_decode_json_keys_match_the_cli_contract():
    records = [
        *STREAM, HardwareVersion(4, 0, 1), FirmwareVersion(0, 2, 1), UniqueDeviceId(1, 2, 3),
        ControllerInfo(1, 1, 2, 3), Eeprom(0, bytes(16)),
    ]  # fmt: skip
    expected = {
        "basic_sensor": {"timestamp_ms", "bumper", "wheel_drop", "cliff", "left_encoder",
                         "right_encoder", "left_pwm", "right_pwm", "buttons", "charger",
                         "battery_v", "over_current"},
        "docking_ir": {"right", "central", "left"},
        "inertia": {"angle_deg", "angle_rate_dps"},
        "cliff_adc": {"right", "central", "left"},
        "current": {"left_a", "right_a"},
        "hardware_version": {"major", "minor", "patch"},
        "firmware_version": {"major", "minor", "patch"},
        "gyro": {"frame_id", "samples"},
        "gp_input": {"digital", "analog"},
        "udid": {"udid"},
        "controller_info": {"type", "p", "i", "d"},
        "eeprom": {"frame_id", "hex"},
    }  # fmt: skip
    assert {record.KEY: set(record.to_json()) for record in records} == expected


def test_legacy_two_byte_versions():
    assert FirmwareVersion.from_data(bytes([110, 0])).version == (1, 1, 0)
    assert FirmwareVersion.from_data((10101).to_bytes(2, "little")).version == (1, 1, 1)
    assert HardwareVersion.from_data(bytes([104, 0])).version == (1, 0, 4)
    assert FirmwareVersion.from_data(bytes([7, 7])).version == (0, 0, 0)  # refused later


def test_controller_gains_and_commands_in_real_units():
    info = ControllerInfo(0, 100000, 100, 2000)
    assert info.gains == pytest.approx((100.0, 0.1, 2.0))
    assert SetControllerGain.from_gains(kp=100.0, ki=0.1, kd=2.0).encode() == bytes.fromhex(
        "0d0d01a086010064000000d0070000"
    )
    assert Sound.tone(frequency_hz=440.0, duration_s=0.1) == Sound(826, 100)
    assert SoundSequence.named("error").sequence == 4
    with pytest.raises(ValueError, match="unknown sound sequence"):
        SoundSequence.named("fanfare")
    # The base-control frame the fact sheet shows in a spy:// capture (§14.3).
    assert command_frame(BaseControl(100, 0)) == bytes.fromhex("aa 55 06 01 04 64 00 00 00 67")


def test_output_register_keeps_the_rails_on():
    register = OutputRegister()
    assert register.bits == RAILS_ON_DEFAULT == 0x00F0
    assert register.led(1, "green").bits == 0x00F0 | LED1_GREEN
    assert register.led(2, "orange").bits == 0x00F0 | LED1_GREEN | 0x0C00
    assert register.led(1, "off").bits == 0x00F0 | 0x0C00
    assert register.digital_outputs((True, False, False, True)).bits == 0x0CF9
    with pytest.raises(ValueError):
        register.led(3, "red")


# ---------------------------------------------------------------------------- the packet finder

STREAM = [
    BasicSensorData(10, 0, 0, 0, 1, 2, 0, 0, 0, 0, 160, 0),
    DockingIR(1, 2, 3),
    Inertia(100, -20),
    CliffADC(2000, 2100, 2200),
    MotorCurrent(3, 4),
    ThreeAxisGyro(4, ((1, 2, 3), (4, 5, 6))),
    GeneralPurposeInput(0, (1, 2, 3, 4)),
]
STANDARD = build_frame(b"".join(record.encode() for record in STREAM))


def test_standard_frame_is_81_bytes():
    assert len(STANDARD) == 81 and STANDARD[:4] == bytes.fromhex("aa554d01")


def test_byte_by_byte_feeding():
    finder = PacketFinder()
    frames = [frame for byte in STANDARD * 3 for frame in finder.feed(bytes([byte]))]
    assert len(frames) == 3 and all(frame.records == tuple(STREAM) for frame in frames)


def test_bad_checksum_is_counted_and_the_next_frame_recovered():
    bad = bytearray(STANDARD)
    bad[-1] ^= 0xFF
    finder = PacketFinder()
    frames = finder.feed(bytes(bad) + STANDARD)
    assert len(frames) == 1
    assert finder.stats.checksum_errors == 1
    assert finder.stats.bytes_discarded == len(STANDARD)


def test_spurious_header_in_garbage_does_not_swallow_a_real_frame():
    # kobuki_core would read 0x40 + 1 bytes after this fake header and lose the real frame.
    finder = PacketFinder()
    frames = finder.feed(b"\x13\xaa\x55\x40\x99" + STANDARD + STANDARD)
    assert len(frames) == 2
    assert finder.stats.checksum_errors == 1
    assert finder.stats.bytes_discarded == 5


def test_spurious_long_header_at_the_end_holds_frames_until_flush():
    finder = PacketFinder()
    assert finder.feed(b"\xaa\x55\xff" + STANDARD) == []
    assert len(finder.flush()) == 1
    assert finder.stats.bytes_discarded == 3


def test_unknown_sub_payload_is_skipped_by_its_own_length():
    payload = bytes([0x07, 3, 0xAA, 0x55, 0x01]) + STREAM[1].encode() + STREAM[4].encode()
    finder = PacketFinder()
    (frame,) = finder.feed(build_frame(payload))
    assert frame.records == (STREAM[1], STREAM[4])
    assert finder.stats.unknown == 1


def test_known_sub_payload_with_wrong_length_does_not_corrupt_the_rest():
    short_basic = bytes([1, 14]) + STREAM[0].data()[:14]
    payload = short_basic + b"".join(record.encode() for record in STREAM[1:])
    finder = PacketFinder()
    (frame,) = finder.feed(build_frame(payload))
    assert frame.records == tuple(STREAM[1:])
    assert [(m.id, len(m.data)) for m in frame.malformed] == [(1, 14)]
    assert finder.stats.malformed == 1


def test_sub_payloads_that_do_not_tile_the_payload_reject_the_frame():
    payload = STREAM[1].encode() + bytes([0x05, 0x09, 0x00])  # claims 9 bytes, has 1
    finder = PacketFinder()
    assert finder.feed(build_frame(payload) + STANDARD)[0].records == tuple(STREAM)
    assert finder.stats.frames == 1 and finder.stats.malformed == 1


@st.composite
def garbage(draw):
    """Random bytes, often containing header fragments that tempt the finder."""
    parts = draw(
        st.lists(
            st.one_of(
                st.binary(min_size=1, max_size=12),
                st.just(b"\xaa"),
                st.just(b"\xaa\x55"),
                st.builds(lambda n: b"\xaa\x55" + bytes([n]), u8),
            ),
            min_size=1,
            max_size=5,
        )
    )
    return b"".join(parts)


@st.composite
def frames(draw):
    records = draw(
        st.lists(st.one_of(*FEEDBACK_STRATEGIES.values()), min_size=1, max_size=4).filter(
            lambda rs: sum(len(r.encode()) for r in rs) <= 255
        )
    )
    return tuple(records), build_frame(b"".join(r.encode() for r in records))


@settings(
    max_examples=150,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(
    items=st.lists(st.one_of(frames(), garbage()), min_size=1, max_size=12),
    cuts=st.lists(st.integers(1, 64), min_size=1, max_size=30),
)
def test_every_frame_not_overlapped_by_garbage_is_recovered(items, cuts):
    stream = b"".join(item if isinstance(item, bytes) else item[1] for item in items)
    expected = [item[0] for item in items if not isinstance(item, bytes)]
    finder = PacketFinder()
    recovered, position, k = [], 0, 0
    while position < len(stream):
        size = cuts[k % len(cuts)]
        recovered += finder.feed(stream[position : position + size])
        position, k = position + size, k + 1
    recovered += finder.flush()
    got = [frame.records for frame in recovered]
    # Garbage may itself happen to form a valid frame; every real frame must be there, in order.
    iterator = iter(got)
    assert all(any(records == candidate for candidate in iterator) for records in expected)
    assert finder.stats.bytes_in == len(stream)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(chunks=st.lists(st.binary(max_size=300), max_size=10))
def test_never_raises_on_arbitrary_bytes(chunks):
    finder = PacketFinder()
    for chunk in chunks:
        finder.feed(chunk)
    finder.flush()
    stats = finder.stats
    assert stats.bytes_in == sum(map(len, chunks))
    assert stats.bytes_discarded <= stats.bytes_in
    assert finder.pending == 0
