"""A motion beyond its cap or off the map fails its leaf with the prompt that says why, whether
the parser or the navigation service refuses it."""

import math

import py_trees
import pytest

from vgpn_bt.language.instruction import Instruction
from vgpn_bt.navigation.service import NavigationService
from vgpn_bt.testing import FakeBase
from vgpn_bt.world.frames import Pose2D

S = py_trees.common.Status


@pytest.fixture
def navigation(scene2):
    from vgpn_bt.navigation.costmap import Costmap

    costmap = Costmap.from_occupancy(scene2.load_occupancy())
    service = NavigationService(FakeBase(), costmap)  # not started: nothing drives
    yield service
    service.stop()


def run_motion(leaf_tree, navigation, body, instruction):
    harness = leaf_tree(body, navigation=navigation)
    harness.set("/command/instruction", instruction)
    harness.tick()
    return harness


def test_a_move_from_code_beyond_the_backup_cap_fails_saying_why(leaf_tree, navigation,
                                                                 prompts):
    # An instruction made in code (not by the parser): the navigation refuses it.
    backward = Instruction(action="move", direction="backward", amount=5.0, unit="meter")
    harness = run_motion(leaf_tree, navigation, '<MoveBy name="move"/>', backward)
    assert harness.status("move") == S.FAILURE
    assert harness.value("/interaction/failure") == "too_far"
    fields = harness.value("/interaction/failure_fields")
    assert fields == {"motion": "back up", "limit": "2 meters"}
    assert prompts.text("too_far", **fields) == "Sorry, I can back up at most 2 meters at a time."
    assert navigation.status == "idle"


def test_a_turn_beyond_the_cap_fails_saying_why(leaf_tree, navigation):
    spin = Instruction(action="turn", direction="left", amount=3600.0, unit="degree")
    harness = run_motion(leaf_tree, navigation, '<TurnBy name="turn"/>', spin)
    assert harness.status("turn") == S.FAILURE
    assert harness.value("/interaction/failure") == "too_far"
    assert harness.value("/interaction/failure_fields")["limit"] == "360 degrees"


def test_a_motion_off_the_map_fails_saying_why(leaf_tree, navigation, prompts):
    navigation.set_pose(Pose2D(-50.0, -50.0, 0.0))
    forward = Instruction(action="move", direction="forward", amount=1.0, unit="meter")
    harness = run_motion(leaf_tree, navigation, '<MoveBy name="move"/>', forward)
    assert harness.status("move") == S.FAILURE
    assert harness.value("/interaction/failure") == "off_map"
    assert "where I am" in prompts.text("off_map")


def test_a_motion_within_the_caps_is_sent(leaf_tree, navigation):
    navigation.set_pose(Pose2D(*navigation.costmap.cell_to_world(
        navigation.costmap.shape[0] // 2, navigation.costmap.shape[1] // 2)))
    harness = run_motion(leaf_tree, navigation, '<TurnBy name="turn" angle_deg="-90"/>', None)
    assert harness.status("turn") == S.RUNNING
    assert navigation.result.kind == "turn_by"
    assert navigation.result.goal.theta == pytest.approx(-math.pi / 2)


def test_parse_command_says_a_spoken_motion_beyond_its_cap_is_too_far(leaf_tree, scene2):
    from vgpn_bt.language.parser import CommandParser

    harness = leaf_tree('<ParseCommand name="parse"/>',
                        parser=CommandParser(vocabulary=scene2.vocabulary()))
    harness.set("/speech/transcript", "move back five meters")
    harness.tick(2)
    assert harness.status("parse") == S.FAILURE
    assert harness.value("/interaction/failure") == "too_far"
    assert harness.value("/interaction/failure_fields") == {"motion": "back up",
                                                            "limit": "2 meters"}
    harness.set("/speech/transcript", "go forward -5 meters")
    harness.tick(2)
    assert harness.value("/interaction/failure") == "not_understood"


@pytest.mark.parametrize("leaf", ["TurnBy", "MoveBy"])
def test_the_relative_motions_document_what_each_status_means(leaf):
    from vgpn_bt.behaviours import motion

    doc = getattr(motion, leaf).__doc__
    for meaning in ("RUNNING", "SUCCESS", "FAILURE", "too_far", "off_map", "nothing moves",
                    "reason"):
        assert meaning in doc, f"{leaf} does not say {meaning!r}"
