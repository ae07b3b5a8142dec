"""Text -> the parser's words: one spelling per meaning, so that spaCy's trees stay few.

Typed text and a speech recogniser's output ("robot please turn ninety degrees left") both end up
as the same lower-case words ("turn 90 degree leftward"). The steps, in order: Unicode to ASCII,
case, contractions, punctuation, numbers to digits, unit words singular, courtesy removed at
either end, the lexicon's rewrites (left -> leftward...), multi-word object names joined.
"""

from __future__ import annotations

import itertools
import re
import unicodedata
from collections.abc import Callable

from vgpn_bt.language.errors import NotUnderstood
from vgpn_bt.language.numbers import numbers_to_digits
from vgpn_bt.language.words import JOINER, CommandWords

MAX_CHARACTERS = 300
MAX_WORDS = 24

# Typographic characters a keyboard or a transcript may carry, as their ASCII meaning.
_TYPOGRAPHY = {
    "\u2018": "'",
    "\u2019": "'",
    "\u02bc": "'",
    "\u00b4": "'",
    "\u201c": '"',
    "\u201d": '"',
    "\u00b0": " degree ",
    "\u2212": "-",  # the minus sign
    "\u2013": "-",  # the en dash, a minus sign to some keyboards
}
_DECIMAL_POINT = re.compile(r"(?<=\d)\.(?=\d)")
# A number written from its point (".5"), which would become 5 once punctuation is dropped.
_LEADING_POINT = re.compile(r"(?<![a-z0-9.])\.(?=\d)")
_NOT_WORD = re.compile(r"[^a-z0-9'\u0001\u0002\u0003]+")
# A sign that follows no word or number ("-5", "+ 2", "-five"; not "5-6" or "x-ray"). Punctuation
# is dropped, and "-5 meters" would become 5, so the sign is kept as a word of its own, one that
# no text can contain (control characters are spaces by then), until the numbers are digits.
_SIGN_SYMBOL = re.compile(r"(?<![a-z0-9.])([-+])\s*(?=[a-z0-9.])")
_SIGN_MARKS = {"-": "\u0002", "+": "\u0003"}
# A sign before a number, as the refusal quotes it: the symbol, or the word and a space.
_SIGNS = {"\u0002": "-", "\u0003": "+", "minus": "minus ", "negative": "negative ", "plus": "plus "}
_INTENSIFIED = ("here", "there", "now")


