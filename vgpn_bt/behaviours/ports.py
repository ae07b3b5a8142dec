"""Ports and parameters: what a tree-file node reads, writes and is configured with.

A leaf declares its blackboard *ports* (``InputPort`` / ``OutputPort``, each with a default key in
the DESIGN.md §3 namespaces) and its constant *parameters* (``Param``, converted from the XML
attribute string by type). A tree file may rewire a port to another key with ``port="{/key}"``
and must give every required parameter. The declarations are also what the Groot2
TreeNodesModel is generated from, so an editor knows every node and port.

We use our own small port model rather than ``py_trees.ports``: the 2.6 ports raise on ``None``
values (a cleared result is ``None`` here) and scope unremapped keys by node UUID, whereas our
keys are fixed, documented, absolute names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import py_trees


@dataclass(frozen=True)
class Port:
    """One blackboard key a node reads (``direction="input"``) or writes (``"output"``).

    Args:
        name: the attribute name in the tree file.
        key: the default absolute blackboard key (``/speech/transcript``).
        description: what the value is (type and units).
        direction: ``input`` or ``output``.
    """

    name: str
    key: str
    description: str
    direction: str


def InputPort(name: str, key: str, description: str) -> Port:  # noqa: N802 - reads like BT.CPP
    """A port the node reads."""
    return Port(name=name, key=key, description=description, direction="input")


def OutputPort(name: str, key: str, description: str) -> Port:  # noqa: N802
    """A port the node writes."""
    return Port(name=name, key=key, description=description, direction="output")


@dataclass(frozen=True)
class Param:
    """A constant attribute converted from the tree file's string.

    Args:
        name: the attribute name (and constructor keyword).
        type: ``str``, ``int``, ``float`` or ``bool``.
        description: meaning and units.
        default: used when the attribute is absent; ``None`` makes it required (unless
            ``optional``).
        choices: allowed values (after conversion), or empty for any.
        minimum, maximum: the range of a number (inclusive), or None for no bound. A number
            is always finite: NaN passes every comparison, infinity no motion ever ends.
        optional: the attribute may be absent, and the node then gets None (e.g. "take the
            amount from the instruction").
    """

    name: str
    type: type
    description: str
    default: Any = None
    choices: tuple = ()
    minimum: float | None = None
    maximum: float | None = None
    optional: bool = False

    @property
    def required(self) -> bool:
        return self.default is None and not self.optional

    def convert(self, text: str) -> Any:
        """Convert the attribute string.

        Raises:
            ValueError: the string is not a value of this type, not one of the choices, not a
                finite number or outside the range.
        """
        if self.type is bool:
            lowered = text.strip().lower()
            if lowered in ("true", "1", "yes"):
                value: Any = True
            elif lowered in ("false", "0", "no"):
                value = False
            else:
                raise ValueError(f"{text!r} is not a boolean (true/false)")
        elif self.type in (int, float):
            try:
                value = self.type(text)
            except ValueError:
                raise ValueError(f"{text!r} is not a {self.type.__name__}") from None
            if not math.isfinite(value):
                raise ValueError(f"{text!r} is not a finite number")
            if self.minimum is not None and value < self.minimum:
                raise ValueError(f"{text!r} is below the minimum {self.minimum:g}")
            if self.maximum is not None and value > self.maximum:
                raise ValueError(f"{text!r} is above the maximum {self.maximum:g}")
        else:
            value = text
        if self.choices and value not in self.choices:
            raise ValueError(f"{text!r} is not one of {', '.join(map(str, self.choices))}")
        return value


class Leaf(py_trees.behaviour.Behaviour):
    """A behaviour whose blackboard access goes through its declared ports.

    Subclasses set ``PORTS`` and ``PARAMS`` and a one-line ``DESCRIPTION`` (shown in the
    TreeNodesModel). ``KIND`` is ``Action`` or ``Condition`` (Groot2's node categories).

    Args:
        name: the node's (unique) name.
        remap: port name -> absolute blackboard key, overriding the declared defaults.
    """

    PORTS: tuple[Port, ...] = ()
    PARAMS: tuple[Param, ...] = ()
    KIND = "Action"
    DESCRIPTION = ""

    def __init__(self, name: str, *, remap: dict[str, str] | None = None) -> None:
        super().__init__(name=name)
        remap = dict(remap or {})
        declared = {port.name: port for port in self.PORTS}
        unknown = sorted(set(remap) - set(declared))
        if unknown:
            raise KeyError(f"{type(self).__name__} has no port {', '.join(unknown)}")
        self.keys: dict[str, str] = {
            port.name: remap.get(port.name, port.key) for port in self.PORTS
        }
        self.board = self.attach_blackboard_client(name=name)
        for port in self.PORTS:
            access = (
                py_trees.common.Access.READ
                if port.direction == "input"
                else py_trees.common.Access.WRITE
            )
            self.board.register_key(key=self.keys[port.name], access=access)

    def read(self, port: str, default: Any = None) -> Any:
        """The value at an input port's key, or ``default`` when it was never set or cleared."""
        key = self.keys[port]
        if not self.board.exists(key):
            return default
        value = self.board.get(key)
        return default if value is None else value

    def write(self, port: str, value: Any) -> None:
        """Write an output port (``None`` clears it for readers)."""
        self.board.set(self.keys[port], value, overwrite=True)

    @classmethod
    def describe(cls) -> str:
        """The first docstring line (the model's description when ``DESCRIPTION`` is empty)."""
        if cls.DESCRIPTION:
            return cls.DESCRIPTION
        return (cls.__doc__ or "").strip().splitlines()[0] if cls.__doc__ else ""
