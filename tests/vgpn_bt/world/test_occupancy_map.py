"""Occupancy maps from hand-made PGM/PNG + YAML pairs, checked against Nav2 map_io's rules."""

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from vgpn_bt.world.occupancy import (
    FREE,
    MAX_MAP_CELLS,
    OCCUPIED,
    UNKNOWN,
    MapError,
    OccupancyMap,
    load_occupancy_map,
    save_occupancy_map,
)


def write_pgm(path: Path, rows: list[list[int]]) -> None:
    """A binary P5 PGM written byte by byte (maxval 255), rows top first."""
    height, width = len(rows), len(rows[0])
    header = f"P5\n# hand-made\n{width} {height}\n255\n".encode()
    path.write_bytes(header + bytes(v for row in rows for v in row))


def write_yaml(path: Path, **fields) -> Path:
    lines = []
    for key, value in fields.items():
        lines.append(f"{key}: {value}")
    path.write_text("\n".join(lines) + "\n")
    return path


BASE = {
    "resolution": 0.05,
    "origin": "[0.0, 0.0, 0.0]",
    "occupied_thresh": 0.65,
    "free_thresh": 0.196,
    "negate": 0,
}


def map_pair(tmp_path: Path, rows, **overrides) -> Path:
    write_pgm(tmp_path / "room.pgm", rows)
    fields = {"image": "room.pgm", **BASE, **overrides}
    return write_yaml(tmp_path / "room.yaml", **fields)


def test_trinary_saver_values_and_row_flip(tmp_path):
    # Image top row: occupied, free, unknown; bottom row: free, free, occupied.
    path = map_pair(tmp_path, [[0, 254, 205], [254, 254, 0]], mode="trinary")
    occupancy = load_occupancy_map(path)
    assert occupancy.grid.dtype == np.int8
    # Grid row 0 is the image's bottom row.
    assert occupancy.grid.tolist() == [[FREE, FREE, OCCUPIED], [OCCUPIED, FREE, UNKNOWN]]
    assert occupancy.resolution == pytest.approx(0.05)
    assert occupancy.source == path


def test_nav2_free_thresh_025_reads_saver_grey_as_free(tmp_path):
    # Nav2's loader, literally: grey 205 is occ 0.196 < 0.25, so free (slam_toolbox#587).
    path = map_pair(tmp_path, [[205]], free_thresh=0.25)
    assert load_occupancy_map(path).grid.tolist() == [[FREE]]


def test_trinary_thresholds_are_strict(tmp_path):
    # occ = 1 - v/255. v = 89.25 -> occ 0.65 exactly is not representable; pick around it.
    # v=90 -> occ 0.647 (unknown), v=89 -> 0.651 (occupied), v=191 -> 0.251 (unknown),
    # v=192 -> 0.247 (free).
    path = map_pair(tmp_path, [[90, 89, 191, 192]], free_thresh=0.25)
    assert load_occupancy_map(path).grid.tolist() == [[UNKNOWN, OCCUPIED, UNKNOWN, FREE]]


def test_threshold_equal_is_unknown(tmp_path):
    # v = 51 -> occ = 0.8 exactly; with occupied_thresh 0.8 the strict ">" keeps it unknown.
    path = map_pair(tmp_path, [[51, 50]], occupied_thresh=0.8)
    assert load_occupancy_map(path).grid.tolist() == [[UNKNOWN, OCCUPIED]]


def test_mode_defaults_to_trinary(tmp_path):
    path = map_pair(tmp_path, [[0, 254, 128]])
    assert load_occupancy_map(path).grid.tolist() == [[OCCUPIED, FREE, UNKNOWN]]


def test_negate_swaps_black_and_white(tmp_path):
    path = map_pair(tmp_path, [[0, 254, 205]], negate=1)
    # occ = shade: black -> free, white -> occupied, 205 -> 0.804 -> occupied.
    assert load_occupancy_map(path).grid.tolist() == [[FREE, OCCUPIED, OCCUPIED]]


def test_negate_accepts_bool(tmp_path):
    path = map_pair(tmp_path, [[0, 254]], negate="true")
    assert load_occupancy_map(path).grid.tolist() == [[FREE, OCCUPIED]]


def test_scale_mode_maps_between_thresholds_linearly(tmp_path):
    # occ = 1 - v/255; v=153 -> occ 0.4 -> (0.4-0.25)/(0.4)*100 = 37.5 -> rint 38.
    path = map_pair(tmp_path, [[153, 0, 254, 102]], mode="scale", free_thresh=0.25)
    values = load_occupancy_map(path).grid.tolist()[0]
    expected_mid = int(np.rint((1 - 153 / 255 - 0.25) / 0.4 * 100))
    expected_102 = int(np.rint((1 - 102 / 255 - 0.25) / 0.4 * 100))
    assert values == [expected_mid, OCCUPIED, FREE, expected_102]
    assert 0 < expected_mid < expected_102 < 100