class Normaliser:
    """Turns raw text into the parser's word list.

    Args:
        words: the lexicon and vocabulary in use.
    """

    def __init__(self, *, words: CommandWords) -> None:
        self._words = words
        lexicon = words.lexicon
        self._unit_words = frozenset(lexicon.units) | frozenset(lexicon.unit_aliases)
        self._rewrites = [
            (tuple(a.split()), tuple(b.split()), before_noun)
            for a, b, before_noun in lexicon.rewrites
        ]
        self._prefixes = sorted(
            (tuple(p.split()) for p in lexicon.polite_prefixes), key=len, reverse=True
        )
        self._suffixes = sorted(
            (tuple(p.split()) for p in lexicon.trailing_courtesy), key=len, reverse=True
        )
        self._turn_verbs = frozenset(v for v, acts in lexicon.verbs.items() if "turn" in acts)

    def words(self, text: object) -> list[str]:
        """The parser's words for one command.

        Args:
            text: the typed or transcribed command.

        Returns:
            Lower-case ASCII words, numbers as digits: ``turn 90 degree leftward``.

        Raises:
            NotUnderstood: not text, too long, letters outside English, a signed amount, or no
                command words.
        """
        if not isinstance(text, str):
            raise NotUnderstood(f"expected text, got {type(text).__name__}")
        text = text.strip()
        if len(text) > MAX_CHARACTERS:
            raise NotUnderstood(
                f"too long for a command: {len(text)} characters (limit {MAX_CHARACTERS})"
            )
        ascii_text = _to_ascii(text).lower()
        ascii_text = _SIGN_SYMBOL.sub(lambda sign: f" {_SIGN_MARKS[sign.group(1)]} ", ascii_text)
        words = self._tokenise(ascii_text)
        words = _refuse_signed_amount(numbers_to_digits(words, unit_words=self._unit_words))
        if not words:
            raise NotUnderstood("no words in the command")
        aliases = self._words.lexicon.unit_aliases
        words = [aliases.get(word, word) for word in words]
        words = self._strip_courtesy(words)
        if not words:
            raise NotUnderstood("only courtesy, no command")
        words = self._drop_intensifier(words)
        for pattern, replacement, before_noun in self._rewrites:
            guard = None if before_noun else self._is_noun_like
            words = _replace(words, pattern, replacement, unless_followed_by=guard)
        words = self._join_phrases(words)
        if len(words) > MAX_WORDS:
            raise NotUnderstood(f"too long for a command: {len(words)} words (limit {MAX_WORDS})")
        return words

    def _tokenise(self, text: str) -> list[str]:
        contractions = self._words.lexicon.contractions
        text = _DECIMAL_POINT.sub("\u0001", _LEADING_POINT.sub("0\u0001", text))
        text = _NOT_WORD.sub(" ", text)
        words = []
        for raw in text.split():
            word = contractions.get(raw.strip("'"), raw)
            for part in word.replace("'", " ").split():
                words.append(part.replace("\u0001", "."))
        return [word for word in words if word != "s"]

    def _strip_courtesy(self, words: list[str]) -> list[str]:
        changed = True
        while changed and words:
            changed = False
            for prefix in self._prefixes:
                if tuple(words[: len(prefix)]) == prefix and len(words) > len(prefix):
                    words = words[len(prefix) :]
                    changed = True
                    break
            for suffix in self._suffixes:
                if tuple(words[-len(suffix) :]) == suffix and len(words) > len(suffix):
                    words = words[: -len(suffix)]
                    changed = True
                    break
        if len(words) == 1 and any((words[0],) == p for p in [*self._prefixes, *self._suffixes]):
            return []
        return words

    def _is_noun_like(self, word: str) -> bool:
        """An object, an attribute or an unknown word: what may follow "the left" in a name."""
        return self._words.lexicon.word_class(word) is None

    def _drop_intensifier(self, words: list[str]) -> list[str]:
        """ "stop right there" -> "stop there", but "turn right there" keeps its direction."""
        out = []
        for index, word in enumerate(words):
            following = words[index + 1] if index + 1 < len(words) else None
            previous = words[index - 1] if index else None
            if word == "right" and following in _INTENSIFIED and previous not in self._turn_verbs:
                continue
            out.append(word)
        return out

    def _join_phrases(self, words: list[str]) -> list[str]:
        phrases = self._words.phrases
        if not phrases:
            return words
        longest = max(len(phrase) for phrase in phrases)
        out = []
        index = 0
        while index < len(words):
            for size in range(min(longest, len(words) - index), 1, -1):
                candidate = tuple(words[index : index + size])
                if candidate in phrases:
                    out.append(JOINER.join(candidate))
                    index += size
                    break
            else:
                out.append(words[index])
                index += 1
        return out


def _refuse_signed_amount(words: list[str]) -> list[str]:
    """The words without the sign marks, once no sign stands before a number.

    Raises:
        NotUnderstood: a sign, as a symbol or a word, before a number ("-5", "minus five").
    """
    for sign, following in itertools.pairwise(words):
        if sign in _SIGNS and following[:1].isdigit():
            raise NotUnderstood(
                f"signed amount {_SIGNS[sign] + following!r}: say the direction instead "
                "(forward, back, left, right)"
            )
    return [word for word in words if word not in _SIGN_MARKS.values()]


def _to_ascii(text: str) -> str:
    """ASCII for the parser: accents dropped, symbols and odd spaces as spaces.

    Raises:
        NotUnderstood: a letter or digit with no ASCII form (the command is not English).
    """
    for character, replacement in _TYPOGRAPHY.items():
        text = text.replace(character, replacement)
    decomposed = unicodedata.normalize("NFKD", text)
    out = []
    for character in decomposed:
        if character.isascii():
            out.append(character if character.isprintable() else " ")
            continue
        category = unicodedata.category(character)
        if category == "Mn":
            continue
        if category[0] in "LN":
            raise NotUnderstood(
                f"not English: {character!r} (U+{ord(character):04X}) is not a letter the "
                "command language uses"
            )
        out.append(" ")
    return "".join(out)


def _replace(
    words: list[str],
    pattern: tuple[str, ...],
    replacement: tuple[str, ...],
    *,
    unless_followed_by: Callable[[str], bool] | None,
) -> list[str]:
    if pattern[0] not in words:
        return words
    out: list[str] = []
    index = 0
    size = len(pattern)
    while index < len(words):
        following = words[index + size] if index + size < len(words) else None
        blocked = (
            unless_followed_by is not None
            and following is not None
            and unless_followed_by(following)
        )
        if not blocked and tuple(words[index : index + size]) == pattern:
            out.extend(replacement)
            index += size
        else:
            out.append(words[index])
            index += 1
    return out
