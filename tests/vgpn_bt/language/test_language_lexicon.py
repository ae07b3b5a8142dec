"""The lexicon file: one class per word, values inside the Instruction's vocabulary."""

import pytest
import yaml

from vgpn_bt.language.lexicon import LEXICON_PATH, Lexicon, LexiconError


def write_variant(tmp_path, change):
    data = yaml.safe_load(LEXICON_PATH.read_text(encoding="utf-8"))
    change(data)
    path = tmp_path / "lexicon.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def test_shipped_lexicon_classes():
    lexicon = Lexicon.load()
    assert lexicon.word_class("go") == "V"
    assert lexicon.word_class("that") == lexicon.word_class("the") == "det"
    assert "that" in lexicon.demonstratives and "the" not in lexicon.demonstratives
    assert lexicon.word_class("leftward") == "rot" and lexicon.word_class("back") == "lin"
    assert lexicon.word_class("2.5") == "num" and lexicon.word_class("1_0") is None
    assert lexicon.word_class("chair") is None


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d["places"].append("go"), "'go' is both"),
        (lambda d: d["verbs"].update(fly=["soar"]), "verbs.fly"),
        (lambda d: d["rotational_directions"].update(up="up"), "direction 'up'"),
        (lambda d: d["units"].update(inch=["inch", 1.0]), "units.inch"),
        (lambda d: d["rewrites"].append(["a", "b", "sometimes"]), "rewrite"),
        (lambda d: d.pop("verbs"), "verbs"),
    ],
)
def test_bad_lexicon_names_the_file_and_field(tmp_path, change, message):
    path = write_variant(tmp_path, change)
    with pytest.raises(LexiconError) as error:
        Lexicon.load(path)
    assert str(path) in str(error.value) and message in str(error.value)
