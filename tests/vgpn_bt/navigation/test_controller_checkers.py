"""Regulated pure pursuit, goal/progress checkers and relative motions on plain kinematics.

The robot here is an ideal unicycle integrated in the test (x' = v cos θ, y' = v sin θ,
θ' = ω): it checks the algorithms, not the base (the closed-loop tests drive the real driver).
"""

import math

import numpy as np
import pytest

from vgpn_bt.navigation.checkers import GoalChecker, ProgressChecker
from vgpn_bt.navigation.controller import (
    CollisionAhead,
    ControllerConfig,
    RegulatedPurePursuit,
)
from vgpn_bt.navigation.costmap import Costmap
from vgpn_bt.navigation.motions import (
    MotionFailed,
    MoveBy,
    RecoveryConfig,
    TurnBy,
    Wait,
    make_recovery,
)
from vgpn_bt.navigation.planner import create_planner
from vgpn_bt.world.frames import Pose2D, wrap_angle
from vgpn_bt.world.occupancy import OccupancyMap

DT = 0.05


def integrate(pose: Pose2D, v: float, w: float, dt: float = DT) -> Pose2D:
    return Pose2D(
        pose.x + v * math.cos(pose.theta) * dt,
        pose.y + v * math.sin(pose.theta) * dt,
        wrap_angle(pose.theta + w * dt),
    )


def open_room(n=100):
    grid = np.zeros((n, n), dtype=np.int8)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 100
    grid[30:70, 50] = 100
    return Costmap.from_occupancy(OccupancyMap.from_grid(grid, resolution=0.05))


def follow(controller, checker, pose, goal, *, check_yaw=True, steps=2000):
    commands = []
    for _ in range(steps):
        if checker.is_goal_reached(pose, goal, check_yaw=check_yaw):
            return pose, commands
        command = controller.compute(
            pose,
            goal=goal,
            dt=DT,
            rotate_to_goal=checker.position_reached(pose, goal),
            check_yaw=check_yaw,
        )
        commands.append(command)
        pose = integrate(pose, command.linear, command.angular)
    raise AssertionError(f"did not arrive: {pose}")


def test_rpp_follows_a_planned_path_to_the_goal():
    costmap = open_room()
    start, goal = Pose2D(0.5, 2.5, 0.0), Pose2D(4.5, 2.5, math.pi / 2)
    plan = create_planner().plan(costmap, start, goal)
    controller = RegulatedPurePursuit(costmap=costmap)
    controller.set_path(plan.xy)
    checker = GoalChecker()
    pose, commands = follow(controller, checker, start, goal)
    assert pose.distance_to(goal) <= checker.xy_goal_tolerance
    assert abs(wrap_angle(pose.theta - goal.theta)) <= checker.yaw_goal_tolerance
    config = ControllerConfig()
    assert max(c.linear for c in commands) <= config.desired_linear_vel + 1e-9
    assert max(abs(c.angular) for c in commands) <= config.max_angular_vel + 1e-9
    # Acceleration limits hold between cycles (the final stop at the goal is immediate).
    dv = np.diff([c.linear for c in commands if c.mode != "rotate_to_goal"])
    assert dv.max() <= config.max_linear_accel * DT + 1e-9
    assert dv.min() >= -config.max_linear_decel * DT - 1e-9
    modes = {c.mode for c in commands}
    assert {"track", "rotate_to_goal"} <= modes
    # Slower near the goal than at cruise.
    track = [c.linear for c in commands if c.mode == "track"]
    assert track[-1] < 0.5 * max(track)


def test_rpp_rotates_in_place_toward_a_path_behind():
    controller = RegulatedPurePursuit()
    controller.set_path(np.array([[0.0, 0.0], [-1.0, 0.0], [-2.0, 0.0]]))
    command = controller.compute(Pose2D(0.0, 0.0, 0.0), goal=Pose2D(-2.0, 0.0), dt=DT)
    assert command.mode == "rotate_to_path"
    assert command.linear == 0.0 and command.angular != 0.0


def test_rpp_curvature_slows_tight_arcs():
    controller = RegulatedPurePursuit()
    straight = np.column_stack((np.linspace(0, 3, 61), np.zeros(61)))
    controller.set_path(straight)
    controller.reset(velocity=(0.25, 0.0))
    fast = controller.compute(Pose2D(0.0, 0.0, 0.0), goal=Pose2D(3.0, 0.0), dt=1.0)
    controller.reset(velocity=(0.25, 0.0))
    curve = controller.compute(Pose2D(0.0, -0.25, 0.0), goal=Pose2D(3.0, 0.0), dt=1.0)
    assert curve.linear < fast.linear
    assert curve.angular > 0.0  # turn left toward the path


