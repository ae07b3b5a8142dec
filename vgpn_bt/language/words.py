"""The words one parser knows: the lexicon's closed classes, the world's objects and attributes."""

from __future__ import annotations

from vgpn_bt.language.lexicon import ATTRIBUTE, OBJECT, Lexicon
from vgpn_bt.language.vocabulary import Vocabulary

JOINER = "_"


class CommandWords:
    """Lexicon and vocabulary together: word classes, object categories, multi-word names.

    Multi-word names ("coffee table") travel through the parser as one word joined by ``_``
    ("coffee_table"), so that they are one tree node; :meth:`category_of` maps them back.

    Args:
        lexicon: the closed-class words.
        vocabulary: the world's object categories and attributes.
    """

    def __init__(self, *, lexicon: Lexicon, vocabulary: Vocabulary) -> None:
        self.lexicon = lexicon
        self.vocabulary = vocabulary
        self._categories = {_joined(name): name for name in vocabulary.categories}
        for other, category in lexicon.synonyms.items():
            if _joined(category) in self._categories:
                self._categories.setdefault(_joined(other), self._categories[_joined(category)])
        self._attributes = {_joined(name): name for name in vocabulary.attributes}
        names = [*self._categories, *self._attributes]
        self.phrases: dict[tuple[str, ...], str] = {
            tuple(name.split(JOINER)): name for name in names if JOINER in name
        }

    def key(self, word: str) -> str | None:
        """The word's class: a lexicon class, ``obj``, ``attr``, or None for an unknown word."""
        word_class = self.lexicon.word_class(word)
        if word_class is not None:
            return word_class
        if word in self._categories:
            return OBJECT
        if word in self._attributes:
            return ATTRIBUTE
        return None

    def category_of(self, word: str) -> str | None:
        """The world's category a noun names (through synonyms), or None."""
        return self._categories.get(word)

    def attribute_of(self, word: str) -> str | None:
        """The world's attribute an adjective names, or None."""
        return self._attributes.get(word)


def _joined(name: str) -> str:
    return JOINER.join(name.lower().replace(JOINER, " ").split())


def spoken(word: str) -> str:
    """A parser word as a person would write it ("coffee_table" -> "coffee table")."""
    return word.replace(JOINER, " ")
