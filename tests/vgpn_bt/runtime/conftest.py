"""The shipped tree over real parts: the Kobuki driver on the fake firmware's pty and the real
navigation service on scene 1's map, ticked by the harness at about 20 Hz; and what the one
runtime builder makes for the simulator."""

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import py_trees
import pytest

from drivers.kobuki.driver import KobukiDriver
from drivers.kobuki.fake_firmware import FakeKobuki
from vgpn_bt import decision
from vgpn_bt.config import load_config
from vgpn_bt.language.parser import CommandParser
from vgpn_bt.navigation.costmap import Costmap
from vgpn_bt.navigation.service import NavigationService
from vgpn_bt.runtime.assembly import DEFAULT_CONFIG, RuntimeBuilder, start_base
from vgpn_bt.runtime.localization import ServiceLocalization
from vgpn_bt.runtime.simulation import scenario_config
from vgpn_bt.sim.scenario import load_scenario
from vgpn_bt.sim.world import SimWorld
from vgpn_bt.testing import ScriptedSpeech, TreeHarness
from vgpn_bt.world.frames import Pose2D
from vgpn_bt.world.semantic_map import load_semantic_map

ROOT = Path(__file__).resolve().parents[3]
SCENE1 = ROOT / "vgpn_bt" / "sim" / "data" / "worlds" / "scene1.yaml"


@dataclass
class RealBaseTree:
    """What a test drives: the tree's harness over the real driver and navigation."""

    harness: TreeHarness
    speech: ScriptedSpeech
    fake: FakeKobuki
    driver: KobukiDriver
    navigation: NavigationService
    world: Any

    def tick_until(self, condition, *, max_ticks: int = 400) -> None:
        """Tick at about 20 Hz until ``condition()``; fails (no timing assertion) if never."""
        for _ in range(max_ticks):
            self.harness.tick()
            if condition():
                return
            time.sleep(0.05)
        raise AssertionError(f"still not {condition} after {max_ticks} ticks")


@pytest.fixture
def real_base_tree():
    """A factory: ``real_base_tree(utterances)`` starts the fake base at (1.0, 2.5, 0) in
    scene 1, the real driver and navigation service, and the shipped vgpn.xml; all of it is
    stopped after the test."""
    started: list[tuple] = []

    def start(utterances: list[str]) -> RealBaseTree:
        world = load_semantic_map(SCENE1)
        pose = Pose2D(1.0, 2.5, 0.0)
        fake = FakeKobuki(pose=(pose.x, pose.y, pose.theta)).start()
        driver = KobukiDriver(fake.port).start()
        parts: list = [fake, driver]
        started.append(parts)
        driver.wait_until_streaming(timeout=5.0)
        driver.reset_odometry()
        navigation = NavigationService(driver, Costmap.from_occupancy(world.load_occupancy()),
                                       initial_pose=pose).start()
        parts.append(navigation)
        speech = ScriptedSpeech(list(utterances))
        harness = TreeHarness(
            ROOT / "trees" / "vgpn.xml", speech=speech,
            parser=CommandParser(vocabulary=world.vocabulary()), decision=decision,
            semantic_map=world, base=driver, navigation=navigation,
            localization=ServiceLocalization(navigation.pose),
        )
        parts.append(harness)
        return RealBaseTree(harness=harness, speech=speech, fake=fake, driver=driver,
                            navigation=navigation, world=world)

    yield start
    for parts in started:
        # stop in reverse: the tree, then navigation, then the driver, then the firmware
        for part in reversed(parts):
            if isinstance(part, TreeHarness):
                part.shutdown()
            else:
                part.stop()
    py_trees.blackboard.Blackboard.clear()


@pytest.fixture
def sim_runtime_for(tmp_path):
    """A factory: ``sim_runtime_for(scenario, config=DEFAULT_CONFIG)`` is (world, runtime) as
    ``vgpn sim SCENARIO --text --config CONFIG`` builds them, not yet ticked: the simulator's
    world and fake firmware, the real driver, the builder's services and tree (prompts are
    synthesised, not played). All of it is closed after the test."""
    from vgpn_bt.perception.estimator import OracleEstimator

    opened: list[dict] = []

    def build(scenario_path: Path, config_path: Path = DEFAULT_CONFIG):
        scenario = load_scenario(scenario_path)
        config = scenario_config(load_config(config_path), scenario)
        world = SimWorld.from_scenario(scenario, T_base_camera=config.T_base_camera)
        parts = {"world": world}
        opened.append(parts)
        parts["base"] = start_base(world.port)
        parts["runtime"] = RuntimeBuilder(config).build(
            base=parts["base"], camera=world.camera, audio=None,
            estimator=OracleEstimator(world.camera.true_people),
            semantic_map=world.semantic_map, occupancy=world.occupancy,
            play=False, tts_dir=tmp_path / "tts",
        )
        return world, parts["runtime"]

    yield build
    for parts in opened:  # the runtime, then the driver, then the simulated world
        if "runtime" in parts:
            parts["runtime"].close()
        if "base" in parts:
            parts["base"].stop()
        parts["world"].close()
    py_trees.blackboard.Blackboard.clear()


# ------------------------------------------------------------------ helpers for runtime tests

SCENARIOS = ROOT / "vgpn_bt" / "sim" / "data" / "scenarios"
S = py_trees.common.Status


def prompt(key: str, **fields: object) -> str:
    """The shipped catalogue's text for a prompt, e.g. ``prompt("device_fault", device="base")``."""
    from vgpn_bt.speech.prompts import PromptCatalogue

    return PromptCatalogue.load().text(key, **fields)


def spoken(runtime) -> list[str]:
    """Everything the robot said since it started."""
    return [utterance.text for utterance in runtime.services.speaker.history]


def tick_until(runtime, condition, *, max_ticks: int, what: str) -> None:
    """Tick at about 20 Hz until ``condition()``; fails (no timing assertion) if never."""
    for _ in range(max_ticks):
        runtime.runner.tick()
        if condition():
            return
        time.sleep(0.05)
    raise AssertionError(f"not {what} after {max_ticks} ticks (said {spoken(runtime)})")


def tick_for(runtime, ticks: int) -> None:
    for _ in range(ticks):
        runtime.runner.tick()
        time.sleep(0.05)


def status(runtime, name: str):
    """The status of the tree node at path ``name`` (e.g. ``interaction/wait_for_wake_word``)."""
    return next(node.status for node in runtime.runner.tree.root.iterate() if node.name == name)


def waiting_for_wake_word(runtime) -> bool:
    return status(runtime, "interaction/wait_for_wake_word") == S.RUNNING


def stands_still(world, seconds: float = 0.4) -> bool:
    """Whether the simulator's true pose does not change over ``seconds``."""
    before = world.true_pose()
    time.sleep(seconds)
    return world.true_pose() == before
