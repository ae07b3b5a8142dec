"""The per-interaction picture."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from vgpn_bt.sim.plot import plot_interaction
from vgpn_bt.world.semantic_map import load_semantic_map

DATA = Path(__file__).resolve().parents[3] / "vgpn_bt" / "sim" / "data"


def test_the_picture_shows_the_chosen_target_and_the_pointing(tmp_path):
    semantic_map = load_semantic_map(DATA / "worlds" / "scene2.yaml")
    out = plot_interaction(
        tmp_path / "sub" / "turn0.png",
        semantic_map=semantic_map,
        occupancy=semantic_map.load_occupancy(),
        robot_path=[(0.8, 3.2, 0.35), (2.0, 3.0, 0.0), (2.9, 2.6, -0.5)],
        person=(3.0, 4.3, -2.7),
        ray_origin=(3.0, 4.2, 1.6),
        ray_direction=(0.3, -0.7, -0.6),
        floor_point=(3.9, 2.0),
        candidate_ids=["chair_1", "chair_2", "chair_3"],
        target_id="chair_2",
        title="go to that chair -> goto(chair, that)",
    )
    assert out == tmp_path / "sub" / "turn0.png"
    image = np.asarray(Image.open(out).convert("RGB")).astype(int)
    assert image.shape[0] > 300 and image.shape[1] > 300
    green = (image[..., 1] > 180) & (image[..., 0] < 120) & (image[..., 2] < 120)
    assert green.sum() > 100  # the chosen chair is filled green


def test_the_picture_needs_no_map_or_pointing(tmp_path):
    out = plot_interaction(tmp_path / "bare.png", robot_path=[(0, 0, 0), (1, 0, 0)],
                           target_point=(1.0, 0.0))
    assert Image.open(out).size[0] > 300
