"""The protobuf wire-format reader on hand-encoded GraphDefs."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from vgpn_bt.perception.tf_graph import GraphFormatError, parse_graph_def, topological_order


def varint(value: int) -> bytes:
    out = bytearray()
    value &= (1 << 64) - 1
    while True:
        byte = value & 0x7F
        value >>= 7
        if value:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return bytes(out)


def field(number: int, payload: bytes | int, *, wire: int = 2) -> bytes:
    key = varint(number << 3 | wire)
    if wire == 0:
        return key + varint(payload)
    if wire == 5:
        return key + payload
    return key + varint(len(payload)) + payload


def shape(*dims: int) -> bytes:
    return b"".join(field(2, field(1, d, wire=0)) for d in dims)


def attr(key: str, value: bytes) -> bytes:
    return field(5, field(1, key.encode()) + field(2, value))


def node(name: str, op: str, *inputs: str, attrs: bytes = b"") -> bytes:
    body = field(1, name.encode()) + field(2, op.encode())
    body += b"".join(field(3, i.encode()) for i in inputs)
    return field(1, body + attrs)


def test_nodes_attributes_and_tensors_are_decoded():
    weights = np.arange(6, dtype="<f4").reshape(2, 3)
    tensor_content = field(1, 1, wire=0) + field(2, shape(2, 3)) + field(4, weights.tobytes())
    # float_val packed, a single value broadcast to the shape (TensorFlow's short form)
    tensor_values = field(1, 1, wire=0) + field(2, shape(4)) + field(5, struct.pack("<f", 2.5))
    int_tensor = field(1, 3, wire=0) + field(2, shape(2)) + field(7, varint(3) + varint(-1))
    strides = field(1, field(3, b"".join(varint(v) for v in (1, 2, 2, 1))))
    dtype = field(6, 1, wire=0)
    conv_attrs = (
        attr("strides", strides)
        + attr("padding", field(2, b"SAME"))
        + attr("alpha", field(4, struct.pack("<f", 0.25), wire=5))
        + attr("flag", field(5, 1, wire=0))
        + attr("n", field(3, 7, wire=0))
    )
    data = (
        node("w", "Const", attrs=attr("value", field(8, tensor_content)) + attr("dtype", dtype))
        + node("b", "Const", attrs=attr("value", field(8, tensor_values)))
        + node("axis", "Const", attrs=attr("value", field(8, int_tensor)))
        + node("x", "Placeholder", attrs=attr("shape", field(7, shape(-1, 3))))
        + node("y", "Conv2D", "x", "w", attrs=conv_attrs)
    )  # fmt: skip
    nodes = {n.name: n for n in parse_graph_def(data)}
    np.testing.assert_array_equal(nodes["w"].attrs["value"], weights)
    assert nodes["w"].attrs["dtype"] == np.dtype("<f4")
    np.testing.assert_array_equal(nodes["b"].attrs["value"], [2.5, 2.5, 2.5, 2.5])
    np.testing.assert_array_equal(nodes["axis"].attrs["value"], [3, -1])
    assert nodes["x"].attrs["shape"] == (-1, 3)
    y = nodes["y"]
    assert (y.op, y.inputs) == ("Conv2D", ("x", "w"))
    assert y.attrs["strides"] == [1, 2, 2, 1]
    assert y.attrs["padding"] == "SAME"
    assert y.attrs["alpha"] == 0.25
    assert y.attrs["flag"] is True and y.attrs["n"] == 7


def test_truncated_or_foreign_bytes_name_the_offset():
    good = node("x", "Placeholder")
    with pytest.raises(GraphFormatError, match="byte"):
        parse_graph_def(good[:-2])
    with pytest.raises(GraphFormatError, match="wire type 7 at byte 0"):
        parse_graph_def(bytes([0x0F, 0x00]))
    with pytest.raises(GraphFormatError, match="no nodes"):
        parse_graph_def(field(4, b"\x08\x01"))
    with pytest.raises(GraphFormatError, match="unsupported dtype"):
        tensor = field(1, 7, wire=0) + field(2, shape(1))  # DT_STRING
        parse_graph_def(node("s", "Const", attrs=attr("value", field(8, tensor))))


def test_topological_order_and_bad_references():
    nodes = parse_graph_def(
        node("c", "Relu", "b") + node("b", "Relu", "a:0") + node("a", "Placeholder")
    )
    assert [n.name for n in topological_order(nodes)] == ["a", "b", "c"]
    with pytest.raises(GraphFormatError, match="missing node 'z'"):
        topological_order(parse_graph_def(node("c", "Relu", "z")))
    with pytest.raises(GraphFormatError, match="cycle"):
        topological_order(parse_graph_def(node("a", "Relu", "b") + node("b", "Relu", "^a")))
