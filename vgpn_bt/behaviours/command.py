"""Command leaves: text to Instruction, and conditions on the Instruction."""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import py_trees

from vgpn_bt.behaviours.interaction import failure_ports, write_failure
from vgpn_bt.behaviours.ports import InputPort, Leaf, OutputPort, Param
from vgpn_bt.behaviours.workers import WorkerLeaf
from vgpn_bt.language.instruction import ACTIONS

Status = py_trees.common.Status


class ParseCommand(WorkerLeaf):
    """Dependency parse -> shape -> template -> Instruction; FAILURE ``not_understood`` if none
    (``no_such_object`` when the sentence names a thing the world does not have, ``too_far``
    for a motion beyond its cap: the prompt the parser gives)."""

    SERVICES = ("executor", "parser")
    PORTS = (
        InputPort("transcript", "/speech/transcript", "the command text (str)"),
        OutputPort("instruction", "/command/instruction", "the Instruction"),
        OutputPort("canonical", "/command/canonical", "its canonical string, e.g. goto(door)"),
        OutputPort("parse_ms", "/command/parse_ms", "parsing time (ms)"),
        *failure_ports(),
    )

    def __init__(self, name: str, *, executor: Any, parser: Any,
                 remap: dict[str, str] | None = None) -> None:
        super().__init__(name=name, executor=executor, remap=remap)
        self.parser = parser

    def start(self) -> Callable[[threading.Event], Any]:
        text = self.read("transcript", "")
        self.write("instruction", None)
        self.write("canonical", None)

        def parse(cancel: threading.Event) -> Any:
            return self.parser.parse(text)

        return parse

    def finish(self, result: Any) -> py_trees.common.Status:
        self.write("parse_ms", self.elapsed_s * 1000.0)
        if not result.ok or result.instruction is None:
            unknown = result.unknown_word
            if unknown and str(result.error or "").startswith("unknown object"):
                # A thing the world does not have: say so, naming it.
                write_failure(self, "no_such_object", {"object": unknown})
            elif result.prompt:
                write_failure(self, result.prompt, result.prompt_fields)
            else:
                write_failure(self, "not_understood")
            self.feedback_message = f"not understood: {result.error}"
            return Status.FAILURE
        self.write("instruction", result.instruction)
        self.write("canonical", result.instruction.canonical)
        self.feedback_message = result.instruction.canonical
        return Status.SUCCESS

    def failed(self, error: BaseException) -> py_trees.common.Status:
        write_failure(self, "not_understood")
        return super().failed(error)


class IsAction(Leaf):
    """Condition: SUCCESS when the instruction's action is ``action``."""

    KIND = "Condition"
    PORTS = (InputPort("instruction", "/command/instruction", "the Instruction"),)
    PARAMS = (Param("action", str, "goto, turn, move or stop", choices=ACTIONS),)

    def __init__(self, name: str, *, action: str, remap: dict[str, str] | None = None) -> None:
        super().__init__(name=name, remap=remap)
        self.action = action

    def update(self) -> py_trees.common.Status:
        instruction = self.read("instruction")
        actual = getattr(instruction, "action", None)
        self.feedback_message = f"action is {actual}"
        return Status.SUCCESS if actual == self.action else Status.FAILURE


class PointingNeeded(Leaf):
    """Condition: SUCCESS when voice is not enough (a demonstrative and no unique object)."""

    KIND = "Condition"
    SERVICES = ("decision", "semantic_map")
    PORTS = (
        InputPort("instruction", "/command/instruction", "the Instruction"),
        OutputPort("needed", "/pointing/needed", "whether pointing was needed (bool)"),
    )

    def __init__(self, name: str, *, decision: Any, semantic_map: Any,
                 remap: dict[str, str] | None = None) -> None:
        super().__init__(name=name, remap=remap)
        self.decision = decision
        self.semantic_map = semantic_map

    def update(self) -> py_trees.common.Status:
        instruction = self.read("instruction")
        if instruction is None:
            self.feedback_message = "no instruction"
            return Status.FAILURE
        needed = bool(self.decision.pointing_needed(instruction, self.semantic_map))
        self.write("needed", needed)
        self.feedback_message = "pointing needed" if needed else "voice is enough"
        return Status.SUCCESS if needed else Status.FAILURE


class TranscriptIs(Leaf):
    """Condition: SUCCESS when the transcript is one of ``words`` (e.g. a yes to a question)."""

    KIND = "Condition"
    PORTS = (InputPort("transcript", "/speech/transcript", "the recognised text (str)"),)
    PARAMS = (Param("words", str, "accepted answers, separated by |, e.g. yes|yes please"),)

    def __init__(self, name: str, *, words: str, remap: dict[str, str] | None = None) -> None:
        super().__init__(name=name, remap=remap)
        self.words = {" ".join(word.lower().split()) for word in words.split("|")}

    def update(self) -> py_trees.common.Status:
        heard = " ".join(str(self.read("transcript", "")).lower().split())
        self.feedback_message = f"heard {heard!r}"
        return Status.SUCCESS if heard in self.words else Status.FAILURE


class StopNotHeard(Leaf):
    """Condition: SUCCESS until the command heard while the robot acts is a stop, or could not be
    made out; then FAILURE with the reason ``stopping`` (the guard above a motion: its failure
    pre-empts the motion, whose leaf cancels the goal, and the apology stops the base and says
    so). Speech that was not made out may have been a stop said in noise: when in doubt, the
    robot stops."""

    KIND = "Condition"
    PORTS = (
        InputPort("instruction", "/interjection/instruction",
                  "the Instruction heard while acting (None: nothing, or not understood)"),
        InputPort("heard_failure", "/interjection/failure",
                  "why the command heard while acting was not taken (str)"),
        *failure_ports(),
    )

    def update(self) -> py_trees.common.Status:
        heard = getattr(self.read("instruction"), "action", None)
        if heard == "stop" or self.read("heard_failure") == "not_understood":
            write_failure(self, "stopping")
            self.feedback_message = "stop heard" if heard == "stop" else "not made out: stopping"
            return Status.FAILURE
        self.feedback_message = "no stop heard"
        return Status.SUCCESS
