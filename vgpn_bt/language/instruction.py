"""The Instruction: what a spoken command means, and its canonical string (DESIGN.md §3)."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Literal

Action = Literal["goto", "turn", "move", "stop"]
Demonstrative = Literal["this", "that", "here", "there"]
Direction = Literal["left", "right", "forward", "backward", "around"]
Unit = Literal["degree", "meter"]

ACTIONS: tuple[str, ...] = ("goto", "turn", "move", "stop")
DEMONSTRATIVES: tuple[str, ...] = ("this", "that", "here", "there")
DIRECTIONS: tuple[str, ...] = ("left", "right", "forward", "backward", "around")
UNITS: tuple[str, ...] = ("degree", "meter")


class InvalidInstruction(ValueError):
    """An Instruction whose fields break the contract (a bug in whoever built it)."""


def format_number(value: float) -> str:
    """A number as the canonical string writes it: ``90``, ``2``, ``0.5``."""
    if float(value).is_integer():
        return str(int(value))
    return repr(float(value))


@dataclass(frozen=True)
class Instruction:
    """One understood command.

    Args:
        action: goto, turn, move or stop.
        object: the category noun, singular ("chair"), or None.
        attributes: adjectives in sentence order ("black",).
        demonstrative: this, that, here, there, or None. Articles are not demonstratives.
        direction: left, right, forward, backward, around, or None.
        amount: how much (90 for "90 degrees"), or None.
        unit: degree or meter, or None.

    Raises:
        InvalidInstruction: a field outside its vocabulary.
    """

    action: Action
    object: str | None = None
    attributes: tuple[str, ...] = ()
    demonstrative: Demonstrative | None = None
    direction: Direction | None = None
    amount: float | None = None
    unit: Unit | None = None

    def __post_init__(self) -> None:
        if self.action not in ACTIONS:
            raise InvalidInstruction(f"action {self.action!r} is not one of {ACTIONS}")
        if self.demonstrative is not None and self.demonstrative not in DEMONSTRATIVES:
            raise InvalidInstruction(
                f"demonstrative {self.demonstrative!r} is not one of {DEMONSTRATIVES}"
            )
        if self.direction is not None and self.direction not in DIRECTIONS:
            raise InvalidInstruction(f"direction {self.direction!r} is not one of {DIRECTIONS}")
        if self.unit is not None and self.unit not in UNITS:
            raise InvalidInstruction(f"unit {self.unit!r} is not one of {UNITS}")
        if not isinstance(self.attributes, tuple):
            raise InvalidInstruction("attributes must be a tuple")

    @property
    def canonical(self) -> str:
        """The paper's notation: ``goto(chair, black, that)``, ``turn(left, 90, degree)``."""
        if self.action == "goto":
            parts = [self.object, *self.attributes, self.demonstrative]
        elif self.action in ("turn", "move"):
            amount = None if self.amount is None else format_number(self.amount)
            parts = [self.direction, amount, self.unit]
        else:
            parts = []
        return f"{self.action}({', '.join(p for p in parts if p is not None)})"

    @property
    def is_deictic(self) -> bool:
        """True when the words point somewhere: a demonstrative (this/that/here/there)."""
        return self.demonstrative is not None

    def to_json(self) -> dict[str, Any]:
        """The ``instruction`` object of ``vgpn parse --json``."""
        data = asdict(self)
        data["attributes"] = list(self.attributes)
        if self.amount is not None and float(self.amount).is_integer():
            data["amount"] = int(self.amount)  # 90, as the canonical string writes it
        return data
