"""`vgpn run`: a bad config is bad input (exit 2); a missing device fails cleanly (exit 1)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
WORLD = ROOT / "vgpn_bt" / "sim" / "data" / "worlds" / "scene1.yaml"


def vgpn(*args):
    return subprocess.run([sys.executable, "-m", "vgpn_bt", *args], capture_output=True,
                          text=True, timeout=120, cwd=ROOT)


def test_bad_config_is_bad_input(tmp_path):
    config = tmp_path / "robot.yaml"
    config.write_text(f"world: {{semantic_map: {WORLD}}}\ntree: {{tick_hz: 0}}\n")
    result = vgpn("run", str(config), "--json")
    assert result.returncode == 2
    assert json.loads(result.stdout)["error"].startswith(f"{config}: tree.tick_hz:")


def test_missing_base_fails_naming_the_port(tmp_path):
    config = tmp_path / "robot.yaml"
    config.write_text(f"base: {{port: {tmp_path}/no-kobuki}}\nworld: {{semantic_map: {WORLD}}}\n")
    result = vgpn("run", str(config), "--json")
    assert result.returncode == 1
    error = json.loads(result.stdout)["error"]
    assert error.startswith(f"Kobuki on {tmp_path}/no-kobuki:")


BROKEN_TREE = ('<root main_tree_to_execute="Main">\n<BehaviorTree ID="Main">\n'
               '<Sequence name="s">\n<NoSuchLeaf name="x"/>\n</Sequence>\n'
               '</BehaviorTree>\n</root>\n')


def test_a_bad_tree_file_fails_before_any_device_is_opened(tmp_path):
    # The Kobuki port does not exist either: the tree's error comes first, so the tree was
    # checked before the base was opened.
    tree = tmp_path / "broken.xml"
    tree.write_text(BROKEN_TREE)
    config = tmp_path / "robot.yaml"
    config.write_text(f"base: {{port: {tmp_path}/no-kobuki}}\nworld: {{semantic_map: {WORLD}}}\n"
                      f"tree: {{file: {tree}}}\n")
    result = vgpn("run", str(config), "--json")
    assert result.returncode == 2, result.stderr[-2000:]
    error = json.loads(result.stdout)["error"]
    assert error.startswith(f"{tree}:4:"), error
    assert "NoSuchLeaf" in error
    assert "Kobuki" not in result.stdout + result.stderr


def test_the_simulator_checks_the_tree_before_its_fake_base_starts(tmp_path):
    from vgpn_bt.behaviours.loader import TreeFileError
    from vgpn_bt.runtime.simulation import run_scenario

    tree = tmp_path / "broken.xml"
    tree.write_text(BROKEN_TREE)
    out = tmp_path / "out"
    scenario = ROOT / "vgpn_bt" / "sim" / "data" / "scenarios" / "move_forward.yaml"
    with pytest.raises(TreeFileError, match=r"broken\.xml:4: .*NoSuchLeaf"):
        run_scenario(scenario, tree=tree, text=True, out_dir=out)
    assert not out.exists(), "the simulator set up its run before checking the tree"
