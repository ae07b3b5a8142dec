"""Goal and progress checkers (Nav2's SimpleGoalChecker and PoseProgressChecker).

Kobuki defaults: the goal tolerance is tighter than Nav2's 0.25 m / 0.25 rad because a pointing
target 20 cm from its neighbour must be told apart; the progress checker asks for 0.25 m (half
Nav2's 0.5 m, at half the speed) or 0.5 rad of rotation in 10 s.
"""

from __future__ import annotations

from dataclasses import dataclass

from vgpn_bt.world.frames import Pose2D, wrap_angle


@dataclass
class GoalChecker:
    """Is the goal reached?

    Args:
        xy_goal_tolerance: m (Nav2 0.25).
        yaw_goal_tolerance: rad (Nav2 0.25).
        stateful: once the position is reached, keep it reached while turning (Nav2 true).
    """

    xy_goal_tolerance: float = 0.05
    yaw_goal_tolerance: float = 0.1
    stateful: bool = True
    _position_reached: bool = False

    def reset(self) -> None:
        """Forget the latched position (a new goal)."""
        self._position_reached = False

    def position_reached(self, pose: Pose2D, goal: Pose2D) -> bool:
        """Within the xy tolerance (latched when stateful)."""
        if self.stateful and self._position_reached:
            return True
        reached = pose.distance_to(goal) <= self.xy_goal_tolerance
        if reached and self.stateful:
            self._position_reached = True
        return reached

    def is_goal_reached(self, pose: Pose2D, goal: Pose2D, *, check_yaw: bool = True) -> bool:
        """Position (and, with ``check_yaw``, heading) within tolerance."""
        if not self.position_reached(pose, goal):
            return False
        return not check_yaw or abs(wrap_angle(goal.theta - pose.theta)) <= self.yaw_goal_tolerance


@dataclass
class ProgressChecker:
    """Is the robot still getting somewhere?

    Args:
        required_movement_radius: m to move from the last baseline (Nav2 0.5).
        required_movement_angle: or rad to turn from it (Nav2's PoseProgressChecker 0.5).
        movement_time_allowance: s allowed to do either (Nav2 10).
    """

    required_movement_radius: float = 0.25
    required_movement_angle: float = 0.5
    movement_time_allowance: float = 10.0
    _baseline: Pose2D | None = None
    _baseline_time: float = 0.0

    def reset(self) -> None:
        """Start over (a new goal or after a recovery)."""
        self._baseline = None

    def check(self, pose: Pose2D, now: float) -> bool:
        """False when the robot has not moved or turned enough within the allowance."""
        if self._baseline is None:
            self._baseline, self._baseline_time = pose, now
            return True
        moved = pose.distance_to(self._baseline) >= self.required_movement_radius
        turned = abs(wrap_angle(pose.theta - self._baseline.theta)) >= self.required_movement_angle
        if moved or turned:
            self._baseline, self._baseline_time = pose, now
            return True
        return now - self._baseline_time <= self.movement_time_allowance
