"""16zP / 16zT encoders against our decoders (the C decoder is exercised by the playback tests)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from drivers.xtion.depth_codec import (
    DepthCodecError,
    decode_16z,
    decode_16z_table,
    encode_16z,
    encode_16z_table,
)

values_16z = arrays(np.uint16, st.integers(1, 400), elements=st.integers(0, 0x7FFF))
smooth = st.lists(st.integers(-8, 8), min_size=1, max_size=400).map(
    lambda steps: np.clip(np.cumsum(steps) + 3000, 0, 10_000).astype(np.uint16)
)
runs = st.lists(st.tuples(st.integers(0, 10_000), st.integers(1, 60)), min_size=1, max_size=12).map(
    lambda parts: np.concatenate([np.full(n, v, np.uint16) for v, n in parts])
)
any_depth = st.one_of(values_16z, smooth, runs)


@settings(max_examples=300, deadline=None)
@given(any_depth)
def test_16z_round_trips(values):
    assert np.array_equal(decode_16z(encode_16z(values), values.size), values)


@settings(max_examples=300, deadline=None)
@given(st.one_of(any_depth, arrays(np.uint16, st.integers(1, 300))))
def test_16z_table_round_trips_any_uint16(values):
    assert np.array_equal(decode_16z_table(encode_16z_table(values), values.size), values)


@pytest.mark.parametrize(
    ("values", "expected"),
    [
        ([1000], b"\xe8\x03"),
        ([1000, 1000, 1000], b"\xe8\x03\xe1"),  # one zero pair, run-length coded
        ([1000, 999], b"\xe8\x03\x7d"),  # d = +1 -> nibble 7, lone nibble padded with 0xD
        ([1000, 1010], b"\xe8\x03\xff\xb6"),  # d = -10 -> escape byte, then d + 192
        ([1000, 1000, 1010], b"\xe8\x03\x6f\xb6"),  # pending nibble 6 carries the escape
        ([1000, 5000], b"\xe8\x03\xff\x13\x88"),  # |d| > 63 -> big-endian absolute value
    ],
)
def test_16z_bytes_match_the_format(values, expected):
    assert encode_16z(np.array(values, np.uint16)) == expected


def test_long_zero_runs_split_at_15_pairs():
    values = np.full(1 + 2 * 16, 7, np.uint16)  # 16 zero pairs
    assert encode_16z(values) == b"\x07\x00\xef\xe1"


def test_zero_run_before_a_trailing_nibble_keeps_pixel_order():
    values = np.array([5] * 5 + [4], np.uint16)  # two zero pairs, then a lone nibble
    payload = encode_16z(values)
    assert payload == b"\x05\x00\xe2\x7d"
    assert np.array_equal(decode_16z(payload, values.size), values)


def test_16z_table_header_lists_distinct_values():
    payload = encode_16z_table(np.array([[0, 1500], [1500, 9000]], np.uint16))
    assert payload[:8] == np.array([3, 0, 1500, 9000], "<u2").tobytes()


def test_16z_refuses_values_it_cannot_escape():
    with pytest.raises(DepthCodecError, match="32767"):
        encode_16z(np.array([0, 40_000], np.uint16))


def test_empty_frame_refused():
    with pytest.raises(DepthCodecError, match="empty"):
        encode_16z_table(np.zeros(0, np.uint16))


def test_decoder_reports_truncated_and_overlong_payloads():
    values = np.arange(0, 5000, 100, dtype=np.uint16)
    payload = encode_16z(values)
    with pytest.raises(DepthCodecError, match="cut short|decodes to"):
        decode_16z(payload[:-1], values.size)
    with pytest.raises(DepthCodecError, match="more than"):
        decode_16z(payload, values.size - 3)
    with pytest.raises(DepthCodecError, match="table"):
        decode_16z_table(b"\x09\x00\x01\x00", 4)


def test_real_sized_frame_round_trips(frames):
    depth = frames[0].depth_mm
    assert np.array_equal(decode_16z(encode_16z(depth), depth.size).reshape(depth.shape), depth)
    table = encode_16z_table(depth)
    assert np.array_equal(decode_16z_table(table, depth.size).reshape(depth.shape), depth)
    assert len(table) < depth.nbytes / 2  # it does compress
