"""Tree-file constants within their ranges: non-finite numbers, counts below their minimum and
motions beyond the config's caps are errors naming the file, the line and the attribute."""

import json
import subprocess
import sys
from pathlib import Path

import py_trees
import pytest

from vgpn_bt.behaviours.loader import TreeFileError, load_tree
from vgpn_bt.behaviours.nodes import build_registry
from vgpn_bt.behaviours.ports import Param
from vgpn_bt.behaviours.services import Services
from vgpn_bt.motion_limits import MotionLimits

ROOT = Path(__file__).resolve().parents[3]
WORLD = ROOT / "vgpn_bt" / "sim" / "data" / "worlds" / "scene1.yaml"


@pytest.fixture(autouse=True)
def clean_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


def tree_text(node: str) -> str:
    return f'<root>\n<BehaviorTree ID="T">\n<Sequence name="s">\n{node}\n</Sequence>\n' \
           '</BehaviorTree>\n</root>\n'


def build(tmp_path, node, services=None):
    path = tmp_path / "tree.xml"
    path.write_text(tree_text(node))
    return load_tree(path, build_registry(services))


@pytest.mark.parametrize(("node", "tag", "attribute", "problem"), [
    ('<Timeout name="t" duration="nan"><AlwaysSuccess name="a"/></Timeout>', "Timeout",
     "duration", "not a finite number"),
    ('<Timeout name="t" duration="inf"><AlwaysSuccess name="a"/></Timeout>', "Timeout",
     "duration", "not a finite number"),
    ('<Timeout name="t" duration="-1"><AlwaysSuccess name="a"/></Timeout>', "Timeout",
     "duration", "below the minimum 0"),
    ('<RetryUntilSuccessful name="r" num_attempts="-5"><AlwaysSuccess name="a"/>'
     '</RetryUntilSuccessful>', "RetryUntilSuccessful", "num_attempts", "below the minimum 1"),
    ('<Repeat name="r" num_cycles="-2"><AlwaysSuccess name="a"/></Repeat>', "Repeat",
     "num_cycles", "below the minimum -1"),
    ('<CaptureFrame name="c" timeout="nan"/>', "CaptureFrame", "timeout", "finite"),
    ('<MoveBy name="m" distance="1000"/>', "MoveBy", "distance", "navigation.max_move_m"),
    ('<MoveBy name="m" distance="inf"/>', "MoveBy", "distance", "not a finite number"),
    ('<MoveBy name="m" distance="nan"/>', "MoveBy", "distance", "not a finite number"),
    ('<MoveBy name="m" distance="-3"/>', "MoveBy", "distance", "navigation.max_backup_m"),
    ('<MoveBy name="m" default_distance="11"/>', "MoveBy", "default_distance",
     "navigation.max_move_m"),
    ('<TurnBy name="t" angle_deg="inf"/>', "TurnBy", "angle_deg", "not a finite number"),
    ('<TurnBy name="t" angle_deg="-720"/>', "TurnBy", "angle_deg", "navigation.max_turn_deg"),
    ('<TurnBy name="t" default_deg="400"/>', "TurnBy", "default_deg", "navigation.max_turn_deg"),
])
def test_a_constant_out_of_range_names_file_line_and_attribute(tmp_path, node, tag, attribute,
                                                               problem):
    with pytest.raises(TreeFileError) as raised:
        build(tmp_path, node)
    assert (raised.value.line, raised.value.tag) == (4, tag)
    message = str(raised.value)
    assert message.startswith(f"{tmp_path / 'tree.xml'}:4: <{tag}> ")
    assert f"'{attribute}'" in message
    assert problem in message


@pytest.mark.parametrize("node", [
    '<MoveBy name="m" distance="10"/>',
    '<MoveBy name="m" distance="-2"/>',
    '<MoveBy name="m" default_distance="10"/>',
    '<TurnBy name="t" angle_deg="-360"/>',
    '<Repeat name="r" num_cycles="-1"><AlwaysSuccess name="a"/></Repeat>',
    '<Timeout name="t" duration="0.5"><AlwaysSuccess name="a"/></Timeout>',
])
def test_constants_within_range_build(tmp_path, node):
    build(tmp_path, node)


