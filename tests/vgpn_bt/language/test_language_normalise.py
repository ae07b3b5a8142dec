"""Normalisation: numbers, units, left/right, contractions, courtesy, Unicode."""

import pytest

from vgpn_bt.language.errors import NotUnderstood
from vgpn_bt.language.lexicon import Lexicon
from vgpn_bt.language.normalise import Normaliser
from vgpn_bt.language.numbers import numbers_to_digits
from vgpn_bt.language.vocabulary import Vocabulary
from vgpn_bt.language.words import CommandWords

NORMALISER = Normaliser(words=CommandWords(lexicon=Lexicon.load(), vocabulary=Vocabulary.default()))


@pytest.mark.parametrize(
    ("words", "digits"),
    [
        ("ninety", "90"),
        ("forty five", "45"),
        ("one hundred and eighty", "180"),
        ("one hundred eighty", "180"),
        ("a hundred and twenty", "120"),
        ("two thousand", "2000"),
        ("zero", "0"),
        ("nineteen", "19"),
        ("twenty one", "21"),
        ("one and a half", "1.5"),
        ("2 and a half", "2.5"),
        ("half a", "0.5"),
        ("two point five", "2.5"),
        ("zero point two five", "0.25"),
        ("a meter", "1 meter"),
        ("one two", "1 2"),
        ("twenty nineteen", "20 19"),
        ("ninety ninety", "90 90"),
        ("hundred", "hundred"),
        ("a chair", "a chair"),
        ("point", "point"),
    ],
)
def test_spelled_numbers_become_digits(words, digits):
    assert " ".join(numbers_to_digits(words.split(), unit_words={"meter"})) == digits


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("Turn ninety degrees left.", "turn 90 degree leftward"),
        ("turn to the right", "turn rightward"),
        ("move back two metres", "move back 2 meter"),
        ("robot, please go forward 1.5 meters now", "go forward 1.5 meter"),
        ("Could you please stop?", "stop"),
        ("I'd like you to turn left", "turn leftward"),
        ("don't move", "do not move"),
        ("go to the coffee table", "go to the coffee_table"),
        ("turn 30° left", "turn 30 degree leftward"),
        ("go to the café’s door", "go to the cafe door"),
        ("stop right there", "stop"),
        ("turn right there", "turn rightward there"),
        ("back up", "move backward"),
        ("go straight ahead", "go forward"),
        ("go towards that chair", "go to that chair"),
    ],
)
def test_normalised_words(text, words):
    assert " ".join(NORMALISER.words(text)) == words


def test_the_and_that_stay_apart():
    assert NORMALISER.words("go to that chair") != NORMALISER.words("go to the chair")


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("", "no words"),
        ("   ", "no words"),
        ("?!...,;", "no words"),
        ("please", "only courtesy"),
        ("x" * 400, "too long"),
        ("go " * 30, "too long"),
        ("去那里", "not English"),
        ("иди к двери", "not English"),
    ],
)
def test_unusable_text_is_refused_with_a_reason(text, reason):
    with pytest.raises(NotUnderstood, match=reason):
        NORMALISER.words(text)
