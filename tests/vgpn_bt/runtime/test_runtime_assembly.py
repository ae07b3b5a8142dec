"""The one runtime builder, with real parts: the fake Kobuki firmware on a pty driven by the real
driver, the simulator's rendered camera, the real parser, navigation service and tree. The
config's speed limits reach what the base is commanded in the simulator too; a bad config names
the file and the field; a bad tree fails before any device starts."""

import dataclasses
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import py_trees
import pytest

from drivers.kobuki.kinematics import arc_to_velocity
from vgpn_bt.behaviours.loader import TreeFileError
from vgpn_bt.config import load_config
from vgpn_bt.runtime.assembly import DEFAULT_CONFIG, RuntimeBuilder, describe
from vgpn_bt.runtime.simulation import scenario_config
from vgpn_bt.sim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[3]
SCENARIOS = ROOT / "vgpn_bt" / "sim" / "data" / "scenarios"
WORLD = ROOT / "vgpn_bt" / "sim" / "data" / "worlds" / "scene1.yaml"
BROKEN_TREE = ('<root main_tree_to_execute="Main">\n<BehaviorTree ID="Main">\n'
               '<Sequence name="s">\n<NoSuchLeaf name="x"/>\n</Sequence>\n'
               '</BehaviorTree>\n</root>\n')
#: Slower than the navigation's own defaults (0.25 m/s, 1.0-1.5 rad/s).
MAX_LINEAR = 0.1
MAX_ANGULAR = 0.5
BUMP_MARK_LIFETIME_S = 12.5


def slow_config(tmp_path):
    path = tmp_path / "slow.yaml"
    path.write_text(f"world: {{semantic_map: {WORLD}}}\n"
                    f"navigation: {{max_linear: {MAX_LINEAR}, max_angular: {MAX_ANGULAR}, "
                    f"bump_mark_lifetime_s: {BUMP_MARK_LIFETIME_S}}}\n")
    return path


def vgpn(*args, timeout=240):
    return subprocess.run([sys.executable, "-m", "vgpn_bt", *args], capture_output=True,
                          text=True, timeout=timeout, cwd=ROOT)


@pytest.fixture
def sim_runtime(sim_runtime_for, tmp_path):
    """What ``vgpn sim turn_left.yaml --text --config slow.yaml`` builds, not yet ticked."""
    return sim_runtime_for(SCENARIOS / "turn_left.yaml", slow_config(tmp_path))


@pytest.mark.timeout(90)
def test_the_configs_speed_limits_reach_the_base_in_sim_mode(sim_runtime):
    world, runtime = sim_runtime
    navigation = runtime.navigation
    assert navigation.controller.config.desired_linear_vel == pytest.approx(MAX_LINEAR)
    assert navigation.controller.config.max_angular_vel == pytest.approx(MAX_ANGULAR)
    assert navigation.motion_config.max_angular_vel == pytest.approx(MAX_ANGULAR)
    assert runtime.services.navigation is navigation
    assert set(runtime.services.health) == {"base"}  # text input: no listener to watch
    assert runtime.services.mode.state == "ready"
    # The tree turns the fake base through the real driver; nothing it commands is faster.
    start_theta = world.true_pose()[2]
    world.kobuki.log_commands = True
    runtime.speech.say("turn 90 degrees left")
    board = py_trees.blackboard.Blackboard.storage
    for _ in range(400):
        runtime.runner.tick()
        if board.get("/interaction/done") and board["/interaction/done"] >= 1:
            break
        time.sleep(0.05)
    else:
        raise AssertionError("the turn never finished")
    assert board["/command/canonical"] == "turn(left, 90, degree)"
    turned = math.remainder(world.true_pose()[2] - start_theta, math.tau)
    assert turned == pytest.approx(math.pi / 2, abs=0.1)
    rates = [abs(arc_to_velocity(c.speed, c.radius)[1]) for _, c in list(world.kobuki.command_log)]
    assert max(rates) <= MAX_ANGULAR + 0.01, f"commanded {max(rates):.3f} rad/s"
    assert max(rates) >= 0.9 * MAX_ANGULAR  # it turned at the limit, not at some lower speed


