"""Spelled-out numbers to digits: "ninety" -> 90, "one hundred and eighty" -> 180, "half a" -> 0.5.

A speech recogniser writes numbers as words; spaCy parses digits and words into different trees,
so every number reaches the parser as digits.
"""

from __future__ import annotations

import re
from collections.abc import Collection, Sequence

from vgpn_bt.language.instruction import format_number

_SMALL = {
    word: value
    for value, word in enumerate(
        [
            "zero",
            "one",
            "two",
            "three",
            "four",
            "five",
            "six",
            "seven",
            "eight",
            "nine",
            "ten",
            "eleven",
            "twelve",
            "thirteen",
            "fourteen",
            "fifteen",
            "sixteen",
            "seventeen",
            "eighteen",
            "nineteen",
        ]
    )
}
_TENS = {
    word: 10 * (index + 2)
    for index, word in enumerate(
        ["twenty", "thirty", "forty", "fifty", "sixty", "seventy", "eighty", "ninety"]
    )
}
_SCALES = {"hundred": 100, "thousand": 1000}
_ARTICLES = ("a", "an")
_DIGITS = re.compile(r"\d+(?:\.\d+)?")


def numbers_to_digits(words: Sequence[str], *, unit_words: Collection[str]) -> list[str]:
    """Replace each spelled-out number in a word list by its digits.

    Args:
        words: lower-case words.
        unit_words: words that are units, so that "a meter" reads as "1 meter".

    Returns:
        The words with numbers as digits ("90", "1.5"); other words unchanged.
    """
    out: list[str] = []
    index = 0
    while index < len(words):
        value, end = _read_number(words, index, unit_words)
        if value is None:
            out.append(words[index])
            index += 1
        else:
            out.append(format_number(value))
            index = end
    return out


def _read_number(
    words: Sequence[str], start: int, unit_words: Collection[str]
) -> tuple[float | None, int]:
    word = words[start]
    following = words[start + 1] if start + 1 < len(words) else None
    if word == "half":
        end = start + 1
        if following in _ARTICLES:
            end += 1
        return 0.5, end
    if word in _ARTICLES and following in unit_words:
        return 1.0, start + 1
    if word in _ARTICLES and following in _SCALES:
        value, end = _read_integer(words, start + 1, implicit_one=True)
    elif _DIGITS.fullmatch(word):
        value, end = float(word), start + 1
    else:
        value, end = _read_integer(words, start, implicit_one=False)
    if value is None:
        return None, start
    if list(words[end : end + 3]) == ["and", "a", "half"]:
        return value + 0.5, end + 3
    if end < len(words) and words[end] == "point" and not _DIGITS.fullmatch(word):
        decimals = ""
        cursor = end + 1
        while cursor < len(words) and _SMALL.get(words[cursor], 10) < 10:
            decimals += str(_SMALL[words[cursor]])
            cursor += 1
        if decimals:
            return float(f"{int(value)}.{decimals}"), cursor
    return value, end


def _read_integer(
    words: Sequence[str], start: int, *, implicit_one: bool
) -> tuple[float | None, int]:
    """An integer in words from ``start``; stops at the first word that cannot continue it."""
    total = 0
    current = 1 if implicit_one else 0
    last = "count" if implicit_one else None
    index = start
    while index < len(words):
        word = words[index]
        if word in _SMALL:
            kind = "unit" if _SMALL[word] < 10 else "teen"
            if last in ("unit", "teen", "count") or (last == "tens" and kind == "teen"):
                break
            current += _SMALL[word]
            last = kind
        elif word in _TENS:
            if last in ("unit", "teen", "tens", "count"):
                break
            current += _TENS[word]
            last = "tens"
        elif word in _SCALES:
            if last not in ("unit", "teen", "tens", "count") or (
                word == "hundred" and current >= 100
            ):
                break
            if word == "hundred":
                current *= 100
            else:
                total += current * 1000
                current = 0
            last = "scale"
        elif (
            word == "and"
            and last == "scale"
            and index + 1 < len(words)
            and (words[index + 1] in _SMALL or words[index + 1] in _TENS)
        ):
            index += 1
            continue
        else:
            break
        index += 1
    if last is None or index == start:
        return None, start
    return float(total + current), index
