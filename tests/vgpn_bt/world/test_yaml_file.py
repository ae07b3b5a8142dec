"""The YAML files users write (config, scenario, semantic map): one-line errors, YAML 1.2 floats."""

from pathlib import Path

import pytest

from vgpn_bt.cli import main
from vgpn_bt.config import ConfigError, load_config
from vgpn_bt.sim.scenario import ScenarioError, load_scenario
from vgpn_bt.world.semantic_map import SemanticMapError, load_semantic_map
from vgpn_bt.yaml_file import YamlFileError, read_yaml

ROOT = Path(__file__).resolve().parents[3]
LATIN1 = "# caf\xe9\nbase: {port: /dev/kobuki}\n".encode("latin-1")


def test_a_non_utf8_file_names_the_byte_offset(tmp_path):
    path = tmp_path / "robot.yaml"
    path.write_bytes(LATIN1)
    with pytest.raises(YamlFileError) as raised:
        read_yaml(path)
    assert str(raised.value) == "not UTF-8: byte 0xe9 at byte offset 5"


def test_yaml_and_tree_files_say_the_same_of_the_same_bytes(tmp_path):
    from vgpn_bt.behaviours.loader import TreeFileError, decode_tree_file

    path = tmp_path / "robot.yaml"
    path.write_bytes(LATIN1)
    with pytest.raises(YamlFileError) as yaml_file:
        read_yaml(path)
    with pytest.raises(TreeFileError) as tree:
        decode_tree_file(LATIN1, path="tree.xml")
    assert str(tree.value).startswith(f"tree.xml:1: is {yaml_file.value}; ")


@pytest.mark.parametrize(("load", "error"), [
    (load_config, ConfigError),
    (load_scenario, ScenarioError),
    (load_semantic_map, SemanticMapError),
])
def test_every_yaml_loader_reports_a_non_utf8_file_in_one_line(tmp_path, load, error):
    path = tmp_path / "file.yaml"
    path.write_bytes(LATIN1)
    with pytest.raises(error) as raised:
        load(path)
    assert str(path) in str(raised.value)
    assert "byte offset 5" in str(raised.value)


def test_vgpn_exits_2_on_a_non_utf8_config(tmp_path, capsys):
    path = tmp_path / "robot.yaml"
    path.write_bytes(LATIN1)
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert f"{path}: -: not UTF-8: byte 0xe9 at byte offset 5" in err


@pytest.mark.parametrize(("text", "value"), [
    ("x: 1e-40", 1e-40),
    ("x: 1.0e-40", 1e-40),
    ("x: -2E3", -2000.0),
    ("x: +5e+2", 500.0),
    ("x: 12", 12),
    ("x: '1e-40'", "1e-40"),
])
def test_exponents_without_a_decimal_point_are_numbers(tmp_path, text, value):
    # YAML 1.1 (PyYAML) reads 1e-40 as a string; YAML 1.2 and people read it as a number.
    path = tmp_path / "x.yaml"
    path.write_text(text)
    assert read_yaml(path) == {"x": value}
    assert type(read_yaml(path)["x"]) is type(value)


def test_the_wake_threshold_as_the_readme_writes_it_is_a_number(tmp_path):
    world = ROOT / "vgpn_bt" / "sim" / "data" / "worlds" / "scene1.yaml"
    path = tmp_path / "robot.yaml"
    path.write_text(f"world: {{semantic_map: {world}}}\nspeech: {{wake_threshold: 1e-40}}\n")
    assert load_config(path).wake_threshold == 1e-40
