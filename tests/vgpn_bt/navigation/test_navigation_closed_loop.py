"""Closed loop: the navigation service driving the real Kobuki driver against the fake firmware
through a pseudo-terminal, on odometry. The fake's true pose is the ground truth."""

import math
import time

import numpy as np
import pytest

from vgpn_bt.motion_limits import MotionLimits
from vgpn_bt.navigation.service import NavigationService
from vgpn_bt.world.frames import Pose2D
from vgpn_bt.world.occupancy import OccupancyMap

from .conftest import RES


def true_pose(fake) -> Pose2D:
    return Pose2D(*fake.true_pose)


@pytest.mark.timeout(90)
def test_reaches_a_goal_around_the_wall(room, base_factory, tmp_path):
    costmap, world = room
    start = Pose2D(1.9, 2.4, 0.0)
    fake, driver = base_factory(start, world)
    goal = Pose2D(3.1, 2.4, -math.pi / 2)
    with NavigationService(driver, costmap, initial_pose=start, plot_dir=tmp_path) as nav:
        goal_id = nav.send_goal(goal)
        assert nav.wait(timeout=75) == "succeeded"
        result = nav.result_of(goal_id)
    truth = true_pose(fake)
    assert truth.distance_to(goal) <= 0.1
    assert abs(math.remainder(truth.theta - goal.theta, 2 * math.pi)) <= 0.15
    assert result.reason == "arrived"
    assert result.recoveries == []
    # It went around the wall (over y = 3 m) and never hit anything.
    trace = np.array(result.trace)
    assert trace[:, 1].max() > 3.0
    assert fake.collision.contacts == 0
    assert result.plot is not None and result.plot.stat().st_size > 10_000
    assert not fake.moving


@pytest.mark.timeout(90)
def test_bumper_hit_stops_backs_off_and_recovers(room, base_factory):
    costmap, world = room
    # A pole the map does not know about, right on the straight path.
    grid = world.grid.copy()
    r, c = world.world_to_cell(2.0, 4.0)
    grid[r - 2 : r + 2, c - 2 : c + 2] = 100
    true_world = OccupancyMap.from_grid(grid, resolution=RES)
    start = Pose2D(1.4, 4.0, 0.0)
    fake, driver = base_factory(start, true_world)
    goal = Pose2D(2.7, 4.0, 0.0)
    fake.log_commands = True
    with NavigationService(driver, costmap, initial_pose=start) as nav:
        goal_id = nav.send_goal(goal)
        state = nav.wait(timeout=80)
        result = nav.result_of(goal_id)
        trips = list(nav.safety.trips)
    assert trips and trips[0].kind == "bumper"
    assert result.trips and result.trips[0].kind == "bumper"
    # A stop is the first or second command the base receives after the bump (within one
    # feedback frame), then the safety controller reverses.
    bump_time = trips[0].stamp
    after = [(arrival, cmd) for arrival, cmd in fake.command_log if arrival >= bump_time]
    first_stop = next(k for k, (_, cmd) in enumerate(after) if cmd.speed == 0)
    assert first_stop <= 1
    assert any(cmd.speed < 0 for _, cmd in after[first_stop : first_stop + 20])
    # A recovery ran, then a replan went around what the bumper found.
    assert result.recoveries[0] == "back_up"
    assert len(result.plans) >= 2
    assert state == "succeeded", result.to_json()
    assert true_pose(fake).distance_to(goal) <= 0.1


