"""The robot config loader: the sample loads; every error names the file and the field."""

from pathlib import Path

import numpy as np
import pytest

from vgpn_bt.config import ConfigError, load_config

ROOT = Path(__file__).resolve().parents[3]


def test_the_sample_turtlebot2_config_loads():
    config = load_config(ROOT / "config" / "turtlebot2.yaml")
    assert config.port == "/dev/kobuki"
    assert config.tree == ROOT / "trees" / "vgpn.xml"
    assert config.tick_hz == 20.0
    assert config.semantic_map.is_file()
    # the camera 0.60 m up, optical axis pitched up 15 degrees
    assert config.T_base_camera[2, 3] == pytest.approx(0.60)
    assert np.degrees(np.arcsin(config.T_base_camera[2, 2])) == pytest.approx(15.0)


@pytest.mark.parametrize(("text", "field", "problem"), [
    ("base: {port: /dev/kobuki}", "world.semantic_map", "is required"),
    ("bsae: {}", "bsae", "unknown section"),
    ("base: {speed: 1}", "base.speed", "unknown key"),
    ("base: {port: 3}", "base.port", "wrong type"),
    ("world: {semantic_map: nowhere.yaml}", "world.semantic_map", "does not exist"),
    ("tree: {tick_hz: 1000}", "tree.tick_hz", "outside"),
    ("camera: {mount: {xyz: [0, 0]}}", "camera.mount", "T_base_camera"),
    ("base: {initial_pose: [0, 0]}", "base.initial_pose", "[x, y, theta]"),
    ("- just a list", "-", "mapping of sections"),
])
def test_errors_name_the_file_and_field(tmp_path, text, field, problem):
    world = ROOT / "vgpn_bt" / "sim" / "data" / "worlds" / "scene1.yaml"
    path = tmp_path / "robot.yaml"
    if "world" not in text and not text.startswith("-") and field != "world.semantic_map":
        text += f"\nworld: {{semantic_map: {world}}}"
    path.write_text(text)
    with pytest.raises(ConfigError) as raised:
        load_config(path)
    assert raised.value.field == field
    assert str(raised.value).startswith(f"{path}: {field}: ")
    assert problem in str(raised.value)
