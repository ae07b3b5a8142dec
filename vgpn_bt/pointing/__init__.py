"""Pointing: keypoints + registered depth -> 3D eye→wrist ray -> floor point (DESIGN.md §1.3)."""

from vgpn_bt.pointing.config import PointingConfig
from vgpn_bt.pointing.errors import NoDepth, NoPerson, NotPointing, PointingFailure, RayMissesFloor
from vgpn_bt.pointing.estimate import PointingResult, estimate_pointing

__all__ = [
    "NoDepth",
    "NoPerson",
    "NotPointing",
    "PointingConfig",
    "PointingFailure",
    "PointingResult",
    "RayMissesFloor",
    "estimate_pointing",
]