@pytest.mark.timeout(60)
def test_turn_by_and_move_by_on_odometry(room, base_factory):
    costmap, world = room
    start = Pose2D(1.0, 1.0, 0.0)
    fake, driver = base_factory(start, world)
    # The last turn is more than the default cap of one full turn.
    limits = MotionLimits(max_turn_deg=450.0)
    with NavigationService(driver, costmap, initial_pose=start, limits=limits) as nav:
        nav.turn_by(math.pi / 2)
        assert nav.wait(timeout=20) == "succeeded"
        assert true_pose(fake).theta == pytest.approx(math.pi / 2, abs=0.04)
        nav.move_by(0.6)
        assert nav.wait(timeout=20) == "succeeded"
        truth = true_pose(fake)
        assert truth.y == pytest.approx(1.6, abs=0.03)
        assert truth.x == pytest.approx(1.0, abs=0.03)
        nav.move_by(-0.3)
        assert nav.wait(timeout=20) == "succeeded"
        assert true_pose(fake).y == pytest.approx(1.3, abs=0.03)
        # A full turn and a bit: the heading is integrated, not compared wrapped.
        nav.turn_by(-2 * math.pi - math.pi / 2)
        assert nav.wait(timeout=30) == "succeeded"
        assert abs(math.remainder(true_pose(fake).theta, 2 * math.pi)) < 0.05


@pytest.mark.timeout(60)
def test_move_into_a_wall_is_refused(room, base_factory):
    costmap, world = room
    start = Pose2D(2.0, 1.0, 0.0)  # 0.5 m in front of the middle wall
    fake, driver = base_factory(start, world)
    with NavigationService(driver, costmap, initial_pose=start) as nav:
        goal_id = nav.move_by(1.0)
        assert nav.wait(timeout=10) == "aborted"
        assert nav.result_of(goal_id).reason == "collision_ahead"
    assert true_pose(fake).distance_to(start) < 0.01
    assert fake.collision.contacts == 0


@pytest.mark.timeout(60)
def test_cancel_and_preempt_stop_the_base(room, base_factory):
    costmap, world = room
    start = Pose2D(1.0, 1.0, 0.0)
    fake, driver = base_factory(start, world)
    with NavigationService(driver, costmap, initial_pose=start) as nav:
        first = nav.send_goal(Pose2D(1.0, 4.0, 0.0))
        time.sleep(1.5)
        assert nav.status == "following"
        second = nav.send_goal(Pose2D(1.5, 1.0, 0.0))
        assert nav.result_of(first).status == "canceled"
        assert nav.result_of(first).reason == "preempted"
        time.sleep(0.5)
        assert nav.cancel()
        assert nav.status == "canceled"
        assert nav.result_of(second).reason == "canceled"
        assert not nav.cancel()
        time.sleep(0.2)
        assert fake.commanded == (0, 0)


@pytest.mark.timeout(60)
def test_wheel_drop_aborts_and_holds_the_base(room, base_factory):
    costmap, world = room
    start = Pose2D(1.0, 1.0, 0.0)
    fake, driver = base_factory(start, world)
    with NavigationService(driver, costmap, initial_pose=start) as nav:
        goal_id = nav.send_goal(Pose2D(1.0, 4.0, 0.0))
        time.sleep(1.0)
        fake.set_wheel_drop(0x02)
        assert nav.wait(timeout=10) == "aborted"
        assert nav.result_of(goal_id).reason == "wheel_drop"
        assert nav.safety.wheel_dropped
        time.sleep(0.3)
        assert fake.commanded == (0, 0)
        # While the wheel is down, nothing the navigation sends reaches the base.
        assert not nav.safety.set_velocity(0.2, 0.0)
        fake.set_wheel_drop(0)
        time.sleep(1.0)
        assert not nav.safety.active


@pytest.mark.timeout(60)
def test_unreachable_goal_aborts_without_moving(room, base_factory):
    costmap, world = room
    start = Pose2D(1.0, 1.0, 0.0)
    fake, driver = base_factory(start, world)
    with NavigationService(driver, costmap, initial_pose=start) as nav:
        goal_id = nav.send_goal(Pose2D(7.0, 7.0, 0.0))  # off the map
        assert nav.wait(timeout=10) == "aborted"
        assert nav.result_of(goal_id).reason == "goal_unreachable"
    assert true_pose(fake).distance_to(start) < 0.01


