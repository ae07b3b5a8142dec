"""The world's words: objects it knows are objects; others are named in the rejection."""

import pytest

from vgpn_bt.language.parser import CommandParser
from vgpn_bt.language.vocabulary import Vocabulary, VocabularyError

WORLD = Vocabulary.of(categories=["chair", "fridge", "sofa", "Coffee Table"], attributes=["black"])


@pytest.fixture(scope="module")
def world_parser():
    return CommandParser(vocabulary=WORLD)


def test_giraffe_is_named(parser):
    result = parser.parse("go to that giraffe")
    assert not result.ok
    assert "giraffe" in result.error
    assert result.unknown_word == "giraffe"


def test_objects_come_from_the_world(world_parser):
    assert world_parser.parse("go to that fridge").canonical == "goto(fridge, that)"
    result = world_parser.parse("go to the door")  # a door in the default vocabulary only
    assert not result.ok and result.unknown_word == "door"
    result = world_parser.parse("go to the red chair")
    assert not result.ok and result.unknown_word == "red"


def test_synonyms_reach_the_world_category(world_parser):
    assert world_parser.parse("go to the couch").canonical == "goto(sofa)"
    assert world_parser.parse("go to that refrigerator").canonical == "goto(fridge, that)"


def test_multi_word_categories(world_parser):
    result = world_parser.parse("go to the black coffee table")
    assert result.ok, result.error
    assert result.instruction.object == "coffee table"


def test_odd_tree_still_understood_by_the_grammar(parser):
    # spaCy attaches "that" as the object of "to" and "trash_can" as a direct object here.
    result = parser.parse("go to that trash can")
    assert result.canonical == "goto(trash can, that)"
    assert result.source == "grammar"
    assert result.template is None


@pytest.mark.parametrize("determiner", ["that", "this"])
def test_demonstratives_and_articles_differ(parser, determiner):
    pointed = parser.parse(f"go to {determiner} big chair")
    named = parser.parse("go to the big chair")
    assert pointed.instruction.demonstrative == determiner
    assert named.instruction.demonstrative is None
    assert pointed.instruction.is_deictic and not named.instruction.is_deictic


def test_default_vocabulary_is_household():
    default = Vocabulary.default()
    assert {"chair", "door", "table", "bed", "sofa", "desk", "fridge"} <= default.categories
    assert {"black", "red", "big", "small"} <= default.attributes


@pytest.mark.parametrize(
    ("content", "message"),
    [("[1", "cannot read"), ("- chair", "mapping"), ("categories: chair", "'categories'")],
)
def test_bad_vocabulary_file(tmp_path, content, message):
    path = tmp_path / "words.yaml"
    path.write_text(content, encoding="utf-8")
    with pytest.raises(VocabularyError) as error:
        Vocabulary.load(path)
    assert str(path) in str(error.value) and message in str(error.value)


def test_vocabulary_of_a_semantic_map(tmp_path):
    from vgpn_bt.world.semantic_map import load_semantic_map

    world = tmp_path / "room.yaml"
    world.write_text(
        "objects:\n"
        "  - {id: fridge_1, category: fridge, attributes: [white], position: [1, 2],"
        " size: [0.7, 0.7, 1.8]}\n"
        "  - {id: chair_1, category: chair, attributes: [black], position: [3, 1],"
        " size: [0.5, 0.5, 0.9]}\n",
        encoding="utf-8",
    )
    room = CommandParser(vocabulary=load_semantic_map(world).vocabulary())
    assert room.parse("go to that white fridge").canonical == "goto(fridge, white, that)"
    assert room.parse("go to the black chair").canonical == "goto(chair, black)"
    assert room.parse("go to the sofa").unknown_word == "sofa"
