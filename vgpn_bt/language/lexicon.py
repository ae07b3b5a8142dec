"""The closed-class words of the command language (verbs, determiners, directions, units...).

The data lives in ``lexicon.yaml``; this module reads it into a :class:`Lexicon` whose
:meth:`Lexicon.word_class` gives each word the key it has in a shape string and the terminal it is
for the grammar. Both parsing paths share it, so a word means the same thing on either path.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from vgpn_bt.language.instruction import ACTIONS, DIRECTIONS, UNITS

_NUMBER = re.compile(r"\d+(?:\.\d+)?")
NOT_BEFORE_NOUN = "not-before-noun"
LEXICON_PATH = Path(__file__).with_name("lexicon.yaml")

# Word classes: the shape-string key of a word and its grammar terminal (upper-cased).
VERB = "V"
DET = "det"
PLACE = "place"
LINEAR = "lin"
ROTATION = "rot"
NUMBER = "num"
UNIT = "unit"
OBJECT = "obj"
ATTRIBUTE = "attr"


class LexiconError(ValueError):
    """A lexicon file that breaks its format; the message names the file and the field."""


@dataclass(frozen=True)
class Lexicon:
    """The command language's closed word classes.

    Args:
        verbs: verb -> the actions it may express.
        demonstratives: the pointing determiners (this, that).
        articles: determiners that are grammar only (the, a, an).
        places: here, there.
        directions: direction word -> instruction direction.
        linear: the direction words that make a move (the rest make a turn).
        particles: function words keyed by their own spelling (to, by, over).
        units: unit word -> (instruction unit, scale to that unit).
        unit_aliases: plural and short forms -> unit word.
        default_units: action -> the unit an amount without one is in.
        contractions: contraction -> expansion.
        rewrites: (words, replacement, before_noun) rows, applied in order; a row whose
            ``before_noun`` is False is skipped when a noun-like word follows.
        polite_prefixes / trailing_courtesy: word sequences stripped from either end.
        negations: words that make a command refused.
        synonyms: other name -> object category.
    """

    verbs: dict[str, frozenset[str]]
    demonstratives: frozenset[str]
    articles: frozenset[str]
    places: frozenset[str]
    directions: dict[str, str]
    linear: frozenset[str]
    particles: frozenset[str]
    units: dict[str, tuple[str, float]]
    unit_aliases: dict[str, str]
    default_units: dict[str, str]
    contractions: dict[str, str]
    rewrites: tuple[tuple[str, str, bool], ...]
    polite_prefixes: tuple[str, ...]
    trailing_courtesy: tuple[str, ...]
    negations: frozenset[str]
    synonyms: dict[str, str]
    _classes: dict[str, str] = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        groups = [
            (VERB, self.verbs),
            (DET, self.demonstratives | self.articles),
            (PLACE, self.places),
            (LINEAR, self.linear),
            (ROTATION, set(self.directions) - self.linear),
            (UNIT, self.units),
        ]
        groups += [(word, (word,)) for word in self.particles]
        for word_class, words in groups:
            for word in words:
                if word in self._classes:
                    raise LexiconError(
                        f"{word!r} is both {self._classes[word]!r} and {word_class!r}"
                    )
                self._classes[word] = word_class

    def word_class(self, word: str) -> str | None:
        """The class of a closed-class word (``V``, ``det``, ``to``...), or None."""
        if _is_number(word):
            return NUMBER
        return self._classes.get(word)

    @classmethod
    def load(cls, path: str | Path | None = None) -> Lexicon:
        """Read a lexicon file (default: the package's ``lexicon.yaml``).

        Raises:
            LexiconError: a missing file, a bad field, or a word in two classes.
        """
        path = Path(path) if path is not None else LEXICON_PATH
        try:
            data = yaml.safe_load(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, yaml.YAMLError) as error:
            raise LexiconError(f"{path}: cannot read lexicon: {error}") from error
        try:
            return cls._from_mapping(data)
        except (KeyError, TypeError, ValueError) as error:
            raise LexiconError(f"{path}: {error}") from error

    @classmethod
    def _from_mapping(cls, data: dict[str, Any]) -> Lexicon:
        verbs = {verb: frozenset(actions) for verb, actions in data["verbs"].items()}
        for verb, actions in verbs.items():
            if not actions <= set(ACTIONS):
                raise ValueError(f"verbs.{verb}: actions must be among {ACTIONS}")
        linear = dict(data["linear_directions"])
        directions = {**linear, **data["rotational_directions"]}
        for word, direction in directions.items():
            if direction not in DIRECTIONS:
                raise ValueError(f"direction {word!r}: {direction!r} is not one of {DIRECTIONS}")
        units = {}
        for word, (unit, scale) in data["units"].items():
            if unit not in UNITS:
                raise ValueError(f"units.{word}: {unit!r} is not one of {UNITS}")
            units[word] = (unit, float(scale))
        return cls(
            verbs=verbs,
            demonstratives=frozenset(data["demonstratives"]),
            articles=frozenset(data["articles"]),
            places=frozenset(data["places"]),
            directions=directions,
            linear=frozenset(linear),
            particles=frozenset(data["particles"]),
            units=units,
            unit_aliases=dict(data["unit_aliases"]),
            default_units=dict(data["default_units"]),
            contractions=dict(data["contractions"]),
            rewrites=tuple(_rewrite(row) for row in data["rewrites"]),
            polite_prefixes=tuple(data["polite_prefixes"]),
            trailing_courtesy=tuple(data["trailing_courtesy"]),
            negations=frozenset(str(word) for word in data["negations"]),
            synonyms=dict(data.get("synonyms", {})),
        )


def _rewrite(row: list[str]) -> tuple[str, str, bool]:
    if len(row) == 2:
        return str(row[0]), str(row[1]), True
    if len(row) == 3 and row[2] == NOT_BEFORE_NOUN:
        return str(row[0]), str(row[1]), False
    raise ValueError(f"rewrite {row!r}: expected [words, replacement] or a {NOT_BEFORE_NOUN} mark")


def _is_number(word: str) -> bool:
    return _NUMBER.fullmatch(word) is not None
