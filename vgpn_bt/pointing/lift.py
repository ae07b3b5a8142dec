"""Lift 2D keypoints to 3D camera-optical points with a registered depth image.

Each keypoint's depth is the median of the valid depths (0 = invalid) in a small window around
it, after dropping depths that disagree with the body: a keypoint is on the person, so a window
sample far from the body's depth (the wall behind a thin wrist, the floor, a hole edge) is an
outlier. The body's depth is the median over the torso and head keypoints' windows.

The depth is of the skin; a 2D keypoint is the projection of a joint centre behind it. Each lifted
point is pushed back along its line of sight by the joint's offset
(``PointingConfig.joint_depth_offsets_m``: eyes ~1 cm, wrists ~2.5 cm).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from drivers.xtion.frame import RgbdFrame
from vgpn_bt.perception.keypoints import Person
from vgpn_bt.pointing.config import PointingConfig

BODY_KEYPOINTS = (
    "neck", "right_shoulder", "left_shoulder", "right_hip", "left_hip",
    "nose", "right_eye", "left_eye",
)  # fmt: skip


def window_depths_m(depth_mm: np.ndarray, u: float, v: float, half_window: int) -> np.ndarray:
    """The valid depths (m) in the (2·half_window+1)² window around pixel (u, v), flattened."""
    height, width = depth_mm.shape
    if not (np.isfinite(u) and np.isfinite(v)):
        return np.empty(0)
    col, row = int(round(u)), int(round(v))
    if not (0 <= col < width and 0 <= row < height):
        return np.empty(0)
    window = depth_mm[
        max(row - half_window, 0) : row + half_window + 1,
        max(col - half_window, 0) : col + half_window + 1,
    ]
    values = window[window > 0]
    return values.astype(float) / 1000.0


def body_depth_m(
    person: Person,
    frame: RgbdFrame,
    *,
    config: PointingConfig,
    names: Iterable[str] = BODY_KEYPOINTS,
) -> float | None:
    """The median depth (m) of the person's torso and head keypoints, or None if none has depth."""
    samples = [
        window_depths_m(frame.depth_mm, k.u, k.v, config.depth_window_half_px)
        for name in names
        if (k := person.keypoints.get(name)) is not None and k.confidence >= config.min_confidence
    ]
    samples = [s for s in samples if s.size]
    if not samples:
        return None
    return float(np.median(np.concatenate(samples)))


def keypoint_depth_m(
    frame: RgbdFrame, u: float, v: float, *, body_m: float, config: PointingConfig
) -> float | None:
    """Median of the window's valid depths within ``config.body_depth_tolerance_m`` of the body.

    Returns None when too few samples survive (a hole, or only background behind the keypoint).
    """
    values = window_depths_m(frame.depth_mm, u, v, config.depth_window_half_px)
    values = values[np.abs(values - body_m) <= config.body_depth_tolerance_m]
    if values.size < config.min_depth_samples:
        return None
    return float(np.median(values))


def lift_keypoints(
    person: Person, frame: RgbdFrame, names: Iterable[str], *, config: PointingConfig
) -> tuple[dict[str, np.ndarray], float | None]:
    """3D camera-optical points of the named keypoints that have depth.

    Args:
        person: the 2D keypoints (pixels of ``frame``).
        frame: the RGB-D frame, depth registered to the colour image.
        names: COCO-18 names to lift.
        config: window size, tolerance, thresholds.

    Returns:
        (name -> (3,) point in metres for each keypoint that has depth, body depth in m or None).
    """
    body = body_depth_m(person, frame, config=config)
    points: dict[str, np.ndarray] = {}
    if body is None:
        return points, None
    for name in names:
        keypoint = person.keypoints.get(name)
        if keypoint is None or keypoint.confidence < config.min_confidence:
            continue
        z = keypoint_depth_m(frame, keypoint.u, keypoint.v, body_m=body, config=config)
        if z is not None:
            surface = frame.intrinsics.deproject(keypoint.u, keypoint.v, z)
            offset = config.joint_depth_offsets_m.get(name, 0.0)
            points[name] = surface * (1.0 + offset / float(np.linalg.norm(surface)))
    return points, body
