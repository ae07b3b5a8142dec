"""Fixtures for leaf tests: a one-leaf (or few-leaf) tree built from XML text."""

from pathlib import Path

import py_trees
import pytest

from vgpn_bt.testing import ScriptedNavigation, TreeHarness

ROOT = Path(__file__).resolve().parents[3]
WORLDS = ROOT / "vgpn_bt" / "sim" / "data" / "worlds"


@pytest.fixture(scope="session")
def prompts():
    from vgpn_bt.speech.prompts import PromptCatalogue

    return PromptCatalogue.load()


@pytest.fixture(scope="session")
def scene2():
    from vgpn_bt.world.semantic_map import load_semantic_map

    return load_semantic_map(WORLDS / "scene2.yaml")


@pytest.fixture
def leaf_tree(prompts, tmp_path):
    """leaf_tree(body_xml, **services) -> TreeHarness for <root><BehaviorTree>body</...>."""
    made = []

    def make(body, **services):
        services.setdefault("prompts", prompts)
        services.setdefault("navigation", ScriptedNavigation())
        xml = f'<root><BehaviorTree ID="T">{body}</BehaviorTree></root>'
        harness = TreeHarness(tmp_path / "leaf.xml", xml=xml, **services)
        made.append(harness)
        return harness

    yield make
    for harness in made:
        harness.shutdown()
    py_trees.blackboard.Blackboard.clear()
