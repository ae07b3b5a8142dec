"""The config's speed limits applied to everything navigation drives with.

``navigation.max_linear`` / ``max_angular`` cap the path follower and the relative motions
(turns, straight moves and the recoveries built on them). A limit only lowers a default:
the navigation's tuned speeds stay as they are when the configured limit is higher.
"""

from __future__ import annotations

import dataclasses

from vgpn_bt.navigation.controller import ControllerConfig
from vgpn_bt.navigation.motions import MotionConfig


def limited_controller(*, max_linear: float, max_angular: float,
                       base: ControllerConfig | None = None) -> ControllerConfig:
    """The path follower's parameters with no speed above the limits.

    Args:
        max_linear: m/s (positive).
        max_angular: rad/s (positive).
        base: the parameters to cap (default: ``ControllerConfig()``).

    Returns:
        A copy of ``base`` with its cruise, slow-down floors and turn rates capped.
    """
    config = base or ControllerConfig()
    return dataclasses.replace(
        config,
        desired_linear_vel=min(config.desired_linear_vel, max_linear),
        min_approach_linear_velocity=min(config.min_approach_linear_velocity, max_linear),
        regulated_linear_scaling_min_speed=min(config.regulated_linear_scaling_min_speed,
                                               max_linear),
        max_angular_vel=min(config.max_angular_vel, max_angular),
        rotate_to_heading_angular_vel=min(config.rotate_to_heading_angular_vel, max_angular),
        min_rotation_vel=min(config.min_rotation_vel, max_angular),
    )


def limited_motion(*, max_linear: float, max_angular: float,
                   base: MotionConfig | None = None) -> MotionConfig:
    """The relative motions' limits capped the same way (see :func:`limited_controller`)."""
    config = base or MotionConfig()
    return dataclasses.replace(
        config,
        max_linear_vel=min(config.max_linear_vel, max_linear),
        min_linear_vel=min(config.min_linear_vel, max_linear),
        max_angular_vel=min(config.max_angular_vel, max_angular),
        min_angular_vel=min(config.min_angular_vel, max_angular),
    )
