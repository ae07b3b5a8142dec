"""The README's tick-by-tick harness example, verbatim, so the documentation cannot rot."""

from pathlib import Path

import py_trees

from vgpn_bt import decision
from vgpn_bt.language.parser import CommandParser
from vgpn_bt.testing import PointingScene, ScriptedNavigation, ScriptedSpeech, TreeHarness
from vgpn_bt.world.semantic_map import load_semantic_map


def test_readme_example(monkeypatch):
    monkeypatch.chdir(Path(__file__).resolve().parents[2])

    S = py_trees.common.Status
    world = load_semantic_map("vgpn_bt/sim/data/worlds/scene2.yaml")
    scene = PointingScene(world, robot_pose=(0.8, 3.2, 0.35), person=(3.0, 4.3))
    scene.point_at("chair_2", error_deg=(10, 5))
    harness = TreeHarness("trees/vgpn.xml", speech=ScriptedSpeech(["go to that chair"]),
                          parser=CommandParser(vocabulary=world.vocabulary()), decision=decision,
                          navigation=ScriptedNavigation(), **scene.services())
    harness.tick()                                   # tick 1: waiting for the wake word
    assert harness.status("interaction/wait_for_wake_word") == S.RUNNING
    harness.tick_until("interaction/act/navigate/go", S.RUNNING)
    assert harness.value("/target/target").object_id == "chair_2"
    harness.navigation.succeed()
    harness.run_interaction()
    assert harness.speaker.spoken == ["I have arrived."]
    assert harness.reached("interaction/act/pointing_needed", S.SUCCESS)
