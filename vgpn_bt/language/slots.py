"""Slot filling: the words a parsing path found, checked against the world, as an Instruction.

Both paths (template and grammar) produce a :class:`Frame` of raw words; :func:`build_instruction`
is the one place that decides what those words mean, so that the paths can only differ in how
they read the sentence, never in what a word means.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from vgpn_bt.language.errors import NotUnderstood
from vgpn_bt.language.instruction import ACTIONS, Instruction
from vgpn_bt.language.words import CommandWords, spoken
from vgpn_bt.motion_limits import MotionLimits, MotionRefused

SLOTS = ("verb", "object", "attributes", "determiner", "place", "direction", "amount", "unit")

_INSTRUCTION_UNIT = {"turn": "degree", "move": "meter"}
_ROUNDING = 4


@dataclass
class Frame:
    """The words that fill each slot of one command, as a parsing path found them.

    Args:
        action: goto, turn, move or stop (given by the template or the grammar rule).
        verb: the command verb, checked against the actions it may express.
        object: the head noun.
        attributes: adjectives before the noun, in sentence order.
        determiner: this, that, the, a, an.
        place: here or there.
        direction: a direction word (forward, leftward, around...).
        amount: the number, as digits.
        unit: the unit word (degree, meter...).
    """

    action: str
    verb: str | None = None
    object: str | None = None
    attributes: list[str] = field(default_factory=list)
    determiner: str | None = None
    place: str | None = None
    direction: str | None = None
    amount: str | None = None
    unit: str | None = None

    def put(self, slot: str, word: str) -> None:
        """Fill a slot; attributes collect, any other slot holds one word.

        Raises:
            NotUnderstood: a second word for a one-word slot ("go to the chair table").
        """
        if slot == "attributes":
            self.attributes.append(word)
            return
        if slot not in SLOTS:
            raise ValueError(f"unknown slot {slot!r}")
        previous = getattr(self, slot)
        if previous is not None and previous != word:
            raise NotUnderstood(
                f"two words for one {slot}: {spoken(previous)!r} and {spoken(word)!r}"
            )
        setattr(self, slot, word)


def build_instruction(
    frame: Frame, *, words: CommandWords, limits: MotionLimits | None = None
) -> Instruction:
    """The Instruction a frame means, or the reason it means none.

    Args:
        frame: the words a parsing path found.
        words: the lexicon and vocabulary in use.
        limits: the motion caps (default: the robot config's defaults).

    Raises:
        NotUnderstood: a word the world does not know, a verb that cannot do the action, a
            missing destination, direction or unit, or an amount out of range (beyond a cap:
            with the ``too_far`` prompt).
    """
    lexicon = words.lexicon
    if frame.action not in ACTIONS:
        raise ValueError(f"frame action {frame.action!r} is not one of {ACTIONS}")
    if frame.verb is not None and frame.action not in lexicon.verbs.get(frame.verb, ()):
        raise NotUnderstood(_verb_mismatch(frame), word=frame.verb)
    if frame.action == "goto":
        return _goto(frame, words)
    if frame.action == "stop":
        if any(getattr(frame, slot) for slot in SLOTS if slot != "verb"):
            raise NotUnderstood("stop takes nothing after it")
        return Instruction(action="stop")
    return _motion(frame, words, limits or MotionLimits())


def _goto(frame: Frame, words: CommandWords) -> Instruction:
    lexicon = words.lexicon
    category = None
    if frame.object is not None:
        category = words.category_of(frame.object)
        singular = words.category_of(frame.object[:-1]) if frame.object.endswith("s") else None
        if category is None and singular is not None:
            raise NotUnderstood(
                f"{spoken(frame.object)!r} is more than one {singular}: say which one",
                word=spoken(frame.object),
            )
        if category is None:
            raise NotUnderstood(
                f"unknown object {spoken(frame.object)!r}", word=spoken(frame.object)
            )
    attributes = []
    for word in frame.attributes:
        attribute = words.attribute_of(word)
        if attribute is None:
            raise NotUnderstood(f"unknown attribute {spoken(word)!r}", word=spoken(word))
        attributes.append(attribute)
    if category is None and (attributes or frame.determiner):
        raise NotUnderstood("no object after the description")
    demonstrative = None
    if frame.determiner in lexicon.demonstratives:
        demonstrative = frame.determiner
    elif frame.place in lexicon.places:
        demonstrative = frame.place
    if category is None and demonstrative is None:
        raise NotUnderstood("go where? no object and no here or there")
    if frame.direction or frame.amount or frame.unit:
        raise NotUnderstood("a destination with a direction or distance is not a command I know")
    return Instruction(
        action="goto", object=category, attributes=tuple(attributes), demonstrative=demonstrative
    )


def _motion(frame: Frame, words: CommandWords, limits: MotionLimits) -> Instruction:
    lexicon = words.lexicon
    action = frame.action
    if frame.object or frame.attributes or frame.determiner or frame.place:
        raise NotUnderstood(f"{action} takes a direction and an amount, not a destination")
    if frame.direction is None:
        raise NotUnderstood(f"{action} which way? no direction")
    direction = lexicon.directions[frame.direction]
    if (frame.direction in lexicon.linear) != (action == "move"):
        raise NotUnderstood(f"cannot {action} {direction}")
    if frame.amount is None:
        if frame.unit is not None:
            raise NotUnderstood(f"how many {frame.unit}s? no number")
        return Instruction(action=action, direction=direction)
    if direction == "around":
        raise NotUnderstood("turn around takes no amount")
    unit_word = frame.unit or lexicon.default_units.get(action)
    if unit_word is None:
        raise NotUnderstood(f"{frame.amount} what? say the unit, e.g. {frame.amount} meters")
    unit, scale = lexicon.units[unit_word]
    if unit != _INSTRUCTION_UNIT[action]:
        raise NotUnderstood(f"a {action} is measured in {_INSTRUCTION_UNIT[action]}s, not {unit}s")
    amount = round(float(frame.amount) * scale, _ROUNDING)
    if amount <= 0:
        raise NotUnderstood(f"{action} by {frame.amount} {unit_word}: the amount must be positive")
    try:
        if action == "turn":
            limits.check_turn(amount)
        else:
            limits.check_move(-amount if direction == "backward" else amount)
    except MotionRefused as refused:
        raise NotUnderstood(str(refused), prompt=refused.prompt, fields=refused.fields) from None
    return Instruction(action=action, direction=direction, amount=amount, unit=unit)


def _verb_mismatch(frame: Frame) -> str:
    if frame.action == "stop":
        return f"'{frame.verb}' where? it needs a destination or a direction"
    wanted = {
        "goto": "go to a place",
        "move": "move forward or backward",
        "turn": "turn",
        "stop": "stop",
    }[frame.action]
    return f"'{frame.verb}' cannot {wanted}"