def test_scale_mode_transparent_pixels_unknown(tmp_path):
    rgba = np.zeros((1, 3, 4), dtype=np.uint8)
    rgba[0, 0] = (255, 255, 255, 255)  # opaque white -> free
    rgba[0, 1] = (255, 255, 255, 128)  # half transparent -> unknown
    rgba[0, 2] = (0, 0, 0, 255)  # opaque black -> occupied
    Image.fromarray(rgba, mode="RGBA").save(tmp_path / "alpha.png")
    path = write_yaml(tmp_path / "alpha.yaml", image="alpha.png", mode="scale", **BASE)
    assert load_occupancy_map(path).grid.tolist() == [[FREE, UNKNOWN, OCCUPIED]]


def test_trinary_mode_averages_alpha_in(tmp_path):
    rgba = np.zeros((1, 2, 4), dtype=np.uint8)
    rgba[0, 0] = (255, 255, 255, 255)  # shade 1 -> free
    rgba[0, 1] = (255, 255, 255, 0)  # shade (3*1 + 0)/4 = 0.75 -> occ 0.25: not < 0.25 -> unknown
    Image.fromarray(rgba, mode="RGBA").save(tmp_path / "alpha.png")
    path = write_yaml(tmp_path / "alpha.yaml", image="alpha.png", mode="trinary", **BASE)
    assert load_occupancy_map(path).grid.tolist() == [[FREE, UNKNOWN]]


def test_colour_channels_are_averaged(tmp_path):
    rgb = np.zeros((1, 2, 3), dtype=np.uint8)
    rgb[0, 0] = (255, 255, 0)  # shade 2/3 -> occ 0.333 -> unknown
    rgb[0, 1] = (255, 0, 0)  # shade 1/3 -> occ 0.667 -> occupied
    Image.fromarray(rgb, mode="RGB").save(tmp_path / "rgb.png")
    path = write_yaml(tmp_path / "rgb.yaml", image="rgb.png", **BASE)
    assert load_occupancy_map(path).grid.tolist() == [[UNKNOWN, OCCUPIED]]


def test_raw_mode_uses_values_directly(tmp_path):
    path = map_pair(tmp_path, [[0, 37, 100, 101, 255]], mode="raw", negate=1)
    # raw ignores negate; > 100 is unknown.
    assert load_occupancy_map(path).grid.tolist() == [[0, 37, 100, UNKNOWN, UNKNOWN]]


def test_image_path_relative_to_yaml_not_cwd(tmp_path, monkeypatch):
    maps = tmp_path / "maps"
    (maps / "img").mkdir(parents=True)
    write_pgm(maps / "img" / "room.pgm", [[0, 254]])
    write_yaml(maps / "room.yaml", image="img/room.pgm", **BASE)
    monkeypatch.chdir(tmp_path)
    assert load_occupancy_map(Path("maps/room.yaml")).grid.tolist() == [[OCCUPIED, FREE]]


def test_absolute_image_path(tmp_path):
    write_pgm(tmp_path / "room.pgm", [[0]])
    other = tmp_path / "elsewhere"
    other.mkdir()
    path = write_yaml(other / "room.yaml", image=str(tmp_path / "room.pgm"), **BASE)
    assert load_occupancy_map(path).grid.tolist() == [[OCCUPIED]]


def test_origin_and_cell_conversions(tmp_path):
    path = map_pair(tmp_path, [[254] * 4] * 3, origin="[-1.0, 2.0, 0.0]", resolution=0.5)
    occupancy = load_occupancy_map(path)
    assert occupancy.world_to_cell(-1.0, 2.0) == (0, 0)
    assert occupancy.world_to_cell(-0.01, 2.99) == (1, 1)
    assert occupancy.world_to_cell(-1.01, 2.0) == (0, -1)
    assert occupancy.cell_to_world(0, 0) == pytest.approx((-0.75, 2.25))
    assert occupancy.cell_to_world(2, 3) == pytest.approx((0.75, 3.25))
    assert occupancy.extent() == pytest.approx((-1.0, 1.0, 2.0, 3.5))


def test_origin_yaw_rotates_the_grid(tmp_path):
    # A 1-row, 4-column map rotated by +90 degrees: columns run along +y.
    path = map_pair(
        tmp_path, [[0, 254, 254, 254]], origin=f"[1.0, 1.0, {math.pi / 2}]", resolution=1.0
    )
    occupancy = load_occupancy_map(path)
    assert occupancy.origin.theta == pytest.approx(math.pi / 2)
    assert occupancy.cell_to_world(0, 0) == pytest.approx((0.5, 1.5))
    assert occupancy.cell_to_world(0, 3) == pytest.approx((0.5, 4.5))
    assert occupancy.world_to_cell(0.5, 1.5) == (0, 0)
    assert occupancy.world_to_cell(0.5, 3.7) == (0, 2)
    assert occupancy.is_occupied(0.5, 1.5)
    assert occupancy.is_free(0.5, 2.5)
    assert not occupancy.is_occupied(1.5, 1.5)  # outside: unknown, not occupied
    assert occupancy.value_at(1.5, 1.5) == UNKNOWN


