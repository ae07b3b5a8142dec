"""The words the world gives the parser: object categories and their attributes."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import yaml

DEFAULT_VOCABULARY_PATH = Path(__file__).with_name("default_vocabulary.yaml")


class VocabularyError(ValueError):
    """A vocabulary file that cannot be read; the message names the file and the field."""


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

    @classmethod
    def load(cls, path: str | Path) -> Vocabulary:
        """A vocabulary from a YAML file with ``categories:`` and ``attributes:`` lists.

        Raises:
            VocabularyError: the file is missing, not YAML, or a field is not a list of words.
        """
        path = Path(path)
        try:
            data = yaml.safe_load(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, yaml.YAMLError) as error:
            raise VocabularyError(f"{path}: cannot read vocabulary: {error}") from error
        if not isinstance(data, dict):
            raise VocabularyError(f"{path}: expected a mapping with categories and attributes")
        fields = {}
        for name in ("categories", "attributes"):
            words = data.get(name, [])
            if not isinstance(words, list) or not all(
                isinstance(word, str) and word.strip() for word in words
            ):
                raise VocabularyError(f"{path}: field {name!r} must be a list of words")
            fields[name] = [" ".join(word.split()) for word in words]
        return cls.of(**fields)

    @classmethod
    def default(cls) -> Vocabulary:
        """The household vocabulary shipped with the package (chair, door, table, colours...)."""
        return cls.load(DEFAULT_VOCABULARY_PATH)
