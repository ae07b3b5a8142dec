"""Tunable thresholds of the pointing estimate."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

# How far a joint centre lies behind the skin the depth camera sees, along the line of sight:
# an eye's centre ~1.2 cm behind the cornea, a wrist's ~2.5 cm behind its surface (half a
# 5 cm thick wrist). 2D keypoints are projections of joint centres; depth is of the surface.
JOINT_DEPTH_OFFSETS_M: Mapping[str, float] = {
    "right_eye": 0.012, "left_eye": 0.012, "right_wrist": 0.025, "left_wrist": 0.025,
}  # fmt: skip


@dataclass(frozen=True)
class PointingConfig:
    """Thresholds of :func:`vgpn_bt.pointing.estimate_pointing` (SI units).

    Args:
        depth_window_half_px: a keypoint's depth is read from a (2·n+1)² pixel window.
        min_depth_samples: valid depths (after outlier rejection) a keypoint needs.
        body_depth_tolerance_m: window depths farther than this from the body's median depth are
            outliers (an outstretched arm reaches ~0.7 m in front of the body).
        min_confidence: keypoints below this confidence are ignored.
        not_pointing_angle_rad: if the eye→wrist ray of both arms is within this angle of the
            body's downward axis, the person is not pointing (arms hang by the body).
        max_range_m: floor points farther than this (horizontally) from the eye are refused.
        tie_angle_rad: among several pointing people, pointing angles this close count as equal
            and the nearest person wins.
        use_body_axis: take the body's downward axis from neck to mid-hip when both are seen
            (and within 45° of gravity); otherwise the map's -z.
        joint_depth_offsets_m: keypoint name -> metres its lifted point is pushed back along
            the line of sight, from the measured surface to the joint centre (default
            :data:`JOINT_DEPTH_OFFSETS_M`; a simulator passes the radii of its own body model).
    """

    depth_window_half_px: int = 3
    min_depth_samples: int = 3
    body_depth_tolerance_m: float = 0.8
    min_confidence: float = 0.05
    not_pointing_angle_rad: float = math.radians(25.0)
    max_range_m: float = 8.0
    tie_angle_rad: float = math.radians(5.0)
    use_body_axis: bool = True
    joint_depth_offsets_m: Mapping[str, float] = field(
        default_factory=lambda: dict(JOINT_DEPTH_OFFSETS_M)
    )

    def __post_init__(self) -> None:
        if self.depth_window_half_px < 0 or self.min_depth_samples < 1:
            raise ValueError("depth_window_half_px must be >= 0 and min_depth_samples >= 1")
        if not 0.0 <= self.not_pointing_angle_rad < math.pi:
            raise ValueError(f"not_pointing_angle_rad {self.not_pointing_angle_rad} not in [0, pi)")
        if self.max_range_m <= 0.0 or self.body_depth_tolerance_m <= 0.0:
            raise ValueError("max_range_m and body_depth_tolerance_m must be > 0")
