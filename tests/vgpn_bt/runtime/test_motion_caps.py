"""The config's motion caps reach every source of a motion in the assembled runtime: the parser,
the tree (checked before any device starts) and the navigation service; a spoken motion beyond
its cap is answered with why, and the base does not move."""

import time
from pathlib import Path

import py_trees
import pytest

from vgpn_bt.behaviours.loader import TreeFileError
from vgpn_bt.config import load_config
from vgpn_bt.motion_limits import MotionLimits
from vgpn_bt.runtime.assembly import RuntimeBuilder

ROOT = Path(__file__).resolve().parents[3]
SCENARIOS = ROOT / "vgpn_bt" / "sim" / "data" / "scenarios"
WORLD = ROOT / "vgpn_bt" / "sim" / "data" / "worlds" / "scene1.yaml"
CAPS = MotionLimits(max_move_m=1.5, max_turn_deg=180.0, max_backup_m=0.5)


def capped_config(tmp_path, tree=None):
    path = tmp_path / "capped.yaml"
    tree_line = "" if tree is None else f"tree: {{file: {tree}}}\n"
    path.write_text(f"world: {{semantic_map: {WORLD}}}\n{tree_line}"
                    f"navigation: {{max_move_m: {CAPS.max_move_m}, "
                    f"max_turn_deg: {CAPS.max_turn_deg}, max_backup_m: {CAPS.max_backup_m}}}\n")
    return path


def test_a_tree_constant_beyond_the_configs_cap_fails_before_any_device_starts(tmp_path):
    tree = tmp_path / "far.xml"
    tree.write_text('<root>\n<BehaviorTree ID="T">\n<MoveBy name="far" distance="1.6"/>\n'
                    '</BehaviorTree>\n</root>\n')
    with pytest.raises(TreeFileError) as raised:
        RuntimeBuilder(load_config(capped_config(tmp_path, tree)))
    assert raised.value.line == 3
    assert "'distance'" in str(raised.value) and "navigation.max_move_m" in str(raised.value)
    py_trees.blackboard.Blackboard.clear()


@pytest.mark.timeout(120)
def test_the_caps_reach_the_parser_the_tree_and_the_navigation(sim_runtime_for, tmp_path):
    world, runtime = sim_runtime_for(SCENARIOS / "turn_left.yaml", capped_config(tmp_path))
    assert runtime.services.parser.limits == CAPS
    assert runtime.services.motion_limits == CAPS
    assert runtime.navigation.limits == CAPS
    start = world.true_pose()
    runtime.speech.say("move forward two meters")
    board = py_trees.blackboard.Blackboard.storage
    for _ in range(200):
        runtime.runner.tick()
        if board.get("/interaction/done"):
            break
        time.sleep(0.05)
    else:
        raise AssertionError("the interaction never ended")
    assert board["/interaction/prompt_keys"][-1] == "too_far"
    assert board["/interaction/prompts"][-1] == (
        "Sorry, I can move at most 1.5 meters at a time.")
    assert world.true_pose()[:2] == pytest.approx(start[:2], abs=0.005)
