"""Speech leaves: wait for the wake word, listen for a command, hear one while the robot acts,
speak a prompt."""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from typing import Any

import py_trees

from vgpn_bt.behaviours.interaction import (
    FAILURE_FIELDS_KEY,
    FAILURE_KEY,
    PROMPT_KEYS_KEY,
    PROMPTS_KEY,
    SPEECH_FAILED,
    failure_ports,
    write_failure,
)
from vgpn_bt.behaviours.ports import InputPort, OutputPort, Param
from vgpn_bt.behaviours.workers import WorkerLeaf

Status = py_trees.common.Status
# Standard logging (stderr), never py_trees' console logger, which prints to stdout.
logger = logging.getLogger(__name__)

#: Spoken when a failure reason has no catalogue entry, so the robot never fails silently.
FALLBACK_PROMPT = "Sorry, something went wrong."


def trigger_mode(mode: Any, trigger: str) -> None:
    """Fire a robot-mode trigger when the machine allows it (the tree reports, never forces)."""
    if mode is not None and getattr(mode, f"may_{trigger}")():
        getattr(mode, trigger)()


class WaitForWakeWord(WorkerLeaf):
    """RUNNING until the wake phrase is heard; then SUCCESS and the robot mode is interacting."""

    SERVICES = ("executor", "speech", "mode")
    PORTS = (OutputPort("woke", "/speech/woke", "True once the wake phrase was heard (bool)"),)

    def __init__(self, name: str, *, executor: Any, speech: Any, mode: Any = None,
                 remap: dict[str, str] | None = None) -> None:
        super().__init__(name=name, executor=executor, remap=remap)
        self.speech = speech
        self.mode = mode

    def start(self) -> Callable[[threading.Event], Any]:
        trigger_mode(self.mode, "idle")
        self.write("woke", False)
        return self.speech.wait_for_wake

    def finish(self, result: Any) -> py_trees.common.Status:
        if not result:
            self.feedback_message = "listener stopped"
            return Status.FAILURE
        self.write("woke", True)
        trigger_mode(self.mode, "interact")
        self.feedback_message = "woke"
        return Status.SUCCESS


class ListenForCommand(WorkerLeaf):
    """Speech to text for one command; FAILURE (reason ``not_understood``, or ``timeout`` when
    nothing was said) when nothing usable was heard."""

    SERVICES = ("executor", "speech")
    PORTS = (
        OutputPort("transcript", "/speech/transcript", "the recognised text (str)"),
        OutputPort("stt_ms", "/speech/stt_ms", "speech-to-text time (ms)"),
        *failure_ports(),
    )

    def __init__(self, name: str, *, executor: Any, speech: Any,
                 remap: dict[str, str] | None = None) -> None:
        super().__init__(name=name, executor=executor, remap=remap)
        self.speech = speech

    def start(self) -> Callable[[threading.Event], Any]:
        return self.speech.listen

    def finish(self, result: Any) -> py_trees.common.Status:
        self.write("transcript", result.text)
        self.write("stt_ms", float(result.stt_ms))
        if getattr(result, "timed_out", False):
            write_failure(self, "timeout")
            self.feedback_message = "no command after the wake word"
            return Status.FAILURE
        if not result.ok or not result.text.strip():
            write_failure(self, "not_understood")
            self.feedback_message = f"not heard: {result.error}"
            logger.info("%s: %s", self.name, self.feedback_message)
            return Status.FAILURE
        self.feedback_message = repr(result.text)
        return Status.SUCCESS

    def failed(self, error: BaseException) -> py_trees.common.Status:
        write_failure(self, "not_understood")
        return super().failed(error)


