"""Where the robot is in the map: wheel odometry composed with the start pose.

The paper localised with Cartographer; this runtime, like the simulator, starts the robot at a
known pose (config or scenario) and dead-reckons from the Kobuki's odometry.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from vgpn_bt.world.frames import Pose2D, T_map_base, matrix_to_pose, pose_to_matrix


class OdometryLocalization:
    """``T_map_base = T_map_odom @ T_odom_base(odometry)``.

    Args:
        base: anything with ``odometry()`` returning an object with x, y, theta (m, rad).
        initial_pose: the robot's map pose when the odometry read (0, 0, 0).
    """

    def __init__(self, base: Any, initial_pose: Pose2D) -> None:
        self.base = base
        self.T_map_odom = pose_to_matrix(initial_pose)

    def T_map_base(self) -> np.ndarray:  # noqa: N802 - frame naming convention
        return T_map_base(self.base.odometry(), T_map_odom=self.T_map_odom)

    def pose(self) -> Pose2D:
        return matrix_to_pose(self.T_map_base())


class ServiceLocalization:
    """The robot's map pose as the navigation service keeps it (one source of truth).

    Args:
        pose: returns the map pose (``NavigationService.pose``).
    """

    def __init__(self, pose: Callable[[], Pose2D]) -> None:
        self._pose = pose

    def pose(self) -> Pose2D:
        return self._pose()

    def T_map_base(self) -> np.ndarray:  # noqa: N802 - frame naming convention
        return pose_to_matrix(self._pose())
