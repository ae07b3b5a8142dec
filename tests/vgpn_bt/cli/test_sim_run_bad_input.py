"""`vgpn sim` and `vgpn run` on bad input: one line naming the file (or flag) at fault, exit 2.

Through the real console command; the worlds are copies of scene 1 with one thing wrong.
"""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from drivers.kobuki.fake_firmware import FakeKobuki

ROOT = Path(__file__).resolve().parents[3]
WORLDS = ROOT / "vgpn_bt" / "sim" / "data" / "worlds"
TURN_LEFT = ROOT / "vgpn_bt" / "sim" / "data" / "scenarios" / "turn_left.yaml"
NO_WAKE_TREE = ('<root BTCPP_format="4" main_tree_to_execute="Main">\n<BehaviorTree ID="Main">\n'
                '<AlwaysSuccess name="done"/>\n</BehaviorTree>\n</root>\n')


def vgpn(*args, timeout=240):
    result = subprocess.run([sys.executable, "-m", "vgpn_bt", *args, "--json"],
                            capture_output=True, text=True, timeout=timeout, cwd=ROOT)
    assert "Traceback" not in result.stderr, result.stderr[-3000:]
    return result.returncode, json.loads(result.stdout).get("error")


def unsayable_world(folder: Path) -> Path:
    """Scene 1 with its shelf's category a word no dictionary has."""
    for name in ("scene1_map.yaml", "scene1_map.pgm"):
        shutil.copy(WORLDS / name, folder / name)
    world = folder / "world.yaml"
    world.write_text((WORLDS / "scene1.yaml").read_text().replace("category: shelf",
                                                                  "category: zxqvbook"))
    return world


@pytest.mark.parametrize("rate", ["0", "-5", "nan"])
def test_a_bad_rate_names_the_flag_not_the_scenario(rate):
    code, error = vgpn("sim", str(TURN_LEFT), "--text", "--rate", rate, timeout=60)

    assert code == 2
    assert error.startswith("--rate: expected a positive number of Hz"), error


def test_a_tree_the_simulator_cannot_talk_to_names_the_tree(tmp_path):
    tree = tmp_path / "no_wake.xml"
    tree.write_text(NO_WAKE_TREE)

    code, error = vgpn("sim", str(TURN_LEFT), "--text", "--tree", str(tree), timeout=60)

    assert code == 2
    assert error.startswith(f"{tree}: has no WaitForWakeWord node"), error


def test_a_non_utf8_tree_names_the_tree(tmp_path):
    tree = tmp_path / "latin1.xml"
    tree.write_bytes(NO_WAKE_TREE.replace("done", "caf\xe9").encode("latin-1"))

    code, error = vgpn("sim", str(TURN_LEFT), "--text", "--tree", str(tree), timeout=60)

    assert code == 2
    assert error.startswith(f"{tree}:"), error
    assert str(TURN_LEFT) not in error


def test_a_non_utf8_config_names_the_config(tmp_path):
    config = tmp_path / "robot.yaml"
    config.write_bytes(b"speech: {wake_phrase: caf\xe9}\n")

    code, error = vgpn("sim", str(TURN_LEFT), "--text", "--config", str(config), timeout=60)

    assert code == 2
    assert error.startswith(f"{config}:"), error


@pytest.mark.timeout(300)
def test_an_unsayable_wake_phrase_in_audio_mode_names_the_config_field(tmp_path):
    config = tmp_path / "robot.yaml"
    config.write_text(f"speech: {{wake_phrase: hey zorblax}}\n"
                      f"world: {{semantic_map: {WORLDS / 'scene1.yaml'}}}\n")

    code, error = vgpn("sim", str(TURN_LEFT), "--config", str(config))

    assert code == 2
    assert error.startswith(f"{config}: speech.wake_phrase: "), error
    assert "'zorblax'" in error


@pytest.mark.timeout(300)
def test_an_unsayable_category_in_audio_mode_names_the_map_and_the_category(tmp_path):
    world = unsayable_world(tmp_path)
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text(TURN_LEFT.read_text().replace("../worlds/scene1.yaml", str(world)))

    code, error = vgpn("sim", str(scenario))

    assert code == 2
    assert error.startswith(f"{world}: objects[4] (id 'shelf_1'): field 'category': "), error
    assert "'zxqvbook'" in error


def test_run_names_an_unsayable_category_before_any_device_starts(tmp_path):
    world = unsayable_world(tmp_path)
    config = tmp_path / "robot.yaml"
    config.write_text(f"base: {{port: {tmp_path}/no-kobuki}}\nworld: {{semantic_map: {world}}}\n")

    code, error = vgpn("run", str(config), timeout=120)

    assert code == 2  # not 1 for the missing base: the world's words were checked first
    assert error.startswith(f"{world}: objects[4] (id 'shelf_1'): field 'category': "), error
    assert "'zxqvbook'" in error


@pytest.mark.timeout(120)
def test_run_names_a_camera_uri_without_the_needed_modes_and_never_moves_the_base(tmp_path):
    # OpenNI2's Dummy device offers 320x240 depth only; the robot needs 640x480.
    fake = FakeKobuki().start()
    try:
        config = tmp_path / "robot.yaml"
        config.write_text(f"base: {{port: {fake.port}}}\ncamera: {{uri: Dummy}}\n"
                          f"world: {{semantic_map: {WORLDS / 'scene1.yaml'}}}\n")

        code, error = vgpn("run", str(config), timeout=120)

        assert code == 2
        assert error.startswith(f"{config}: camera.uri: Dummy: depth mode"), error
        assert all(command.speed == 0 for _, command in fake.command_log)
        assert fake.true_pose == (0.0, 0.0, 0.0)
    finally:
        fake.stop()