class HearCommand(WorkerLeaf):
    """Wake phrase, then one command, heard while the robot acts (the robot mode is left alone).

    SUCCESS with the transcript, empty when the words were not made out (the tree still
    answers it); FAILURE when nothing was said after the wake phrase or the listener stopped.
    Writes to ``/interjection/*``, never to the interaction's ``/speech/*`` keys, so the
    command being carried out is untouched.
    """

    SERVICES = ("executor", "speech")
    PORTS = (
        OutputPort("transcript", "/interjection/transcript",
                   "the command heard while acting (str, empty when not made out)"),
        OutputPort("stt_ms", "/interjection/stt_ms", "its speech-to-text time (ms)"),
    )

    def __init__(self, name: str, *, executor: Any, speech: Any,
                 remap: dict[str, str] | None = None) -> None:
        super().__init__(name=name, executor=executor, remap=remap)
        self.speech = speech

    def start(self) -> Callable[[threading.Event], Any]:
        def hear(cancel: threading.Event) -> Any:
            if not self.speech.wait_for_wake(cancel):
                return None
            return self.speech.listen(cancel)

        return hear

    def finish(self, result: Any) -> py_trees.common.Status:
        if result is None:
            self.feedback_message = "listener stopped"
            return Status.FAILURE
        if getattr(result, "timed_out", False):
            self.feedback_message = "no command after the wake word"
            return Status.FAILURE
        text = result.text if result.ok else ""
        self.write("transcript", text)
        self.write("stt_ms", float(result.stt_ms))
        self.feedback_message = repr(text) if text else f"not made out: {result.error}"
        logger.info("%s: heard while acting: %s", self.name, self.feedback_message)
        return Status.SUCCESS


class Say(WorkerLeaf):
    """Speaks a prompt from the catalogue (``{object}`` filled from the instruction); FAILURE
    (reason ``speech_failed``, and a log line saying what failed) when it cannot be said."""

    SERVICES = ("executor", "speaker", "prompts")
    PORTS = (
        InputPort("instruction", "/command/instruction", "the parsed Instruction (fills {object})"),
        InputPort("fields", FAILURE_FIELDS_KEY, "placeholder values from the failure (dict)"),
        OutputPort("prompts", PROMPTS_KEY, "prompts spoken in this interaction (list of str)"),
        OutputPort("prompt_keys", PROMPT_KEYS_KEY, "their catalogue keys (list of str)"),
        *failure_ports(),
    )
    PARAMS = (Param("prompt", str, "prompt catalogue key, e.g. cant_see_you"),)

    def __init__(self, name: str, *, executor: Any, speaker: Any, prompts: Any, prompt: str,
                 remap: dict[str, str] | None = None) -> None:
        super().__init__(name=name, executor=executor, remap=remap)
        self.speaker = speaker
        self.prompts = prompts
        self.prompt = prompt

    def prompt_key(self) -> str:
        return self.prompt

    def start(self) -> Callable[[threading.Event], Any]:
        key = self.prompt_key()
        text = self._text(key)
        self.write("prompts", [*self.read("prompts", []), text])
        self.write("prompt_keys", [*self.read("prompt_keys", []), key])
        self.feedback_message = repr(text)

        def speak(cancel: threading.Event) -> str:
            self.speaker.say(text)
            return text

        return speak

    def prompt_fields(self) -> dict[str, Any]:
        """The placeholder values: ``{object}`` from the instruction, then the failure's."""
        instruction = self.read("instruction")
        fields = {"object": getattr(instruction, "object", None) or "object"}
        fields.update(self.read("fields", {}))
        return fields

    def _text(self, key: str) -> str:
        try:
            return self.prompts.text(key, **self.prompt_fields())
        except KeyError:
            logger.warning("%s: no prompt %r in the catalogue", self.name, key)
            return FALLBACK_PROMPT

    def finish(self, result: Any) -> py_trees.common.Status:
        return Status.SUCCESS

    def failed(self, error: BaseException) -> py_trees.common.Status:
        write_failure(self, SPEECH_FAILED, {"prompt": self.prompt_key()})
        return super().failed(error)


class SayFailure(Say):
    """Speaks the prompt named by ``/interaction/failure`` (any reason without its own branch)."""

    PORTS = (
        *Say.PORTS,
        InputPort("failure", FAILURE_KEY, "prompt key of the failure (str)"),
    )
    PARAMS = ()

    def __init__(self, name: str, *, executor: Any, speaker: Any, prompts: Any,
                 remap: dict[str, str] | None = None) -> None:
        super().__init__(name=name, executor=executor, speaker=speaker, prompts=prompts,
                         prompt="", remap=remap)

    def prompt_key(self) -> str:
        return self.read("failure") or "not_understood"
