"""What a decision can end in besides a target: typed failures the robot says out loud.

Each carries ``.prompt``, the prompt catalogue key (``vgpn_bt/speech/prompts.yaml``), and
``.fields``, the values that prompt's text is formatted with.
"""

from __future__ import annotations

from typing import Any


class DecisionError(Exception):
    """Base of the decision outcomes that are not a target.

    Args:
        message: for logs.
        fields: values for the prompt's placeholders.
    """

    prompt = "not_understood"

    def __init__(self, message: str, **fields: Any) -> None:
        super().__init__(message)
        self.fields = fields


class NoSuchObject(DecisionError):
    """Nothing in the world fits the description ("go to the sofa" with no sofa).

    Args:
        description: the described object as words ("red chair").
    """

    prompt = "no_such_object"

    def __init__(self, description: str) -> None:
        super().__init__(f"no {description} in the semantic map", object=description)
        self.description = description


class Ambiguous(DecisionError):
    """Several objects fit and nothing (no pointing, or pointing within the margin) separates them.

    Args:
        description: the described object as words.
        candidates: the ids still in question, best first.
    """

    prompt = "ambiguous"

    def __init__(self, description: str, candidates: tuple[str, ...]) -> None:
        super().__init__(
            f"{len(candidates)} objects fit '{description}': {', '.join(candidates)}",
            object=description,
        )
        self.description = description
        self.candidates = candidates


class Unreachable(DecisionError):
    """The target is known but the robot cannot get to it (no free, connected pose near it).

    Args:
        what: the target as words ("chair_2", "the floor point (3.0, 1.0)").
    """

    prompt = "unreachable"

    def __init__(self, what: str) -> None:
        super().__init__(f"cannot reach {what}", object=what)
        self.what = what


class PointingRequired(DecisionError):
    """The instruction needs pointing (or the person's position) but none was given."""

    prompt = "where_pointing"
