"""Closed loop on the real Kobuki driver and the fake firmware's pty: bump marks that age out
(on an injected clock) or are forgotten by a goal started elsewhere, and a cliff that ends the
goal for good."""

import time

import numpy as np
import pytest

from vgpn_bt.navigation.bump_marks import BumpMarks
from vgpn_bt.navigation.costmap import LETHAL
from vgpn_bt.navigation.service import NavigationConfig, NavigationService
from vgpn_bt.world.frames import Pose2D

from .conftest import CENTRE
from .test_bump_marks import ManualClock
from .test_navigation_closed_loop import true_pose, wait_until

START = Pose2D(1.0, 4.0, 0.0)
GOAL = Pose2D(2.6, 4.0, 0.0)


def press_bumper_while_following(nav, fake) -> int:
    """Send GOAL, press the centre bumper once the base drives, release it; the goal id."""
    goal_id = nav.send_goal(GOAL)
    assert wait_until(lambda: nav.status == "following" and fake.commanded[0] > 0, timeout=10)
    fake.set_bumper(CENTRE)
    assert wait_until(lambda: nav.result_of(goal_id).status == "aborted", timeout=5)
    fake.set_bumper(0)
    assert wait_until(lambda: not nav.safety.active, timeout=5)
    assert nav.result_of(goal_id).reason == "bumped"
    return goal_id


def marked(nav) -> bool:
    """Every bump mark is lethal in the navigation's costmap."""
    points = nav.bump_marks.points()
    return bool(points) and all(nav.costmap.cost_at(x, y) == LETHAL for x, y in points)


@pytest.mark.timeout(60)
def test_bump_marks_age_out_and_a_goal_from_elsewhere_forgets_them(room, base_factory):
    static, world = room
    fake, driver = base_factory(START, world)
    clock = ManualClock()
    marks = BumpMarks(lifetime_s=60.0, keep_distance=0.3, clock=clock)
    config = NavigationConfig(auto_recovery=False)
    with NavigationService(
        driver, static, initial_pose=START, config=config, bump_marks=marks
    ) as nav:
        press_bumper_while_following(nav, fake)
        assert marked(nav)
        points = np.array(nav.bump_marks.points())

        # 30 s later, from where it bumped: the replan still goes around the marks.
        clock.advance(30.0)
        again = nav.replan()
        assert wait_until(lambda: nav.result_of(again).plans, timeout=5)
        assert marked(nav)
        plan = nav.result_of(again).plans[0].xy
        gap = np.min(np.hypot(plan[:, None, 0] - points[:, 0], plan[:, None, 1] - points[:, 1]))
        assert gap > static.config.robot_radius
        assert nav.cancel()

        # 60 s after the bump: forgotten, the costmap is the static one again.
        clock.advance(30.0)
        third = nav.send_goal(GOAL)
        assert nav.bump_marks.points() == ()
        assert nav.costmap is static
        assert wait_until(lambda: nav.result_of(third).plans, timeout=5)
        assert nav.cancel()

        # A fresh bump, then a goal started 0.4 m away from it: forgotten at once.
        press_bumper_while_following(nav, fake)
        assert marked(nav)
        backed = nav.move_by(-0.4)
        assert nav.wait(timeout=20, goal_id=backed) == "succeeded"
        assert marked(nav)  # a relative motion keeps them
        fourth = nav.send_goal(GOAL)
        assert nav.bump_marks.points() == ()
        assert nav.costmap is static
        assert nav.cancel()
        assert nav.result_of(fourth).reason == "canceled"


@pytest.mark.timeout(60)
def test_a_cliff_ends_the_goal_stops_the_base_and_never_replans(room, base_factory):
    static, world = room
    fake, driver = base_factory(START, world)
    fake.log_commands = True
    with NavigationService(driver, static, initial_pose=START) as nav:
        goal_id = nav.send_goal(GOAL)
        assert wait_until(lambda: nav.status == "following" and fake.commanded[0] > 0, timeout=10)
        fake.set_cliff(CENTRE)
        assert nav.wait(timeout=5, goal_id=goal_id) == "aborted"
        result = nav.result_of(goal_id)
        assert result.reason == "cliff"
        assert [trip.kind for trip in result.trips] == ["cliff"]
        # The safety monitor backs off the edge; once off it, the base stays stopped.
        assert wait_until(lambda: fake.commanded[0] < 0, timeout=2)
        fake.set_cliff(0)
        assert wait_until(lambda: not nav.safety.active and fake.commanded == (0, 0), timeout=5)
        cliff_time = nav.safety.trips[-1].stamp
        settled = true_pose(fake)
        time.sleep(1.5)
        assert fake.commanded == (0, 0)
        assert true_pose(fake).distance_to(settled) < 0.005
        # Nothing drove toward the goal after the cliff: no forward command, no second plan,
        # no recovery, no new goal.
        after = [cmd for arrival, cmd in fake.command_log if arrival >= cliff_time]
        assert after and all(cmd.speed <= 0 for cmd in after)
        assert len(result.plans) == 1
        assert result.recoveries == []
        assert nav.goal_id == goal_id and nav.status == "aborted"
        with pytest.raises(RuntimeError, match="cliff"):
            nav.replan()
        assert nav.bump_marks.points() == ()  # a cliff is not an obstacle to plan around


@pytest.mark.timeout(60)
def test_a_cliff_met_by_a_relative_motion_also_stops_replanning(room, base_factory):
    static, world = room
    fake, driver = base_factory(START, world)
    with NavigationService(driver, static, initial_pose=START) as nav:
        goal_id = nav.send_goal(GOAL)
        assert wait_until(lambda: nav.status == "following" and fake.commanded[0] > 0, timeout=10)
        assert nav.cancel()
        assert nav.result_of(goal_id).reason == "canceled"

        move = nav.move_by(0.5)
        assert wait_until(lambda: fake.commanded[0] > 0, timeout=5)
        fake.set_cliff(CENTRE)
        assert nav.wait(timeout=5, goal_id=move) == "aborted"
        assert nav.result_of(move).reason == "cliff"
        fake.set_cliff(0)
        assert wait_until(lambda: not nav.safety.active, timeout=5)

        # The goal before it would lead the robot on from the edge: not sent again.
        with pytest.raises(RuntimeError, match=f"move_by {move} ended at a cliff"):
            nav.replan()
        assert nav.goal_id == move and nav.status == "aborted"
