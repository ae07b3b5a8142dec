"""A reader for frozen TensorFlow graphs (``GraphDef``), straight from the protobuf wire format.

Only what a frozen inference graph of plain convolutions needs is decoded: the nodes (name, op,
inputs) and their attributes (strings, ints, floats, bools, int lists, dtypes, shapes and constant
tensors). No TensorFlow or protobuf package is involved: the wire format is a sequence of
``(field number, wire type)`` keys followed by a varint, a fixed 32/64-bit word, or a
length-delimited byte string (https://protobuf.dev/programming-guides/encoding/).

Field numbers used (tensorflow/core/framework/*.proto):

* ``GraphDef``: 1 node (repeated NodeDef).
* ``NodeDef``: 1 name, 2 op, 3 input (repeated), 4 device, 5 attr (map<string, AttrValue>).
* ``AttrValue``: 1 list, 2 s, 3 i, 4 f, 5 b, 6 type, 7 shape, 8 tensor.
* ``AttrValue.ListValue``: 2 s, 3 i, 4 f, 5 b, 6 type, 7 shape, 8 tensor (repeated, numbers packed).
* ``TensorProto``: 1 dtype, 2 tensor_shape, 4 tensor_content, 5 float_val, 7 int_val,
  10 int64_val.
* ``TensorShapeProto``: 2 dim (repeated Dim: 1 size, 2 name), 3 unknown_rank.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

WIRE_VARINT = 0
WIRE_FIXED64 = 1
WIRE_BYTES = 2
WIRE_FIXED32 = 5

# tensorflow/core/framework/types.proto DataType -> numpy, for the types a frozen graph holds.
DTYPES: dict[int, np.dtype] = {
    1: np.dtype("<f4"),  # DT_FLOAT
    2: np.dtype("<f8"),  # DT_DOUBLE
    3: np.dtype("<i4"),  # DT_INT32
    4: np.dtype("u1"),  # DT_UINT8
    9: np.dtype("<i8"),  # DT_INT64
    10: np.dtype("?"),  # DT_BOOL
}


class GraphFormatError(ValueError):
    """The bytes are not a well-formed GraphDef; the message names the byte offset."""


@dataclass(frozen=True)
class GraphNode:
    """One node of a frozen graph.

    Args:
        name: the node's unique name.
        op: the operation type ("Conv2D", "Const", ...).
        inputs: input node names, ``"name:k"`` for output k > 0, ``"^name"`` for control inputs.
        attrs: attribute name -> decoded value (str, int, float, bool, list, np.ndarray for
            tensors, tuple of ints for shapes, np.dtype for types).
    """

    name: str
    op: str
    inputs: tuple[str, ...] = ()
    attrs: dict[str, Any] = field(default_factory=dict)


def _varint(data: memoryview, pos: int) -> tuple[int, int]:
    result = 0
    shift = 0
    start = pos
    while True:
        if pos >= len(data):
            raise GraphFormatError(f"truncated varint at byte {start}")
        byte = data[pos]
        pos += 1
        result |= (byte & 0x7F) << shift
        if byte < 0x80:
            return result, pos
        shift += 7
        if shift > 63:
            raise GraphFormatError(f"varint longer than 10 bytes at byte {start}")


def _fields(data: memoryview, base: int = 0) -> Iterator[tuple[int, int, Any, int]]:
    """Yield ``(field number, wire type, value, value offset)`` of one message's fields.

    Varints are ints, fixed words raw bytes, length-delimited fields memoryviews. ``base`` is the
    message's offset in the file, so that the yielded offsets (and error messages) are absolute.
    """
    pos = 0
    while pos < len(data):
        offset = base + pos
        key, pos = _varint(data, pos)
        number, wire = key >> 3, key & 7
        value_offset = base + pos
        if wire == WIRE_VARINT:
            value, pos = _varint(data, pos)
        elif wire == WIRE_FIXED64:
            value, pos = bytes(data[pos : pos + 8]), pos + 8
        elif wire == WIRE_FIXED32:
            value, pos = bytes(data[pos : pos + 4]), pos + 4
        elif wire == WIRE_BYTES:
            length, pos = _varint(data, pos)
            if pos + length > len(data):
                raise GraphFormatError(
                    f"field {number} at byte {offset} claims {length} bytes past the message end"
                )
            value_offset = base + pos
            value, pos = data[pos : pos + length], pos + length
        else:
            raise GraphFormatError(f"unsupported wire type {wire} at byte {offset}")
        if pos > len(data):
            raise GraphFormatError(f"field {number} at byte {offset} runs past the message end")
        yield number, wire, value, value_offset


def _signed64(value: int) -> int:
    return value - (1 << 64) if value >= 1 << 63 else value


def _packed_varints(wire: int, value: Any) -> list[int]:
    if wire == WIRE_VARINT:
        return [_signed64(value)]
    out, pos = [], 0
    while pos < len(value):
        number, pos = _varint(value, pos)
        out.append(_signed64(number))
    return out


def _packed_floats(wire: int, value: Any) -> list[float]:
    raw = bytes(value)
    return list(struct.unpack(f"<{len(raw) // 4}f", raw))


def _shape(data: memoryview, base: int) -> tuple[int, ...] | None:
    dims: list[int] = []
    for number, _, value, offset in _fields(data, base):
        if number == 2:
            size = 0
            for dim_number, _, dim_value, _ in _fields(value, offset):
                if dim_number == 1:
                    size = _signed64(dim_value)
            dims.append(size)
        elif number == 3 and value:
            return None
    return tuple(dims)


def _tensor(data: memoryview, base: int) -> np.ndarray:
    dtype_code, shape, content = 0, (), None
    values: list[Any] = []
    for number, wire, value, offset in _fields(data, base):
        if number == 1:
            dtype_code = value
        elif number == 2:
            shape = _shape(value, offset) or ()
        elif number == 4:
            content = bytes(value)
        elif number == 5:
            values.extend(_packed_floats(wire, value))
        elif number in (7, 10):
            values.extend(_packed_varints(wire, value))
    if dtype_code not in DTYPES:
        raise GraphFormatError(f"tensor at byte {base} has unsupported dtype code {dtype_code}")
    dtype = DTYPES[dtype_code]
    count = int(np.prod(shape)) if shape else 1
    if content is not None:
        array = np.frombuffer(content, dtype=dtype)
        if array.size != count:
            raise GraphFormatError(
                f"tensor at byte {base}: {array.size} values for shape {shape}"
            )
        return array.reshape(shape).copy()
    if not values:
        return np.zeros(shape, dtype=dtype)
    # A short value list is broadcast by TensorFlow (the last value repeats).
    values = values + [values[-1]] * (count - len(values))
    return np.asarray(values[:count], dtype=dtype).reshape(shape)


def _list_value(data: memoryview, base: int) -> list[Any]:
    items: list[Any] = []
    for number, wire, value, offset in _fields(data, base):
        if number == 2:
            items.append(bytes(value).decode("utf-8", "replace"))
        elif number == 3:
            items.extend(_packed_varints(wire, value))
        elif number == 4:
            items.extend(_packed_floats(wire, value))
        elif number == 5:
            items.extend(bool(v) for v in _packed_varints(wire, value))
        elif number == 6:
            items.extend(DTYPES.get(v, v) for v in _packed_varints(wire, value))
        elif number == 7:
            items.append(_shape(value, offset))
        elif number == 8:
            items.append(_tensor(value, offset))
    return items


def _attr_value(data: memoryview, base: int) -> Any:
    result: Any = None
    for number, _, value, offset in _fields(data, base):
        if number == 1:
            result = _list_value(value, offset)
        elif number == 2:
            result = bytes(value).decode("utf-8", "replace")
        elif number == 3:
            result = _signed64(value)
        elif number == 4:
            result = struct.unpack("<f", value)[0]
        elif number == 5:
            result = bool(value)
        elif number == 6:
            result = DTYPES.get(value, value)
        elif number == 7:
            result = _shape(value, offset)
        elif number == 8:
            result = _tensor(value, offset)
    return result


def _node(data: memoryview, base: int) -> GraphNode:
    name, op, inputs, attrs = "", "", [], {}
    for number, _, value, offset in _fields(data, base):
        if number == 1:
            name = bytes(value).decode("utf-8")
        elif number == 2:
            op = bytes(value).decode("utf-8")
        elif number == 3:
            inputs.append(bytes(value).decode("utf-8"))
        elif number == 5:
            key, attr = "", None
            for entry_number, _, entry_value, entry_offset in _fields(value, offset):
                if entry_number == 1:
                    key = bytes(entry_value).decode("utf-8")
                elif entry_number == 2:
                    attr = _attr_value(entry_value, entry_offset)
            attrs[key] = attr
    if not name or not op:
        raise GraphFormatError(f"node at byte {base} has no name or no op")
    return GraphNode(name=name, op=op, inputs=tuple(inputs), attrs=attrs)


def parse_graph_def(data: bytes) -> list[GraphNode]:
    """Decode a serialised ``GraphDef``.

    Args:
        data: the bytes of a frozen ``.pb`` file.

    Returns:
        The nodes in file order (a frozen graph lists them in a valid evaluation order, but use
        :func:`topological_order` if unsure).

    Raises:
        GraphFormatError: the bytes are not a GraphDef (the message names the byte offset).
    """
    view = memoryview(data)
    nodes = []
    for number, wire, value, offset in _fields(view):
        if number == 1:
            if wire != WIRE_BYTES:
                raise GraphFormatError(f"GraphDef.node field at byte {offset} is not a message")
            nodes.append(_node(value, offset))
    if not nodes:
        raise GraphFormatError("no nodes: not a GraphDef")
    return nodes


def input_name(reference: str) -> str:
    """The node name an input reference points at (``"a:1"`` -> ``"a"``; ``"^a"`` -> ``"a"``)."""
    return reference.lstrip("^").split(":")[0]


def topological_order(nodes: list[GraphNode]) -> list[GraphNode]:
    """The nodes ordered so that every node comes after its inputs.

    Raises:
        GraphFormatError: an input names a missing node, or the graph has a cycle.
    """
    by_name = {node.name: node for node in nodes}
    order: list[GraphNode] = []
    state: dict[str, int] = {}  # 1 visiting, 2 done
    for root in nodes:
        stack: list[tuple[GraphNode, int]] = [(root, 0)]
        while stack:
            node, index = stack.pop()
            if index == 0:
                if state.get(node.name) == 2:
                    continue
                state[node.name] = 1
            if index < len(node.inputs):
                stack.append((node, index + 1))
                name = input_name(node.inputs[index])
                if name not in by_name:
                    raise GraphFormatError(f"node {node.name!r} reads missing node {name!r}")
                child_state = state.get(name)
                if child_state == 1:
                    raise GraphFormatError(f"cycle through node {name!r}")
                if child_state is None:
                    stack.append((by_name[name], 0))
            else:
                state[node.name] = 2
                order.append(node)
    return order
