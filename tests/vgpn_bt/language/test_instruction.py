"""The Instruction contract: fields validated, canonical strings exactly as DESIGN.md §3."""

import pytest

from vgpn_bt.language.instruction import Instruction, InvalidInstruction


@pytest.mark.parametrize(
    ("instruction", "canonical"),
    [
        (Instruction(action="goto", object="chair", demonstrative="that"), "goto(chair, that)"),
        (Instruction(action="goto", demonstrative="there"), "goto(there)"),
        (
            Instruction(action="goto", object="chair", attributes=("black",), demonstrative="that"),
            "goto(chair, black, that)",
        ),
        (Instruction(action="goto", object="door"), "goto(door)"),
        (Instruction(action="goto", demonstrative="here"), "goto(here)"),
        (
            Instruction(action="turn", direction="left", amount=90, unit="degree"),
            "turn(left, 90, degree)",
        ),
        (Instruction(action="turn", direction="around"), "turn(around)"),
        (Instruction(action="move", direction="forward"), "move(forward)"),
        (
            Instruction(action="move", direction="backward", amount=2.0, unit="meter"),
            "move(backward, 2, meter)",
        ),
        (
            Instruction(action="move", direction="forward", amount=0.5, unit="meter"),
            "move(forward, 0.5, meter)",
        ),
        (Instruction(action="stop"), "stop()"),
    ],
)
def test_canonical_string(instruction, canonical):
    assert instruction.canonical == canonical


@pytest.mark.parametrize(
    "fields",
    [
        {"action": "fly"},
        {"action": "goto", "demonstrative": "the"},
        {"action": "turn", "direction": "up"},
        {"action": "move", "unit": "foot"},
        {"action": "goto", "attributes": ["black"]},
    ],
)
def test_invalid_fields_are_refused(fields):
    with pytest.raises(InvalidInstruction):
        Instruction(**fields)


def test_to_json_lists_attributes():
    data = Instruction(action="goto", object="chair", attributes=("big", "black")).to_json()
    assert data["attributes"] == ["big", "black"]
    assert data["object"] == "chair" and data["demonstrative"] is None


def test_to_json_writes_whole_amounts_as_integers():
    assert (
        Instruction(action="turn", direction="left", amount=90.0, unit="degree").to_json()["amount"]
        == 90
    )
    assert (
        Instruction(action="move", direction="forward", amount=0.5, unit="meter").to_json()[
            "amount"
        ]
        == 0.5
    )
