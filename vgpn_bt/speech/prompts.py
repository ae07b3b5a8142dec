"""The prompt catalogue: what the robot says, as editable data (``prompts.yaml``)."""

from __future__ import annotations

import string
from dataclasses import dataclass
from pathlib import Path

import yaml

DEFAULT_PATH = Path(__file__).with_name("prompts.yaml")

#: Keys other parts rely on (pointing failures, decision errors, the interaction tree).
REQUIRED_KEYS = (
    "cant_see_you",
    "where_pointing",
    "no_depth",
    "ray_misses_floor",
    "not_understood",
    "no_such_object",
    "ambiguous",
    "unreachable",
    "arrived",
    "bumped",
    "listening",
)


class PromptError(Exception):
    """A catalogue file that is not a mapping of keys to texts; names the file and key."""


class UnknownPrompt(KeyError):
    """A prompt key that is not in the catalogue."""

    def __str__(self) -> str:
        return str(self.args[0])


class MissingPromptField(KeyError):
    """A prompt template whose ``{field}`` was not given."""

    def __str__(self) -> str:
        return str(self.args[0])


@dataclass(frozen=True)
class PromptCatalogue:
    """Prompt key -> text template (``"Sorry, I can't find a {object} here."``).

    Args:
        prompts: the templates.
        path: where they were loaded from, for messages.
    """

    prompts: dict[str, str]
    path: Path | None = None

    @classmethod
    def load(cls, path: str | Path | None = None) -> PromptCatalogue:
        """Read a catalogue (the packaged ``prompts.yaml`` when None).

        Raises:
            PromptError: unreadable YAML, a non-text entry, a malformed template, or a missing
                required key; the message names the file and the key.
        """
        path = DEFAULT_PATH if path is None else Path(path)
        try:
            data = yaml.safe_load(path.read_text(encoding="utf-8"))
        except OSError as error:
            raise PromptError(f"{path}: cannot read: {error.strerror}") from error
        except yaml.YAMLError as error:
            raise PromptError(f"{path}: not valid YAML: {error}") from error
        if not isinstance(data, dict):
            raise PromptError(f"{path}: expected a mapping of prompt keys to texts")
        prompts: dict[str, str] = {}
        for key, text in data.items():
            if not isinstance(text, str) or not text.strip():
                raise PromptError(f"{path}: prompt {key!r} must be a non-empty text")
            try:
                list(string.Formatter().parse(text))
            except ValueError as error:
                raise PromptError(f"{path}: prompt {key!r}: bad template: {error}") from error
            prompts[str(key)] = text.strip()
        missing = [k for k in REQUIRED_KEYS if k not in prompts]
        if missing:
            raise PromptError(f"{path}: missing prompt keys: {', '.join(missing)}")
        return cls(prompts=prompts, path=path)

    def text(self, key: str, **fields: object) -> str:
        """The prompt for ``key`` with its fields filled in.

        Raises:
            UnknownPrompt: the key is not in the catalogue (the message lists the known keys).
            MissingPromptField: a ``{field}`` of the template was not given.
        """
        try:
            template = self.prompts[key]
        except KeyError:
            raise UnknownPrompt(
                f"no prompt {key!r} in {self.path or 'the catalogue'}; known: "
                f"{', '.join(sorted(self.prompts))}"
            ) from None
        try:
            return template.format(**fields)
        except KeyError as error:
            raise MissingPromptField(
                f"prompt {key!r} needs the field {error.args[0]!r}: {template!r}"
            ) from None

    def keys(self) -> tuple[str, ...]:
        """All prompt keys, in file order."""
        return tuple(self.prompts)
