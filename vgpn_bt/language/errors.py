"""Why a command was not understood."""

from __future__ import annotations


class NotUnderstood(Exception):
    """A command the parser refuses, with a reason a person can act on.

    Args:
        reason: what is wrong, e.g. ``unknown object 'giraffe'``.
        word: the word at fault, when one is (for the robot's "no such object" prompt).
        prompt: the prompt catalogue key that says why, when "not understood" would not (a
            motion beyond its cap: ``too_far``).
        fields: that prompt's placeholders.
    """

    def __init__(self, reason: str, *, word: str | None = None, prompt: str | None = None,
                 fields: dict | None = None) -> None:
        super().__init__(reason)
        self.reason = reason
        self.word = word
        self.prompt = prompt
        self.fields = dict(fields or {})
