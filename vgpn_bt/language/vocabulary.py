"""The words the world gives the parser: object categories and their attributes."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass


@dataclass(frozen=True)
class Vocabulary:
    """Object categories (singular nouns) and attributes (adjectives) known in this world.

    Args:
        categories: e.g. {"chair", "door", "table"}.
        attributes: e.g. {"black", "red", "big"}.
    """

    categories: frozenset[str] = frozenset()
    attributes: frozenset[str] = frozenset()

    @classmethod
    def of(cls, *, categories: Iterable[str] = (), attributes: Iterable[str] = ()) -> Vocabulary:
        """A vocabulary from any iterables, lower-cased."""
        return cls(
            categories=frozenset(c.lower() for c in categories),
            attributes=frozenset(a.lower() for a in attributes),
        )

    def merged(self, other: Vocabulary) -> Vocabulary:
        """The union of two vocabularies."""
        return Vocabulary(
            categories=self.categories | other.categories,
            attributes=self.attributes | other.attributes,
        )