def wait_until(predicate, timeout=2.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    return False


@pytest.mark.timeout(30)
@pytest.mark.parametrize(
    ("bits", "turn_sign"), [(0x02, 0), (0x04, -1), (0x01, +1)], ids=["centre", "left", "right"]
)
def test_safety_monitor_backs_off_like_the_kobuki_safety_controller(
    room, base_factory, bits, turn_sign
):
    from vgpn_bt.navigation.safety import SafetyMonitor

    _, world = room
    fake, driver = base_factory(Pose2D(2.0, 4.0, 0.0), world)
    safety = SafetyMonitor(driver, extend_s=0.3).start()
    try:
        assert safety.set_velocity(0.2, 0.0)
        assert wait_until(lambda: fake.commanded[0] > 0)
        fake.set_bumper(bits)
        # Reversing (speed < 0), turning away from the side that was hit.
        assert wait_until(lambda: fake.commanded[0] < 0)
        assert safety.active and safety.hazard
        linear, angular = safety.command()
        assert linear == pytest.approx(-0.1)
        assert math.copysign(1, angular) == turn_sign if turn_sign else angular == 0.0
        assert not safety.set_velocity(0.2, 0.0)  # navigation is locked out meanwhile
        fake.set_bumper(0)
        assert wait_until(lambda: not safety.active, timeout=2.0)
        assert wait_until(lambda: fake.commanded == (0, 0))
        assert safety.trips[0].kind == "bumper"
        assert safety.set_velocity(0.1, 0.0)
    finally:
        safety.stop()


@pytest.mark.timeout(30)
def test_safety_monitor_backs_off_from_a_cliff(room, base_factory):
    from vgpn_bt.navigation.safety import SafetyMonitor

    _, world = room
    fake, driver = base_factory(Pose2D(2.0, 4.0, 0.0), world)
    safety = SafetyMonitor(driver, extend_s=0.3).start()
    try:
        safety.set_velocity(0.2, 0.0)
        fake.set_cliff(0x02)
        assert wait_until(lambda: fake.commanded[0] < 0)
        assert safety.trips[-1].kind == "cliff"
        fake.set_cliff(0)
        assert wait_until(lambda: fake.commanded == (0, 0) and not safety.active)
    finally:
        safety.stop()


@pytest.mark.timeout(90)
def test_tree_owned_recovery_abort_recover_replan(room, base_factory):
    """With auto_recovery off the service reports the bump; the caller recovers and replans."""
    from vgpn_bt.navigation.service import NavigationConfig

    costmap, world = room
    grid = world.grid.copy()
    r, c = world.world_to_cell(2.0, 4.0)
    grid[r - 2 : r + 2, c - 2 : c + 2] = 100
    start = Pose2D(1.4, 4.0, 0.0)
    fake, driver = base_factory(start, OccupancyMap.from_grid(grid, resolution=RES))
    config = NavigationConfig(auto_recovery=False)
    with NavigationService(driver, costmap, initial_pose=start, config=config) as nav:
        first = nav.send_goal(Pose2D(2.7, 4.0, 0.0))
        assert nav.wait(timeout=30) == "aborted"
        assert nav.result_of(first).reason == "bumped"
        assert nav.result_of(first).recoveries == []
        before = true_pose(fake)
        backed = nav.recover("back_up")
        assert nav.wait(timeout=20) == "succeeded"
        assert nav.result_of(backed).kind == "back_up"
        assert true_pose(fake).distance_to(before) > 0.1  # the safety back-off + the back-up
        again = nav.replan()
        assert nav.result_of(again).goal == nav.result_of(first).goal
        assert wait_until(lambda: nav.status == "following", timeout=5.0)
        # The new plan keeps clear of what the bumper found.
        plan = nav.result_of(again).plans[0]
        assert min(np.hypot(plan.xy[:, 0] - 2.0, plan.xy[:, 1] - 4.0)) > 0.25
        assert nav.cancel()
        with pytest.raises(KeyError):
            nav.recover("dance")
