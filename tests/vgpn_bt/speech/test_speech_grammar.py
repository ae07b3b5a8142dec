"""The command grammar and its restricted dictionary, cross-checked against the parser."""

from __future__ import annotations

import random

import pytest

from vgpn_bt.language.vocabulary import Vocabulary
from vgpn_bt.speech.dictionary import (
    BadPronunciation,
    MissingPronunciation,
    dictionary_text,
    load_cmudict,
    restricted_dictionary,
)
from vgpn_bt.speech.grammar import CommandGrammar, GrammarError

WORLD = Vocabulary.of(categories=["chair", "door", "coffee table"], attributes=["black", "red"])


def test_jsgf_names_the_world_words():
    jsgf = CommandGrammar.for_vocabulary(WORLD).jsgf()

    assert jsgf.startswith("#JSGF V1.0;")
    assert "public <command>" in jsgf
    assert "coffee table" in jsgf and "black" in jsgf
    assert "sofa" not in jsgf


@pytest.mark.parametrize(
    "sentence",
    [
        "go to that black chair",
        "go to the coffee table",
        "go there",
        "come here",
        "come over here",
        "turn left",
        "turn to the right",
        "turn around",
        "turn ninety degrees left",
        "turn right forty five degrees",
        "turn one hundred and eighty degrees to the left",
        "turn one degree left",
        "move forward",
        "go back two meters",
        "move backward ten meters",
        "go forward one meter",
        "drive a meter back",
        "stop",
        "halt",
        "please go to this red door",
        "could you turn left please",
        "robot stop",
    ],
)
def test_command_sentences_are_complete(sentence):
    assert CommandGrammar.for_vocabulary(WORLD).matches(sentence)


@pytest.mark.parametrize(
    "sentence",
    [
        "",
        "go to the",
        "go to the table on",
        "go to the sofa",  # not in this world
        "turn",
        "move forward eleven meters",  # beyond the parser's 10 m limit
        "go forward two meter",  # the unit agrees with the number
        "go forward one meters",
        "move forwards",  # one spelling per direction: "forwards" is heard as "forward"
        "turn one hundred eighty degree left",  # so does the angle's
        "what time is it",
        "go to the chair stop",
        "go to chair",  # an object takes a determiner: heard as "go to the chair"
        "go to a chair",  # "a" means what "the" means: one of them is offered
    ],
)
def test_incomplete_or_foreign_sentences_do_not_match(sentence):
    assert not CommandGrammar.for_vocabulary(WORLD).matches(sentence)


def test_unspeakable_vocabulary_term_is_an_error():
    with pytest.raises(GrammarError, match="chair2"):
        CommandGrammar.for_vocabulary(Vocabulary.of(categories=["chair2"]))


def test_default_vocabulary_is_the_language_packages():
    words = CommandGrammar.for_vocabulary(None).vocabulary_words

    assert set(Vocabulary.default().attributes) <= words
    assert {"trash", "can", "coffee"} <= words


def test_every_grammar_word_is_pronounced_with_all_variants():
    grammar = CommandGrammar.for_vocabulary(None)
    pronunciations = restricted_dictionary(grammar.vocabulary_words)

    assert set(pronunciations) == grammar.vocabulary_words
    assert pronunciations["the"] == ("DH AH", "DH IY")
    text = dictionary_text(pronunciations)
    assert "the(2) DH IY" in text


def test_a_missing_pronunciation_names_every_word():
    with pytest.raises(MissingPronunciation) as caught:
        restricted_dictionary(["chair", "zorbleflax", "qwxv"])

    assert caught.value.words == ("qwxv", "zorbleflax")
    assert "zorbleflax" in str(caught.value) and "cmudict" in str(caught.value)


def test_extra_pronunciations_win_and_are_checked():
    prons = restricted_dictionary(
        ["turtlebot"], extra_pronunciations={"turtlebot": "t er t ah l b aa t"}
    )
    assert prons["turtlebot"] == ("T ER T AH L B AA T",)

    with pytest.raises(BadPronunciation, match="XX"):
        restricted_dictionary(["robot"], extra_pronunciations={"robot": "R XX"})


def test_cmudict_is_loaded_once():
    assert load_cmudict() is load_cmudict()


def test_sentences_of_the_grammar_are_understood_by_the_parser():
    """What the recogniser can say, the parser must understand (cross-check, sampled); a motion
    beyond the config's caps ("move nine meters back") is understood, and refused saying why."""
    from vgpn_bt.language.parser import CommandParser

    grammar = CommandGrammar.for_vocabulary(WORLD)
    sentences = list(grammar.sentences())
    sample = random.Random(4).sample(sentences, 150)
    parser = CommandParser(vocabulary=WORLD)

    results = {s: parser.parse(s) for s in sample}
    refused = {s: r.error for s, r in results.items() if not r.ok and r.prompt != "too_far"}
    assert not refused, refused
