"""A bump while driving, with the real pieces: the Kobuki driver on the fake firmware's pty, the
real navigation service on scene 1's map, the tree ticked by the harness. The base is commanded
to stop within one tick of the bumper event reaching the tree."""

import time
from pathlib import Path

import py_trees
import pytest

from drivers.kobuki.driver import KobukiDriver
from drivers.kobuki.fake_firmware import FakeKobuki
from vgpn_bt import decision
from vgpn_bt.language.parser import CommandParser
from vgpn_bt.navigation.costmap import Costmap
from vgpn_bt.navigation.service import NavigationService
from vgpn_bt.runtime.localization import ServiceLocalization
from vgpn_bt.testing import ScriptedSpeech, TreeHarness
from vgpn_bt.world.frames import Pose2D
from vgpn_bt.world.semantic_map import load_semantic_map

ROOT = Path(__file__).resolve().parents[3]
S = py_trees.common.Status


def wait_for(condition, timeout=3.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.01)
    return False


@pytest.mark.timeout(60)
def test_bump_while_moving_stops_the_base_within_one_tick():
    world = load_semantic_map(ROOT / "vgpn_bt" / "sim" / "data" / "worlds" / "scene1.yaml")
    start = Pose2D(1.0, 2.5, 0.0)
    fake = FakeKobuki(pose=(start.x, start.y, start.theta)).start()
    driver = KobukiDriver(fake.port).start()
    navigation = None
    harness = None
    try:
        driver.wait_until_streaming(timeout=5.0)
        driver.reset_odometry()
        navigation = NavigationService(driver, Costmap.from_occupancy(world.load_occupancy()),
                                       initial_pose=start).start()
        harness = TreeHarness(
            ROOT / "trees" / "vgpn.xml", speech=ScriptedSpeech(["go forward 2 meters"]),
            parser=CommandParser(vocabulary=world.vocabulary()), decision=decision,
            semantic_map=world, base=driver, navigation=navigation,
            localization=ServiceLocalization(navigation.pose),
        )
        for _ in range(200):
            harness.tick()
            time.sleep(0.05)
            if harness.status("interaction/act/move_by") == S.RUNNING and fake.moving:
                break
        assert fake.moving, "the base never started moving"
        assert harness.mode == "navigating"
        state = harness.node("robot_state")
        fake.set_bumper(0x02)
        assert wait_for(lambda: len(state._events) > 0), "the bump never reached the tree"
        harness.tick()
        assert harness.mode == "estop"
        assert harness.status("safety/stop_base") == S.SUCCESS
        assert harness.status("interaction/act/move_by") == S.INVALID
        assert navigation.status in ("canceled", "aborted")
        assert wait_for(lambda: fake.commanded == (0, 0), timeout=0.2)
        at_stop = fake.true_pose
        time.sleep(0.3)
        assert fake.true_pose[0] < at_stop[0] + 0.01  # it did not go on forward
        assert not fake.moving or fake.commanded[0] <= 0
        fake.set_bumper(0)
        assert wait_for(lambda: harness.tick() is not None and harness.mode == "ready",
                        timeout=5.0)
        harness.tick(2)
        assert harness.mode == "ready"
        assert harness.status("interaction/wait_for_wake_word") == S.RUNNING
    finally:
        if harness is not None:
            harness.shutdown()
        if navigation is not None:
            navigation.stop()
        driver.stop()
        fake.stop()
        py_trees.blackboard.Blackboard.clear()
