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
