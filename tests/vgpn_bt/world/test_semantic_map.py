"""Semantic map loading (DESIGN.md §4); errors name the file, the object and the field."""

import math
from pathlib import Path

import pytest

from vgpn_bt.language.vocabulary import Vocabulary
from vgpn_bt.world.semantic_map import SemanticMapError, load_semantic_map

GOOD = """\
map: maps/room.yaml
objects:
  - id: chair_1
    category: Chair
    attributes: [black]
    position: [2.0, 1.5]
    size: [0.5, 0.5, 0.9]
  - id: bed
    category: bed
    position: [3, -1]
    size: [2.0, 1.6, 0.5]
    yaw: 0.5
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "world.yaml"
    path.write_text(text)
    return path


def test_loads_objects_and_resolves_map_path(tmp_path):
    world = load_semantic_map(write(tmp_path, GOOD))
    assert [o.id for o in world.objects] == ["chair_1", "bed"]
    chair = world.get("chair_1")
    assert chair.category == "chair"
    assert chair.attributes == ("black",)
    assert chair.position == (2.0, 1.5)
    assert chair.yaw == 0.0
    assert world.get("bed").attributes == ()
    assert world.get("bed").yaw == 0.5
    assert world.map_path == tmp_path / "maps" / "room.yaml"
    assert world.vocabulary() == Vocabulary.of(categories={"chair", "bed"}, attributes={"black"})
    assert world.matching("chair", ["black"]) == (chair,)
    assert world.matching("chair", ["red"]) == ()
    with pytest.raises(KeyError, match="sofa"):
        world.get("sofa")


def test_footprint_and_distance(tmp_path):
    bed = load_semantic_map(write(tmp_path, GOOD)).get("bed")
    corners = bed.footprint()
    assert corners.shape == (4, 2)
    assert corners.mean(axis=0) == pytest.approx([3.0, -1.0])
    assert bed.distance_to_floor_point(3.0, -1.0) == 0.0
    # Along the bed's own x axis, 1 m beyond the half-length.
    x = 3.0 + 2.0 * math.cos(0.5)
    y = -1.0 + 2.0 * math.sin(0.5)
    assert bed.distance_to_floor_point(x, y) == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("objects", "index", "object_id", "field"),
    [
        ("  - {category: chair, position: [0, 0], size: [1, 1, 1]}", 0, None, "id"),
        ("  - {id: a, position: [0, 0], size: [1, 1, 1]}", 0, "a", "category"),
        ("  - {id: a, category: two words, position: [0, 0], size: [1, 1, 1]}", 0, "a", "category"),
        ("  - {id: a, category: c, position: [0], size: [1, 1, 1]}", 0, "a", "position"),
        ("  - {id: a, category: c, position: [0, .nan], size: [1, 1, 1]}", 0, "a", "position"),
        ("  - {id: a, category: c, position: [0, 0], size: [1, 0, 1]}", 0, "a", "size"),
        ("  - {id: a, category: c, position: [0, 0], size: [1, 1, 1], yaw: left}", 0, "a", "yaw"),
        (
            "  - {id: a, category: c, position: [0, 0], size: [1, 1, 1], attributes: red}",
            0,
            "a",
            "attributes",
        ),
        (
            "  - {id: a, category: c, position: [0, 0], size: [1, 1, 1], postion: [1, 1]}",
            0,
            "a",
            "postion",
        ),
        (
            "  - {id: a, category: c, position: [0, 0], size: [1, 1, 1]}\n"
            "  - {id: a, category: d, position: [1, 0], size: [1, 1, 1]}",
            1,
            "a",
            "id",
        ),
        (
            "  - {id: a, category: c, position: [0, 0], size: [1, 1, 1]}\n  - just text",
            1,
            None,
            None,
        ),
    ],
)
def test_errors_name_file_object_and_field(tmp_path, objects, index, object_id, field):
    path = write(tmp_path, "objects:\n" + objects + "\n")
    with pytest.raises(SemanticMapError) as caught:
        load_semantic_map(path)
    error = caught.value
    assert error.path == path
    assert error.index == index
    assert error.object_id == object_id
    assert error.field == field
    message = str(error)
    assert str(path) in message
    assert f"objects[{index}]" in message
    if field:
        assert f"'{field}'" in message


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("objects: {a: 1}\n", "objects"),
        ("map: room.yaml\n", "objects"),
        ("objects: []\nmaps: x.yaml\n", "maps"),
        ("objects: []\nmap: 3\n", "map"),
    ],
)
def test_top_level_errors(tmp_path, text, field):
    with pytest.raises(SemanticMapError) as caught:
        load_semantic_map(write(tmp_path, text))
    assert caught.value.field == field
    assert caught.value.index is None


def test_unreadable_files(tmp_path):
    with pytest.raises(SemanticMapError, match="cannot read"):
        load_semantic_map(tmp_path / "missing.yaml")
    with pytest.raises(SemanticMapError, match="not valid YAML"):
        load_semantic_map(write(tmp_path, "objects: [\n"))
    with pytest.raises(SemanticMapError, match="top level"):
        load_semantic_map(write(tmp_path, "- 1\n- 2\n"))


def test_load_occupancy_through_map_key(tmp_path):
    (tmp_path / "room.pgm").write_bytes(b"P5\n2 1\n255\n" + bytes([0, 254]))
    (tmp_path / "room.yaml").write_text(
        "image: room.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.25\n"
    )
    world = load_semantic_map(write(tmp_path, "map: room.yaml\nobjects: []\n"))
    assert world.load_occupancy().grid.tolist() == [[100, 0]]
    no_map = load_semantic_map(write(tmp_path, "objects: []\n"))
    with pytest.raises(SemanticMapError, match="'map'"):
        no_map.load_occupancy()