@pytest.mark.parametrize("child", ["AlwaysSuccess", "AlwaysFailure"])
def test_repeat_zero_times_succeeds_without_ticking_its_child(tmp_path, child):
    # BehaviorTree.CPP v4 (repeat_node.cpp): no cycle to run is SUCCESS at once; py_trees'
    # Repeat counted successes up to 0, i.e. forever (RUNNING), or failed with its child.
    tree = build(tmp_path, f'<Repeat name="r" num_cycles="0"><{child} name="c"/></Repeat>')
    repeat = next(node for node in tree.root.iterate() if node.name == "r")

    for _ in range(3):
        tree.root.tick_once()
        assert repeat.status == py_trees.common.Status.SUCCESS
        assert repeat.children[0].status == py_trees.common.Status.INVALID  # never ticked


def test_the_caps_are_the_ones_the_services_carry(tmp_path):
    node = '<MoveBy name="m" distance="1"/>'
    build(tmp_path, node)
    with pytest.raises(TreeFileError, match="beyond the limit of 0.5 meters"):
        build(tmp_path, node, Services(motion_limits=MotionLimits(max_move_m=0.5)))


def test_a_motion_given_in_code_is_refused_by_the_leaf_as_well():
    from vgpn_bt.behaviours.motion import MoveBy, TurnBy

    with pytest.raises(ValueError, match="navigation.max_move_m"):
        MoveBy("m", navigation=None, distance=11.0)
    with pytest.raises(ValueError, match="finite"):
        TurnBy("t", navigation=None, angle_deg=float("inf"))


def test_param_conversion_refuses_non_finite_numbers_and_checks_ranges():
    param = Param("x", float, "a number", minimum=0.0, maximum=2.0)
    assert param.convert("1.5") == 1.5
    for text in ("nan", "inf", "-inf", "1e999"):
        with pytest.raises(ValueError, match="not a finite number"):
            param.convert(text)
    with pytest.raises(ValueError, match="above the maximum 2"):
        param.convert("2.5")
    with pytest.raises(ValueError, match="below the minimum 1"):
        Param("n", int, "a count", minimum=1).convert("0")


def test_an_optional_param_has_no_default_and_is_not_required():
    param = Param("x", float, "absent: from the instruction", optional=True)
    assert not param.required and param.default is None


def vgpn(*args):
    return subprocess.run([sys.executable, "-m", "vgpn_bt", *args], capture_output=True,
                          text=True, timeout=120, cwd=ROOT)


def test_tree_check_refuses_a_move_beyond_the_configs_cap(tmp_path):
    tree = tmp_path / "far.xml"
    tree.write_text(tree_text('<MoveBy name="far" distance="1000"/>'))
    result = vgpn("tree", "check", str(tree))
    assert result.returncode == 2
    last_line = result.stderr.strip().splitlines()[-1]
    assert last_line.startswith(f"vgpn: error: {tree}:4: <MoveBy> ")
    assert "'distance'" in result.stderr and "navigation.max_move_m" in result.stderr
    assert "Traceback" not in result.stderr
    # the caps are the config's: a lower one refuses what the default allows
    tree.write_text(tree_text('<MoveBy name="near" distance="3"/>'))
    assert vgpn("tree", "check", str(tree)).returncode == 0
    config = tmp_path / "robot.yaml"
    config.write_text(f"world: {{semantic_map: {WORLD}}}\nnavigation: {{max_move_m: 2}}\n")
    capped = vgpn("tree", "check", str(tree), "--config", str(config), "--json")
    assert capped.returncode == 2
    assert "beyond the limit of 2 meters (navigation.max_move_m)" in capped.stderr
    shipped = vgpn("tree", "check", "trees/vgpn.xml", "--config", str(config), "--json")
    assert shipped.returncode == 0, shipped.stderr
    assert json.loads(shipped.stdout)["files"][0]["ok"] is True
