"""The navigation service's own check of every relative motion, whoever asks for it: caps,
finite numbers, a pose on the map; backing up slowly (the bumper and cliff sensors face
forward)."""

import math

import pytest

from drivers.kobuki.kinematics import arc_to_velocity
from vgpn_bt.motion_limits import MotionLimits, MotionRefused
from vgpn_bt.navigation.motions import MotionConfig, MoveBy
from vgpn_bt.navigation.service import NavigationService
from vgpn_bt.testing import FakeBase
from vgpn_bt.world.frames import Pose2D

ON_THE_MAP = Pose2D(1.5, 4.0, 0.0)


def service(room, *, pose=ON_THE_MAP, limits=None):
    """A service that is not started: a motion is accepted (a job) or refused, nothing moves."""
    costmap, _ = room
    base = FakeBase()
    return NavigationService(base, costmap, initial_pose=pose, limits=limits), base


@pytest.mark.parametrize(("ask", "key", "prompt"), [
    (lambda nav: nav.move_by(1000.0), "navigation.max_move_m", "too_far"),
    (lambda nav: nav.move_by(-3.0), "navigation.max_backup_m", "too_far"),
    (lambda nav: nav.turn_by(math.radians(720)), "navigation.max_turn_deg", "too_far"),
    (lambda nav: nav.move_by(math.inf), "finite", "unreachable"),
    (lambda nav: nav.move_by(math.nan), "finite", "unreachable"),
    (lambda nav: nav.turn_by(-math.inf), "finite", "unreachable"),
])
def test_a_motion_beyond_its_cap_or_not_finite_is_refused(room, ask, key, prompt):
    nav, base = service(room)
    nav.set_pose(ON_THE_MAP)
    with pytest.raises(MotionRefused, match=key) as raised:
        ask(nav)
    assert raised.value.prompt == prompt
    assert nav.status == "idle" and nav.goal_id is None
    assert base.velocities == []


def test_the_refusal_carries_what_the_robot_says(room):
    nav, _ = service(room)
    nav.set_pose(ON_THE_MAP)
    with pytest.raises(MotionRefused) as raised:
        nav.move_by(-2.5)
    assert raised.value.fields == {"motion": "back up", "limit": "2 meters"}


def test_motions_within_the_caps_are_accepted(room):
    nav, _ = service(room)
    nav.set_pose(ON_THE_MAP)
    assert nav.move_by(10.0) and nav.move_by(-2.0) and nav.turn_by(-2 * math.pi)
    assert nav.status == "following"


def test_the_caps_are_the_ones_the_service_is_given(room):
    nav, _ = service(room, limits=MotionLimits(max_move_m=1.0, max_turn_deg=90.0))
    nav.set_pose(ON_THE_MAP)
    with pytest.raises(MotionRefused, match="limit of 1 meter "):
        nav.move_by(1.5)
    with pytest.raises(MotionRefused, match="navigation.max_turn_deg"):
        nav.turn_by(math.radians(100))


@pytest.mark.parametrize("pose", [Pose2D(-3.0, 1.0, 0.0), Pose2D(1.0, 40.0, 0.0)])
def test_relative_motions_are_refused_off_the_map(room, pose):
    nav, base = service(room, pose=pose)
    nav.set_pose(pose)
    for ask in (lambda: nav.move_by(0.5), lambda: nav.turn_by(1.0)):
        with pytest.raises(MotionRefused, match="off the map") as raised:
            ask()
        assert raised.value.prompt == "off_map"
    assert nav.status == "idle" and base.velocities == []


def test_backing_up_is_capped_at_the_reduced_speed():
    config = MotionConfig()
    assert config.max_backward_vel < config.max_linear_vel
    start = Pose2D(0.0, 0.0, 0.0)
    for distance, cruise in ((1.0, config.max_linear_vel), (-1.0, config.max_backward_vel)):
        motion = MoveBy(distance, config=config)
        motion.start(start, 0.0)
        linear, _ = motion.step(start, 0.0)
        assert linear == pytest.approx(math.copysign(cruise, distance))
    # a slower speed asked for (the back-up recovery's) stays slower
    recovery = MoveBy(-0.15, speed=0.05, config=config)
    recovery.start(start, 0.0)
    assert recovery.step(start, 0.0)[0] == pytest.approx(-0.05)


@pytest.mark.timeout(60)
def test_the_base_backs_up_at_the_reduced_speed(room, base_factory):
    costmap, world = room
    fake, driver = base_factory(ON_THE_MAP, world)
    fake.log_commands = True
    with NavigationService(driver, costmap, initial_pose=ON_THE_MAP) as nav:
        nav.move_by(-0.4)
        assert nav.wait(timeout=30) == "succeeded"
    # the forward speed of each command as the base received it
    speeds = [arc_to_velocity(cmd.speed, cmd.radius)[0] for _, cmd in fake.command_log]
    assert min(speeds) < -0.05
    assert min(speeds) >= -MotionConfig().max_backward_vel - 0.001
