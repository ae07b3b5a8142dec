"""The spoken command language as a grammar: rendered to JSGF for pocketsphinx, and matchable.

The grammar is generated from the world's :class:`~vgpn_bt.language.vocabulary.Vocabulary`
(object categories and attributes), so the recogniser can only hear objects the world has. It
covers the command language of DESIGN.md §3:

* goto: "go to that black chair", "move to the door", "go there", "come here";
* turn: "turn left", "turn around", "turn ninety degrees left", "turn right forty five degrees";
* move: "go forward", "move back two meters", "go backward one meter";
* stop: "stop", "halt";

each optionally wrapped in "robot", "please", "can you", "could you" ... "please".
Numbers are words ("ninety", "forty five", "one hundred eighty"); the language parser turns them
into digits, the transcript keeps the words.

The same expression tree renders to JSGF and to a regular expression, so a recogniser can check
that a hypothesis is a complete sentence of the grammar (pocketsphinx returns a partial path when
the grammar's end state is not reached).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass
from functools import cached_property

from vgpn_bt.language.vocabulary import Vocabulary

_UNITS = ("one", "two", "three", "four", "five", "six", "seven", "eight", "nine")
_TEENS = (
    "ten", "eleven", "twelve", "thirteen", "fourteen", "fifteen", "sixteen", "seventeen",
    "eighteen", "nineteen",
)  # fmt: skip
_TENS = ("twenty", "thirty", "forty", "fifty", "sixty", "seventy", "eighty", "ninety")


#: Pronunciations the command language fixes over the CMU dictionary's. "that" in a command is
#: the stressed demonstrative, the pointing cue; the dictionary's weak form DH AH T (the "that" of
#: "I think that ...") sounds like "the" plus the closure of a following stop ("the door"), and
#: offering it let the decoder hear "that" for "the".
PRONUNCIATIONS = {"that": "DH AE T"}


class GrammarError(ValueError):
    """A vocabulary that cannot become a grammar (e.g. a word with characters JSGF forbids)."""


# ---- expression tree -------------------------------------------------------------------------


@dataclass(frozen=True)
class Words:
    """A literal sequence of words."""

    words: tuple[str, ...]


@dataclass(frozen=True)
class Seq:
    """Items one after the other."""

    items: tuple[Expr, ...]


@dataclass(frozen=True)
class Alt:
    """Exactly one of the items."""

    items: tuple[Expr, ...]


@dataclass(frozen=True)
class Opt:
    """The item or nothing."""

    item: Expr


@dataclass(frozen=True)
class Ref:
    """Another rule of the grammar, by name."""

    name: str


Expr = Words | Seq | Alt | Opt | Ref


def words(*phrases: str) -> Expr:
    """An alternative of phrases, each a space-separated word sequence."""
    options = tuple(Words(tuple(p.split())) for p in phrases)
    return options[0] if len(options) == 1 else Alt(options)


def seq(*items: Expr | str) -> Seq:
    """A sequence; plain strings are literal phrases."""
    return Seq(tuple(words(i) if isinstance(i, str) else i for i in items))


def opt(item: Expr | str) -> Opt:
    """An optional item; a plain string is a literal phrase."""
    return Opt(words(item) if isinstance(item, str) else item)


# ---- the command grammar ---------------------------------------------------------------------

_WORD = re.compile(r"^[a-z][a-z']*$")


def phrase_words(term: str, *, kind: str) -> str:
    """A vocabulary term ("coffee_table", "trash can") as space-separated grammar words.

    Args:
        term: the category or attribute.
        kind: what the term is, for the error ("category", "attribute").

    Raises:
        GrammarError: the term is not letters (``attribute 'blue2' is not speakable``).
    """
    parts = term.lower().replace("_", " ").replace("-", " ").split()
    if not parts or any(not _WORD.match(p) for p in parts):
        raise GrammarError(f"{kind} {term!r} is not speakable: use letters only")
    return " ".join(parts)


@dataclass(frozen=True)
class CommandGrammar:
    """The command language for one vocabulary.

    Args:
        rules: rule name -> expression; ``command`` is the public root.
        name: the JSGF grammar name.
    """

    rules: dict[str, Expr]
    name: str = "vgpn"

    @classmethod
    def for_vocabulary(cls, vocabulary: Vocabulary | None = None) -> CommandGrammar:
        """Generate the grammar for a world's vocabulary.

        Args:
            vocabulary: categories and attributes; None for the language package's household
                default (``Vocabulary.default()``).

        Raises:
            GrammarError: a category or attribute that cannot be spoken as words.
        """
        vocabulary = Vocabulary.default() if vocabulary is None else vocabulary
        if not vocabulary.categories:
            raise GrammarError("the vocabulary has no object categories")
        categories = sorted({phrase_words(c, kind="category") for c in vocabulary.categories})
        attributes = sorted({phrase_words(a, kind="attribute") for a in vocabulary.attributes})
        object_phrase: Expr = Ref("object")
        if attributes:
            object_phrase = seq(opt(seq(Ref("attribute"), opt(Ref("attribute")))), Ref("object"))
        rules: dict[str, Expr] = {
            "object": words(*categories),
            "digit": words(*_UNITS),
            "below_hundred": Alt(
                (
                    Ref("digit"),
                    words(*_TEENS),
                    seq(words(*_TENS), opt(Ref("digit"))),
                )
            ),
            # Degrees up to 360, the parser's limit for a turn.
            "number": Alt(
                (
                    Ref("below_hundred"),
                    seq(
                        words("a", "one", "two"),
                        "hundred",
                        opt(seq(opt("and"), Ref("below_hundred"))),
                    ),
                    seq(
                        "three hundred",
                        opt(
                            seq(
                                opt("and"),
                                Alt(
                                    (
                                        Ref("digit"),
                                        words(*_TEENS),
                                        seq(words(*_TENS[:4]), opt(Ref("digit"))),
                                        words("sixty"),
                                    )
                                ),
                            )
                        ),
                    ),
                )
            ),  # fmt: skip
            # An object always takes a determiner, and one per meaning: "the" ("a" and none
            # mean the same to the parser) or a demonstrative, the pointing cue. Offering
            # "go to fridge" as well let the decoder drop a quiet "the" (3 of 120 flite
            # commands, clean and at 20 dB SNR); "go to fridge" is heard as "go to the fridge".
            "goto": Alt(
                (
                    seq(
                        words("go", "move", "walk", "drive", "head", "navigate"),
                        "to",
                        words("this", "that", "the"),
                        object_phrase,
                    ),
                    seq(words("go", "come", "move"), opt("over"), words("here", "there")),
                )
            ),
            "side": seq(opt("to the"), words("left", "right")),
            # Like meters, the unit agrees with the number ("one degree", "ninety degrees"):
            # a singular allowed after any number made "one hundred eighty degrees" come out
            # as "one hundred degree".
            "degrees": Alt((seq("one", "degree"), seq(Ref("number"), "degrees"))),
            "turn": Alt(
                (
                    seq("turn", words("around")),
                    seq("turn", Ref("side"), opt(Ref("degrees"))),
                    seq("turn", Ref("degrees"), Ref("side")),
                )
            ),
            # One spelling per direction: "forwards" differs from "forward" only in a quiet
            # final "s" and means the same, so offering both only lets the decoder swap them
            # (the parser reads either when a command is typed).
            "way": words("forward", "ahead", "back", "backward"),
            # The parser refuses moves beyond 10 m, so the grammar offers no larger distance.
            # The unit agrees with the number: "meter" and "meters" differ only in a quiet
            # final "s", which the decoder confuses when both may follow any number.
            "meters": Alt(
                (
                    seq(words("one", "a"), "meter"),
                    seq(words(*_UNITS[1:], "ten"), "meters"),
                )
            ),
            "move": Alt(
                (
                    seq(words("go", "move", "drive"), Ref("way"), opt(Ref("meters"))),
                    seq(words("go", "move", "drive"), Ref("meters"), Ref("way")),
                )
            ),
            "stop": words("stop", "halt", "stop now", "stop moving"),
            "action": Alt((Ref("goto"), Ref("turn"), Ref("move"), Ref("stop"))),
            "command": seq(
                opt("robot"),
                opt(
                    words(
                        "please",
                        "can you",
                        "could you",
                        "would you",
                        "can you please",
                        "could you please",
                    )
                ),
                Ref("action"),
                opt("please"),
            ),  # fmt: skip
        }
        if attributes:
            rules["attribute"] = words(*attributes)
        return cls(rules=rules)

    # ---- renderings ----

    def jsgf(self) -> str:
        """The grammar as JSGF text (public rule ``<command>``)."""
        lines = ["#JSGF V1.0;", f"grammar {self.name};", ""]
        for rule, expr in self.rules.items():
            visibility = "public " if rule == "command" else ""
            lines.append(f"{visibility}<{rule}> = {_jsgf(expr)};")
        return "\n".join(lines) + "\n"

    @cached_property
    def vocabulary_words(self) -> frozenset[str]:
        """Every word the grammar can emit (what the dictionary must pronounce)."""
        found: set[str] = set()
        for expr in self.rules.values():
            _collect(expr, found)
        return frozenset(found)

    @cached_property
    def _pattern(self) -> re.Pattern[str]:
        return re.compile(_regex(Ref("command"), self.rules) + r"\Z")

    def matches(self, text: str) -> bool:
        """True when ``text`` (words separated by spaces) is a complete sentence of the grammar."""
        normalised = " ".join(text.lower().split())
        return bool(normalised) and self._pattern.match(normalised + " ") is not None

    def sentences(self, rule: str = "command", *, limit: int | None = None) -> Iterable[str]:
        """Enumerate sentences of ``rule`` (depth-first; use ``limit`` for big grammars)."""
        for count, tokens in enumerate(_expand(Ref(rule), self.rules), start=1):
            yield " ".join(tokens)
            if limit is not None and count >= limit:
                return


def _jsgf(expr: Expr) -> str:
    if isinstance(expr, Words):
        return " ".join(expr.words)
    if isinstance(expr, Ref):
        return f"<{expr.name}>"
    if isinstance(expr, Opt):
        return f"[ {_jsgf(expr.item)} ]"
    if isinstance(expr, Seq):
        return " ".join(_jsgf(i) for i in expr.items)
    return "( " + " | ".join(_jsgf(i) for i in expr.items) + " )"


def _regex(expr: Expr, rules: dict[str, Expr]) -> str:
    # Every word renders with a trailing space, so sequences concatenate without separators.
    if isinstance(expr, Words):
        return "".join(re.escape(w) + " " for w in expr.words)
    if isinstance(expr, Ref):
        return _regex(rules[expr.name], rules)
    if isinstance(expr, Opt):
        return f"(?:{_regex(expr.item, rules)})?"
    if isinstance(expr, Seq):
        return "".join(_regex(i, rules) for i in expr.items)
    return "(?:" + "|".join(_regex(i, rules) for i in expr.items) + ")"


def _collect(expr: Expr, found: set[str]) -> None:
    if isinstance(expr, Words):
        found.update(expr.words)
    elif isinstance(expr, Opt):
        _collect(expr.item, found)
    elif isinstance(expr, Seq | Alt):
        for item in expr.items:
            _collect(item, found)


def _expand(expr: Expr, rules: dict[str, Expr]) -> Iterable[tuple[str, ...]]:
    if isinstance(expr, Words):
        yield expr.words
    elif isinstance(expr, Ref):
        yield from _expand(rules[expr.name], rules)
    elif isinstance(expr, Opt):
        yield ()
        yield from _expand(expr.item, rules)
    elif isinstance(expr, Alt):
        for item in expr.items:
            yield from _expand(item, rules)
    else:
        yield from _expand_seq(expr.items, rules)


def _expand_seq(items: tuple[Expr, ...], rules: dict[str, Expr]) -> Iterable[tuple[str, ...]]:
    if not items:
        yield ()
        return
    for head in _expand(items[0], rules):
        for tail in _expand_seq(items[1:], rules):
            yield head + tail
