"""The grammar path on its own: no spaCy, the same sentences, the same answers."""

from pathlib import Path

import pytest
import yaml

from vgpn_bt.language.errors import NotUnderstood
from vgpn_bt.language.grammar import CommandGrammar
from vgpn_bt.language.lexicon import Lexicon
from vgpn_bt.language.normalise import Normaliser
from vgpn_bt.language.slots import build_instruction
from vgpn_bt.language.vocabulary import Vocabulary
from vgpn_bt.language.words import CommandWords

TABLE = yaml.safe_load(Path(__file__).with_name("sentences.yaml").read_text(encoding="utf-8"))

WORDS = CommandWords(lexicon=Lexicon.load(), vocabulary=Vocabulary.default())
NORMALISER = Normaliser(words=WORDS)
GRAMMAR = CommandGrammar(words=WORDS)


def grammar_only(text: str) -> str:
    words = NORMALISER.words(text)
    return build_instruction(GRAMMAR.frame(words), words=WORDS).canonical


@pytest.mark.parametrize(
    ("text", "canonical"), [tuple(r) for r in TABLE["paper"] + TABLE["understood"]]
)
def test_grammar_alone_understands_the_table(text, canonical):
    assert grammar_only(text) == canonical


@pytest.mark.parametrize(("text", "reason"), [tuple(r) for r in TABLE["rejected"]])
def test_grammar_alone_refuses_the_rejections(text, reason):
    with pytest.raises(NotUnderstood):
        grammar_only(text)


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("go to the table on", "unexpected 'on' after 'go to the table'"),
        ("go to the", "incomplete command"),
        ("what time is it", "not a command: 'what'"),
    ],
)
def test_grammar_says_where_it_stopped(text, reason):
    with pytest.raises(NotUnderstood, match=reason):
        GRAMMAR.frame(NORMALISER.words(text))
