"""A restricted pronunciation dictionary: exactly the words a grammar can emit.

A small dictionary keeps the decoder fast to start (0.01 s instead of 0.1 s) and keeps words the
grammar cannot use out of the search. Pronunciations come from the CMU dictionary bundled with
pocketsphinx; words it lacks (a robot's name, say) can be given explicitly.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from functools import lru_cache
from pathlib import Path

#: ARPAbet phones the en-us acoustic model knows (CMU set, no stress marks).
PHONES = frozenset(
    {
        "AA", "AE", "AH", "AO", "AW", "AY", "B", "CH", "D", "DH", "EH", "ER", "EY", "F", "G",
        "HH", "IH", "IY", "JH", "K", "L", "M", "N", "NG", "OW", "OY", "P", "R", "S", "SH", "T",
        "TH", "UH", "UW", "V", "W", "Y", "Z", "ZH",
    }
)  # fmt: skip


class MissingPronunciation(LookupError):
    """A word the grammar needs that no dictionary pronounces.

    Args:
        words: the words without a pronunciation, sorted.
        source: where the pronunciations were looked up.
    """

    def __init__(self, words: Iterable[str], source: str) -> None:
        self.words = tuple(sorted(words))
        super().__init__(
            f"no pronunciation for {', '.join(repr(w) for w in self.words)} in {source}; "
            "give one with extra_pronunciations={word: 'PH ON EMES'} or rename it"
        )


class BadPronunciation(ValueError):
    """An explicitly given pronunciation with phones the acoustic model does not know."""


def cmudict_path() -> Path:
    """The CMU pronouncing dictionary shipped in the pocketsphinx wheel."""
    import pocketsphinx

    return Path(pocketsphinx.get_model_path("en-us/cmudict-en-us.dict"))


@lru_cache(maxsize=2)
def load_cmudict(path: Path | None = None) -> Mapping[str, tuple[str, ...]]:
    """Read a CMU-format dictionary: word -> its pronunciations (``the`` -> ("DH AH", "DH IY")).

    Variant entries ``word(2)`` are folded into their word. Loaded once per path.
    """
    path = cmudict_path() if path is None else path
    entries: dict[str, list[str]] = {}
    with path.open(encoding="utf-8") as handle:
        for line in handle:
            word, _, phones = line.strip().partition(" ")
            if not phones:
                continue
            base = word.split("(", 1)[0]
            entries.setdefault(base, []).append(" ".join(phones.split()))
    return {word: tuple(prons) for word, prons in entries.items()}


def restricted_dictionary(
    words: Iterable[str],
    *,
    extra_pronunciations: Mapping[str, str] | None = None,
    source: Path | None = None,
) -> dict[str, tuple[str, ...]]:
    """Pronunciations for exactly ``words``.

    Args:
        words: the words needed (lower case).
        extra_pronunciations: word -> "PH ON ES", used before the CMU dictionary.
        source: a CMU-format dictionary file (default: the bundled one).

    Returns:
        word -> pronunciations, for every word.

    Raises:
        MissingPronunciation: names every word that has none.
        BadPronunciation: an extra pronunciation with an unknown phone.
    """
    extra = {w.lower(): p for w, p in (extra_pronunciations or {}).items()}
    for word, phones in extra.items():
        unknown = sorted(set(phones.upper().split()) - PHONES)
        if unknown or not phones.split():
            raise BadPronunciation(
                f"pronunciation {phones!r} for {word!r} has phones the model does not know: "
                f"{unknown or 'none given'}"
            )
    cmudict = load_cmudict(source)
    result: dict[str, tuple[str, ...]] = {}
    missing = []
    for word in sorted(set(words)):
        if word in extra:
            result[word] = (" ".join(extra[word].upper().split()),)
        elif word in cmudict:
            result[word] = cmudict[word]
        else:
            missing.append(word)
    if missing:
        raise MissingPronunciation(missing, str(source or cmudict_path()))
    return result


def dictionary_text(pronunciations: Mapping[str, tuple[str, ...]]) -> str:
    """The CMU-format text pocketsphinx loads (``word(2)`` for variants)."""
    lines = []
    for word, prons in sorted(pronunciations.items()):
        for index, phones in enumerate(prons, start=1):
            lines.append(f"{word if index == 1 else f'{word}({index})'} {phones}")
    return "\n".join(lines) + "\n"
