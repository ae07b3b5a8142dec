"""Table-driven: sentences and their canonical strings, and sentences that must be refused.

The table is ``sentences.yaml`` beside this file (also read by the grammar-only tests).
"""

from pathlib import Path

import pytest
import yaml

TABLE = yaml.safe_load(Path(__file__).with_name("sentences.yaml").read_text(encoding="utf-8"))
PAPER_EXAMPLES = [tuple(row) for row in TABLE["paper"]]
UNDERSTOOD = [tuple(row) for row in TABLE["understood"]]
REJECTED = [tuple(row) for row in TABLE["rejected"]]


def test_paper_examples_are_the_papers():
    assert PAPER_EXAMPLES == [
        ("go to that chair", "goto(chair, that)"),
        ("go there", "goto(there)"),
        ("go to that black chair", "goto(chair, black, that)"),
        ("turn 90 degree left", "turn(left, 90, degree)"),
    ]


@pytest.mark.parametrize(("text", "canonical"), PAPER_EXAMPLES)
def test_paper_examples(parser, text, canonical):
    result = parser.parse(text)
    assert result.ok, result.error
    assert result.canonical == canonical
    assert result.instruction.canonical == canonical


@pytest.mark.parametrize(("text", "canonical"), UNDERSTOOD)
def test_understood(parser, text, canonical):
    result = parser.parse(text)
    assert result.error is None
    assert result.ok
    assert result.canonical == canonical


@pytest.mark.parametrize(("text", "reason"), REJECTED)
def test_rejected_with_reason(parser, text, reason):
    result = parser.parse(text)
    assert not result.ok
    assert result.instruction is None and result.canonical is None
    assert reason in result.error


def test_tables_are_large_enough():
    assert len(PAPER_EXAMPLES) + len(UNDERSTOOD) >= 80
    assert len(REJECTED) >= 20
    texts = [text for text, _ in UNDERSTOOD + REJECTED]
    assert len(set(texts)) == len(texts)
