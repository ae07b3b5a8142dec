"""Text -> Instruction: normalise, dependency-parse, shape string, template, slots; grammar check.

The two paths and how their answers combine:

* **template path** — spaCy parses the normalised words, the tree becomes a shape string, the
  template table maps the shape to a template whose markers fill a :class:`Frame`;
* **grammar path** — the lark grammar reads the same words with no model.

Both frames go through the same slot check (:func:`build_instruction`). If both give an
instruction, they must agree, or the command is refused ("two readings"). If one path reads the
sentence but its slot check fails (an unknown object, a verb that cannot do the action), that is
the answer, whatever the other path says. If one path has no reading at all (no template for the
shape, or a sentence outside the grammar), the other's answer stands. If neither gives a complete
instruction, the command is refused with the most specific reason either found — never a guess:
a robot must not move on a command it did not understand.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vgpn_bt.language.errors import NotUnderstood
from vgpn_bt.language.grammar import CommandGrammar
from vgpn_bt.language.instruction import Instruction
from vgpn_bt.language.lexicon import VERB, Lexicon
from vgpn_bt.language.normalise import Normaliser
from vgpn_bt.language.pipeline import ModelUnavailable, SharedPipeline, shared_pipeline
from vgpn_bt.language.shape import doc_shape
from vgpn_bt.language.slots import build_instruction
from vgpn_bt.language.templates import TemplateTable
from vgpn_bt.language.vocabulary import Vocabulary
from vgpn_bt.language.words import CommandWords, spoken
from vgpn_bt.motion_limits import MotionLimits

logger = logging.getLogger(__name__)

SOURCE_BOTH = "template+grammar"
SOURCE_TEMPLATE = "template"
SOURCE_GRAMMAR = "grammar"


@dataclass(frozen=True)
class ParseResult:
    """What the parser made of one text.

    Args:
        text: the text as given.
        ok: True when ``instruction`` holds an understood command.
        instruction: the command, or None.
        canonical: its canonical string (``goto(chair, black, that)``), or None.
        shape: the shape string of spaCy's tree, or None when parsing never got that far.
        template: the name of the template row that matched, or None.
        error: why the text was not understood, or None.
        normalised: the words the parser read ("turn 90 degree leftward"), or None.
        source: which paths gave the instruction: "template+grammar", "template" or "grammar".
        unknown_word: the word the world does not know ("giraffe"), when that is the reason.
        prompt: the prompt catalogue key that says why, when "not understood" would not
            (``too_far``: a motion beyond its cap), or None.
        prompt_fields: that prompt's placeholders.
    """

    text: str
    ok: bool
    instruction: Instruction | None
    canonical: str | None
    shape: str | None
    template: str | None
    error: str | None
    normalised: str | None = None
    source: str | None = None
    unknown_word: str | None = None
    prompt: str | None = None
    prompt_fields: dict | None = None

    def to_json(self) -> dict[str, Any]:
        """The ``vgpn parse --json`` object."""
        return {
            "text": self.text,
            "ok": self.ok,
            "canonical": self.canonical,
            "instruction": None if self.instruction is None else self.instruction.to_json(),
            "shape": self.shape,
            "template": self.template,
            "error": self.error,
            "normalised": self.normalised,
            "source": self.source,
            "unknown_word": self.unknown_word,
            "prompt": self.prompt,
            "prompt_fields": self.prompt_fields,
        }


@dataclass(frozen=True)
class _PathAnswer:
    """One path's result: an instruction, or a reason; ``read`` is False when it had no reading
    at all (no template for the shape / outside the grammar)."""

    instruction: Instruction | None = None
    error: NotUnderstood | None = None
    read: bool = False


class CommandParser:
    """The language understanding of one robot: text -> :class:`ParseResult`.

    spaCy is loaded once per process, on the first parse (or :meth:`load`), and shared by every
    parser; a parser may be used from several threads.

    Args:
        vocabulary: the world's object categories and attributes; default: the household
            vocabulary shipped with the package.
        templates: a template file (default: the package's ``templates.yaml``).
        lexicon: a lexicon file (default: the package's ``lexicon.yaml``).
        pipeline: the spaCy pipeline (default: the shared one).
        limits: the motion caps (default: the robot config's defaults, 10 m, 360 degrees, 2 m
            back).

    Raises:
        TemplateError, LexiconError: a bad template or lexicon file.
    """

    def __init__(
        self,
        *,
        vocabulary: Vocabulary | None = None,
        templates: str | Path | None = None,
        lexicon: str | Path | None = None,
        pipeline: SharedPipeline | None = None,
        limits: MotionLimits | None = None,
    ) -> None:
        self.vocabulary = vocabulary if vocabulary is not None else Vocabulary.default()
        self.words = CommandWords(lexicon=Lexicon.load(lexicon), vocabulary=self.vocabulary)
        self.limits = limits or MotionLimits()
        self.templates = TemplateTable.load(templates)
        self.pipeline = pipeline if pipeline is not None else shared_pipeline()
        self._normaliser = Normaliser(words=self.words)
        self._grammar = CommandGrammar(words=self.words)

    def load(self) -> float:
        """Load spaCy now rather than on the first parse.

        Returns:
            The load time in seconds (of the first load in this process).

        Raises:
            ModelUnavailable: spaCy or the model cannot be loaded.
        """
        self.pipeline.load()
        return self.pipeline.load_seconds or 0.0

    def parse(self, text: str) -> ParseResult:
        """Understand one command. Never raises: anything not understood is a rejection.

        Args:
            text: typed text or a speech transcript ("robot please turn ninety degrees left").

        Returns:
            The result; ``ok`` is False with ``error`` set when the text is not understood.
        """
        try:
            return self._parse(text)
        except Exception as error:  # the contract: a rejection, never an exception
            logger.exception("parser failure on %r", text)
            return ParseResult(
                text=text if isinstance(text, str) else repr(text),
                ok=False,
                instruction=None,
                canonical=None,
                shape=None,
                template=None,
                error=f"internal parser error: {type(error).__name__}: {error}",
            )

    def _parse(self, text: str) -> ParseResult:
        shown = text if isinstance(text, str) else repr(text)
        try:
            words = self._normaliser.words(text)
        except NotUnderstood as error:
            return _rejected(shown, error)
        normalised = " ".join(words)
        negation = next((w for w in words if w in self.words.lexicon.negations), None)
        if negation is not None:
            return _rejected(
                shown,
                NotUnderstood(f"a negated command ({negation!r}) is not one I carry out"),
                normalised=normalised,
            )
        try:
            doc = self.pipeline.parse(words)
        except ModelUnavailable as error:
            return _rejected(shown, NotUnderstood(str(error)), normalised=normalised)
        shape = doc_shape(doc, self.words.key)
        template = self.templates.match(shape)
        by_template = self._template_answer(template, doc)
        by_grammar = self._grammar_answer(words)
        instruction, source, error = _combine(by_template, by_grammar)
        if instruction is None:
            if error is None or not (by_template.read or by_grammar.read):
                error = _reason_for(words, self.words, fallback=error)
            return _rejected(
                shown,
                error,
                normalised=normalised,
                shape=shape,
                template=template.name if template else None,
            )
        return ParseResult(
            text=shown,
            ok=True,
            instruction=instruction,
            canonical=instruction.canonical,
            shape=shape,
            template=template.name if template and by_template.instruction else None,
            error=None,
            normalised=normalised,
            source=source,
        )

    def _instruction(self, frame) -> Instruction:
        return build_instruction(frame, words=self.words, limits=self.limits)

    def _template_answer(self, template, doc) -> _PathAnswer:
        if template is None:
            return _PathAnswer()
        try:
            frame = template.fill(doc, self.words.key)
            return _PathAnswer(instruction=self._instruction(frame), read=True)
        except NotUnderstood as error:
            return _PathAnswer(error=error, read=True)

    def _grammar_answer(self, words: list[str]) -> _PathAnswer:
        try:
            frame = self._grammar.frame(words)
        except NotUnderstood as error:
            return _PathAnswer(error=error, read=False)
        try:
            return _PathAnswer(instruction=self._instruction(frame), read=True)
        except NotUnderstood as error:
            return _PathAnswer(error=error, read=True)


def _combine(
    by_template: _PathAnswer, by_grammar: _PathAnswer
) -> tuple[Instruction | None, str | None, NotUnderstood | None]:
    """One answer from the two paths (see the module docstring)."""
    if by_template.instruction is not None and by_grammar.instruction is not None:
        if by_template.instruction == by_grammar.instruction:
            return by_template.instruction, SOURCE_BOTH, None
        return (
            None,
            None,
            NotUnderstood(
                "two readings: "
                f"{by_template.instruction.canonical} or {by_grammar.instruction.canonical}"
            ),
        )
    if by_template.instruction is not None:
        if by_grammar.read:
            return None, None, by_grammar.error
        return by_template.instruction, SOURCE_TEMPLATE, None
    if by_grammar.instruction is not None:
        if by_template.read:
            return None, None, by_template.error
        return by_grammar.instruction, SOURCE_GRAMMAR, None
    for answer in (by_template, by_grammar):
        if answer.read and answer.error is not None:
            return None, None, answer.error
    return None, None, by_grammar.error


def _reason_for(
    words: list[str], command_words: CommandWords, *, fallback: NotUnderstood | None
) -> NotUnderstood:
    """Why neither path read the words: no command verb at all, else where the grammar stopped."""
    if not any(command_words.key(word) == VERB for word in words):
        return NotUnderstood(f"not a command: no action word in {spoken(' '.join(words))!r}")
    return fallback or NotUnderstood(f"not a command I know: {spoken(' '.join(words))!r}")


def _rejected(
    text: str,
    error: NotUnderstood,
    *,
    normalised: str | None = None,
    shape: str | None = None,
    template: str | None = None,
) -> ParseResult:
    return ParseResult(
        text=text,
        ok=False,
        instruction=None,
        canonical=None,
        shape=shape,
        template=template,
        error=error.reason,
        normalised=normalised,
        unknown_word=error.word,
        prompt=error.prompt,
        prompt_fields=error.fields or None,
    )