@pytest.mark.timeout(300)
def test_vgpn_sim_names_its_config_and_runs_with_it(tmp_path):
    config = slow_config(tmp_path)
    result = vgpn("sim", str(SCENARIOS / "turn_left.yaml"), "--text", "--config", str(config))
    assert result.returncode == 0, result.stderr[-2000:]
    first_line = result.stdout.splitlines()[0]
    assert first_line == describe(load_config(config))
    assert f"{MAX_ANGULAR:g} rad/s" in first_line and str(config) in first_line
    assert "PASS" in result.stdout


def test_the_simulator_runs_with_the_turtlebot2_config_by_default():
    sample = load_config(DEFAULT_CONFIG)
    assert DEFAULT_CONFIG == ROOT / "config" / "turtlebot2.yaml"
    scenario = load_scenario(SCENARIOS / "turn_left.yaml")
    config = scenario_config(sample, scenario)
    # the scenario's world and start pose, the robot's own limits, speech and camera mount
    assert config.semantic_map == WORLD.resolve()
    assert config.initial_pose == (1.5, 2.5, 0.0)
    assert (config.max_linear, config.max_angular) == (sample.max_linear, sample.max_angular)
    assert config.wake_phrase == sample.wake_phrase
    assert (config.T_base_camera == sample.T_base_camera).all()
    assert config.tree == sample.tree and config.tick_hz == sample.tick_hz


def test_the_configs_bump_mark_lifetime_reaches_the_navigation_service(sim_runtime):
    _, runtime = sim_runtime
    assert runtime.navigation.config.bump_mark_lifetime_s == BUMP_MARK_LIFETIME_S
    assert runtime.navigation.bump_marks.lifetime_s == BUMP_MARK_LIFETIME_S


@pytest.mark.parametrize(("text", "field", "problem"), [
    ("navigation: {max_angular: fast}\n", "navigation.max_angular", "wrong type"),
    ("navigation: {max_linear: -0.2}\n", "navigation.max_linear", "must be positive"),
    ("navigation: {bump_mark_lifetime_s: 0}\n", "navigation.bump_mark_lifetime_s",
     "must be positive"),
    ("navigation:\n  max_linear: [0.3\n", "-", "not valid YAML at line"),
])
def test_a_bad_config_is_bad_input_naming_the_file_and_field(tmp_path, text, field, problem):
    config = tmp_path / "bad.yaml"
    config.write_text(f"world: {{semantic_map: {WORLD}}}\n{text}")
    result = vgpn("sim", str(SCENARIOS / "turn_left.yaml"), "--text", "--config", str(config),
                  "--json", timeout=60)
    assert result.returncode == 2, result.stderr[-2000:]
    error = json.loads(result.stdout)["error"]
    assert error.startswith(f"{config}: {field}: "), error
    assert problem in error


def test_the_tree_is_checked_before_the_builder_exists(tmp_path):
    tree = tmp_path / "broken.xml"
    tree.write_text(BROKEN_TREE)
    config = dataclasses.replace(load_config(DEFAULT_CONFIG), tree=tree)
    with pytest.raises(TreeFileError, match=r"broken\.xml:4: .*NoSuchLeaf"):
        RuntimeBuilder(config)


def test_the_bench_rig_checks_the_tree_before_its_world_starts(tmp_path):
    from vgpn_bt.bench.rig import BenchRig, PersonPlacement, SharedModels

    tree = tmp_path / "broken.xml"
    tree.write_text(BROKEN_TREE)
    rig = BenchRig(world=WORLD, robot_pose=(2.5, 2.5, 0.46),
                   person=PersonPlacement(position=(3.5, 3.2)), tree=tree,
                   models=SharedModels(), cache_dir=tmp_path / "cache")
    with pytest.raises(TreeFileError, match=r"broken\.xml:4: .*NoSuchLeaf"):
        rig.start()
    assert rig.world is None, "the fake firmware was started before the tree was checked"
    # the rig runs with the bundled robot config unless given one
    assert rig.config.max_angular == load_config(DEFAULT_CONFIG).max_angular
