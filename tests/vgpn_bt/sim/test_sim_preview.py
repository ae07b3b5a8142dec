"""Scenario previews: the images are written and the staging report is right."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from vgpn_bt.sim.preview import depth_image, main, preview_scenario
from vgpn_bt.sim.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[3] / "vgpn_bt" / "sim" / "data" / "scenarios"


def test_a_pointing_turn_is_previewed_with_its_floor_point(tmp_path):
    (turn,) = preview_scenario(load_scenario(SCENARIOS / "go_there.yaml"), tmp_path)
    assert turn.missing_joints == ()
    assert turn.floor_point == pytest.approx((2.6, 1.4), abs=0.01)
    rgb, depth, plot = (Image.open(p) for p in turn.images)
    assert rgb.size == depth.size == (640, 480)
    assert plot.size[0] > 300
    assert "eyes+wrists seen" in turn.line() and "(2.60, 1.40)" in turn.line()


def test_a_person_behind_the_robot_is_reported_unseen(tmp_path, capsys):
    assert main([str(SCENARIOS / "nobody_in_view.yaml"), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "not seen: right_eye, left_eye, right_wrist, left_wrist" in out
    assert (tmp_path / "nobody_in_view" / "turn0_depth.png").is_file()


def test_depth_pictures_keep_no_reading_black():
    picture = depth_image(np.array([[0, 1000, 8000, 9000]], dtype=np.uint16))
    assert picture[0, 0] == 0
    assert 0 < picture[0, 1] < picture[0, 2] == picture[0, 3]