def test_is_occupied_and_masks(tmp_path):
    path = map_pair(tmp_path, [[205, 0], [254, 254]], resolution=1.0)
    occupancy = load_occupancy_map(path)
    assert occupancy.is_occupied(1.5, 1.5)
    assert not occupancy.is_occupied(0.5, 1.5)
    assert occupancy.unknown_mask().tolist() == [[False, False], [True, False]]
    assert occupancy.occupied_mask().sum() == 1


def test_round_trip_through_the_saver(tmp_path):
    grid = np.array([[0, 100, -1], [100, 0, 0]], dtype=np.int8)
    original = OccupancyMap.from_grid(grid, resolution=0.1, origin=(0.5, -0.5, 0.1))
    path = save_occupancy_map(original, tmp_path / "saved.yaml")
    loaded = load_occupancy_map(path)
    assert loaded.grid.tolist() == grid.tolist()
    assert loaded.origin.x == pytest.approx(0.5)
    assert loaded.origin.theta == pytest.approx(0.1)


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"resolution": "fine"}, "resolution"),
        ({"resolution": -0.05}, "resolution"),
        ({"origin": "[0.0, 0.0]"}, "origin"),
        ({"origin": "[0.0, 0.0, 0.0, 1.0]"}, "origin"),
        ({"mode": "fancy"}, "mode"),
        ({"negate": 2}, "negate"),
        ({"occupied_thresh": 1.5}, "occupied_thresh"),
        ({"free_thresh": 0.9}, "free_thresh"),
        ({"image": "missing.pgm"}, "image"),
    ],
)
def test_bad_fields_are_named(tmp_path, overrides, field):
    path = map_pair(tmp_path, [[0]], **overrides)
    with pytest.raises(MapError) as caught:
        load_occupancy_map(path)
    assert caught.value.field == field
    assert str(path) in str(caught.value)
    assert f"'{field}'" in str(caught.value)


@pytest.mark.parametrize(
    "missing", ["resolution", "origin", "occupied_thresh", "free_thresh", "negate", "image"]
)
def test_required_keys(tmp_path, missing):
    write_pgm(tmp_path / "room.pgm", [[0]])
    fields = {"image": "room.pgm", **BASE}
    del fields[missing]
    path = write_yaml(tmp_path / "room.yaml", **fields)
    with pytest.raises(MapError, match=missing):
        load_occupancy_map(path)


def test_unreadable_image_and_yaml(tmp_path):
    (tmp_path / "room.pgm").write_bytes(b"not an image")
    path = write_yaml(tmp_path / "room.yaml", image="room.pgm", **BASE)
    with pytest.raises(MapError, match="cannot read image"):
        load_occupancy_map(path)
    bad = tmp_path / "bad.yaml"
    bad.write_text("image: [unclosed\n")
    with pytest.raises(MapError, match="not valid YAML"):
        load_occupancy_map(bad)
    with pytest.raises(MapError, match="cannot read"):
        load_occupancy_map(tmp_path / "nope.yaml")


BAD_PGMS = {
    # header (a few pixels, or none): the one-line message's expected words
    "over-long token": (b"P5\n" + b"9" * 200 + b" 10\n255\n" + bytes(100),
                        "not a readable image (Token too long in file header"),
    "maxval 70000": (b"P5\n10 10\n70000\n" + bytes(400),
                     "maxval must be greater than 0 and less than 65536"),
    # Pillow refuses this one itself (decompression bomb)...
    "100000x100000": (b"P5\n100000 100000\n255\n" + bytes(100),
                      "beyond Pillow's decompression-bomb limit (Image size"),
    # ...and this one we refuse from the header, before decoding (no pixels follow).
    "5000x5000": (b"P5\n5000 5000\n255\n",
                  f"more than the {MAX_MAP_CELLS} pixels accepted: 5000x5000"),
}


@pytest.mark.parametrize("case", BAD_PGMS)
def test_bad_pgm_headers_are_one_line_map_errors(tmp_path, case):
    data, expected = BAD_PGMS[case]
    (tmp_path / "room.pgm").write_bytes(data)
    path = write_yaml(tmp_path / "room.yaml", image="room.pgm", **BASE)
    with pytest.raises(MapError) as caught:
        load_occupancy_map(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: field 'image': cannot read image {tmp_path / 'room.pgm'}: ")
    assert expected in message
    assert "\n" not in message
