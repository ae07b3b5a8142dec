"""Bad input: always a rejection with a reason, never an exception."""

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("", "no words"),
        ("...?!", "no words"),
        ("\t\n  \r", "no words"),
        ("go to the door " * 700, "too long"),  # about 10 kB
        ("x" * 10_240, "too long"),
        ("去那里", "not English"),
        ("gehen Sie zur Tür ß", "not English"),
        ("🤖🤖🤖", "no words"),
        ("go to the 🪑", "incomplete"),
        ("\x00\x01\x02", "no words"),
        ("12345", "no action word"),
    ],
)
def test_bad_text_is_refused_with_a_reason(parser, text, reason):
    result = parser.parse(text)
    assert not result.ok
    assert result.instruction is None
    assert reason in result.error


@pytest.mark.parametrize("value", [None, 42, b"go to the door", ["go"]])
def test_non_text_is_refused(parser, value):
    result = parser.parse(value)
    assert not result.ok
    assert "expected text" in result.error


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(text=st.text(max_size=120))
def test_never_raises_on_any_text(parser, text):
    result = parser.parse(text)
    assert result.ok == (result.instruction is not None)
    assert result.ok != (result.error is not None)


command_words = st.sampled_from(
    [
        "go",
        "turn",
        "move",
        "stop",
        "to",
        "the",
        "that",
        "this",
        "a",
        "chair",
        "door",
        "black",
        "big",
        "forward",
        "backward",
        "left",
        "right",
        "around",
        "there",
        "here",
        "over",
        "by",
        "90",
        "ninety",
        "degrees",
        "meters",
        "one",
        "two",
        "please",
        "robot",
        "and",
        "not",
        "on",
    ]
)


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(words=st.lists(command_words, min_size=1, max_size=8))
def test_word_salad_gives_a_valid_instruction_or_a_reason(parser, words):
    result = parser.parse(" ".join(words))
    if result.ok:
        assert result.canonical == result.instruction.canonical
    else:
        assert result.error


def test_control_characters_separate_words(parser):
    assert parser.parse("go\x00to the\tdoor").canonical == "goto(door)"