def test_rpp_detects_collision_ahead():
    costmap = open_room()
    controller = RegulatedPurePursuit(costmap=costmap)
    # A path straight through the wall at x = 2.5 m.
    controller.set_path(np.column_stack((np.linspace(2.2, 3.0, 17), np.full(17, 2.5))))
    controller.reset(velocity=(0.25, 0.0))
    with pytest.raises(CollisionAhead):
        controller.compute(Pose2D(2.2, 2.5, 0.0), goal=Pose2D(3.0, 2.5), dt=DT)


def test_goal_checker_is_stateful():
    checker = GoalChecker(xy_goal_tolerance=0.1, yaw_goal_tolerance=0.1)
    goal = Pose2D(1.0, 0.0, 1.0)
    assert not checker.is_goal_reached(Pose2D(0.8, 0.0, 1.0), goal)
    assert not checker.is_goal_reached(Pose2D(0.95, 0.0, 0.0), goal)  # position latched
    assert checker.is_goal_reached(Pose2D(0.85, 0.0, 1.0), goal)  # still latched
    assert checker.is_goal_reached(Pose2D(0.85, 0.0, 0.0), goal, check_yaw=False)
    checker.reset()
    assert not checker.is_goal_reached(Pose2D(0.85, 0.0, 1.0), goal)


def test_progress_checker():
    checker = ProgressChecker(
        required_movement_radius=0.25, required_movement_angle=0.5, movement_time_allowance=10.0
    )
    assert checker.check(Pose2D(0, 0, 0), 0.0)
    assert checker.check(Pose2D(0.1, 0, 0), 9.0)
    assert not checker.check(Pose2D(0.2, 0, 0), 10.5)
    assert checker.check(Pose2D(0.3, 0, 0), 10.6)  # moved: new baseline
    assert checker.check(Pose2D(0.3, 0, 0.6), 20.0)  # turned enough
    assert not checker.check(Pose2D(0.3, 0, 0.6), 30.1)


def run_motion(motion, pose, *, steps=2000):
    now = 0.0
    motion.start(pose, now)
    for _ in range(steps):
        command = motion.step(pose, now)
        if command is None:
            return pose
        pose = integrate(pose, *command)
        now += DT
    raise AssertionError("motion did not finish")


def test_turn_by_integrates_more_than_half_a_turn():
    pose = run_motion(TurnBy(1.5 * math.pi), Pose2D(0.0, 0.0, 0.0))
    assert wrap_angle(pose.theta - 1.5 * math.pi) == pytest.approx(0.0, abs=0.03)
    pose = run_motion(TurnBy(-0.3), Pose2D(0.0, 0.0, 3.0))
    assert wrap_angle(pose.theta - 2.7) == pytest.approx(0.0, abs=0.03)


def test_move_by_forward_and_backward():
    start = Pose2D(1.0, 1.0, math.pi / 4)
    pose = run_motion(MoveBy(0.5), start)
    assert pose.distance_to(start) == pytest.approx(0.5, abs=0.015)
    back = run_motion(MoveBy(-0.3), pose)
    assert back.distance_to(start) == pytest.approx(0.2, abs=0.02)


def test_move_by_refuses_to_drive_into_a_wall():
    costmap = open_room()
    with pytest.raises(MotionFailed) as caught:
        MoveBy(1.0, costmap=costmap).start(Pose2D(2.0, 2.5, 0.0), 0.0)
    assert caught.value.reason == "collision_ahead"
    # Backing away from the wall is fine even when close to it.
    run_motion(MoveBy(-0.2, costmap=costmap), Pose2D(2.3, 2.5, 0.0))


def test_motion_timeout():
    motion = TurnBy(1.0)
    motion.start(Pose2D(0, 0, 0), 0.0)
    with pytest.raises(MotionFailed) as caught:
        motion.step(Pose2D(0, 0, 0), 100.0)  # the base never turned
    assert caught.value.reason == "timeout"


def test_recoveries_by_name():
    config = RecoveryConfig()
    back = make_recovery("back_up", config=config, costmap=None)
    assert isinstance(back, MoveBy) and back.distance == -config.back_up_distance
    assert back.speed == config.back_up_speed
    assert isinstance(make_recovery("spin", config=config, costmap=None), TurnBy)
    wait = make_recovery("wait", config=config, costmap=None)
    assert isinstance(wait, Wait)
    wait.start(Pose2D(0, 0, 0), 0.0)
    assert wait.step(Pose2D(0, 0, 0), 1.0) == (0.0, 0.0)
    assert wait.step(Pose2D(0, 0, 0), config.wait_duration) is None
    with pytest.raises(KeyError):
        make_recovery("dance", config=config, costmap=None)
