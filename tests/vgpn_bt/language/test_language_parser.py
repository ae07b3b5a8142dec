"""The parser as a whole: result fields, the two paths, one spaCy model, threads."""

from concurrent.futures import ThreadPoolExecutor

from vgpn_bt.language.parser import CommandParser

SENTENCES = {
    "go to that black chair": "goto(chair, black, that)",
    "turn ninety degrees left": "turn(left, 90, degree)",
    "move back two meters": "move(backward, 2, meter)",
    "come here": "goto(here)",
    "stop": "stop()",
}


def test_result_fields(parser):
    result = parser.parse("Robot, please go to that black chair!")
    assert result.ok and result.error is None
    assert result.text == "Robot, please go to that black chair!"
    assert result.normalised == "go to that black chair"
    assert result.shape == "V__ROOT(to__prep(obj__pobj(det__det,attr__amod)))"
    assert result.template == "goto-object-attributes"
    assert result.source == "template+grammar"
    data = result.to_json()
    assert set(data) >= {"text", "ok", "canonical", "instruction", "shape", "template", "error"}
    assert data["instruction"]["attributes"] == ["black"]


def test_rejection_fields(parser):
    result = parser.parse("go to the table on")
    assert not result.ok
    assert result.shape is not None
    assert result.to_json()["instruction"] is None and result.to_json()["canonical"] is None


def test_parsers_share_one_model(parser):
    other = CommandParser()
    assert other.pipeline is parser.pipeline
    assert other.pipeline.load() is parser.pipeline.load()


def test_parse_from_many_threads(parser):
    texts = list(SENTENCES) * 20
    with ThreadPoolExecutor(max_workers=4) as pool:
        results = list(pool.map(parser.parse, texts))
    assert [r.canonical for r in results] == [SENTENCES[t] for t in texts]


def test_speech_recogniser_output(parser):
    # What pocketsphinx hands over: lower case, no punctuation, numbers as words.
    assert parser.parse("hey robot turn right by forty five degrees").canonical == (
        "turn(right, 45, degree)"
    )
    assert parser.parse("go forward one meter").canonical == "move(forward, 1, meter)"


def test_the_motion_caps_are_the_limits_the_parser_is_given(parser):
    from vgpn_bt.motion_limits import MotionLimits

    capped = CommandParser(limits=MotionLimits(max_move_m=3, max_turn_deg=90, max_backup_m=0.5))
    assert capped.parse("go forward 3 meters").ok
    assert "navigation.max_move_m" in capped.parse("go forward 4 meters").error
    assert capped.parse("turn left 90 degrees").ok
    assert "navigation.max_turn_deg" in capped.parse("turn left 180 degrees").error
    assert "navigation.max_backup_m" in capped.parse("move back 1 meter").error
    # the default caps are the config's defaults: 10 m, 360 degrees, 2 m back
    assert parser.parse("move back two meters").ok
    assert "navigation.max_backup_m" in parser.parse("move back 2.5 meters").error


def test_a_motion_beyond_its_cap_carries_the_prompt_that_says_why(parser):
    result = parser.parse("move back five meters")
    assert not result.ok
    assert (result.prompt, result.prompt_fields) == (
        "too_far", {"motion": "back up", "limit": "2 meters"})
    assert result.to_json()["prompt"] == "too_far"
    assert result.to_json()["prompt_fields"] == {"motion": "back up", "limit": "2 meters"}
    assert parser.parse("go to the giraffe").prompt is None


def test_a_signed_amount_is_not_understood(parser):
    for text in ("go forward -5 meters", "turn left -90", "move forward +5 meters"):
        result = parser.parse(text)
        assert not result.ok and result.instruction is None, text
        assert "signed amount" in result.error, text
        assert result.prompt is None  # said as "not understood"
