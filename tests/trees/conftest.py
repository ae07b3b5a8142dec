"""Fixtures for tick-by-tick tests of the shipped trees: real parser, decision, pointing
geometry and prompt catalogue; the simulator's camera and person; scripted voice and goals."""

from pathlib import Path

import py_trees
import pytest

from vgpn_bt import decision
from vgpn_bt.language.parser import CommandParser
from vgpn_bt.testing import PointingScene, ScriptedNavigation, ScriptedSpeech, TreeHarness
from vgpn_bt.world.semantic_map import load_semantic_map

ROOT = Path(__file__).resolve().parents[2]
TREES = ROOT / "trees"
WORLDS = ROOT / "vgpn_bt" / "sim" / "data" / "worlds"


@pytest.fixture(scope="session")
def worlds():
    return {name: load_semantic_map(WORLDS / f"{name}.yaml") for name in ("scene1", "scene2")}


@pytest.fixture(scope="session")
def parsers(worlds):
    parsers = {name: CommandParser(vocabulary=world.vocabulary()) for name, world in worlds.items()}
    for parser in parsers.values():
        parser.parse("stop")  # load spaCy once, outside the ticks
    return parsers


@pytest.fixture(scope="session")
def prompts():
    from vgpn_bt.speech.prompts import PromptCatalogue

    return PromptCatalogue.load()


@pytest.fixture
def make_harness(worlds, parsers, prompts):
    """make_harness(tree, utterances, world=..., robot_pose=..., person=..., xml=None)."""
    made = []

    def make(tree="vgpn.xml", utterances=(), *, world="scene2", robot_pose=(0.8, 3.2, 0.35),
             person=(3.0, 4.3), xml=None, **overrides):
        scene = PointingScene(worlds[world], robot_pose=robot_pose, person=person)
        services = {
            "speech": ScriptedSpeech(utterances),
            "parser": parsers[world],
            "prompts": prompts,
            "navigation": ScriptedNavigation(),
            "decision": decision,
            **scene.services(),
            **overrides,
        }
        harness = TreeHarness(TREES / tree, xml=xml, **services)
        harness.scene = scene
        made.append(harness)
        return harness

    yield make
    for harness in made:
        harness.shutdown()
    py_trees.blackboard.Blackboard.clear()
