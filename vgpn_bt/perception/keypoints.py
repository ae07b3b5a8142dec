"""COCO-18 body keypoints: the names, and a detected person (DESIGN.md §3)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

COCO18: tuple[str, ...] = (
    "nose", "neck",
    "right_shoulder", "right_elbow", "right_wrist",
    "left_shoulder", "left_elbow", "left_wrist",
    "right_hip", "right_knee", "right_ankle",
    "left_hip", "left_knee", "left_ankle",
    "right_eye", "left_eye", "right_ear", "left_ear",
)  # fmt: skip


@dataclass(frozen=True)
class Keypoint:
    """One body keypoint in image pixels with its confidence in [0, 1]."""

    u: float
    v: float
    confidence: float


@dataclass(frozen=True)
class Person:
    """A person found in an image.

    Args:
        keypoints: COCO-18 name -> Keypoint, absent names not detected.
        score: the detection's overall score.
    """

    keypoints: Mapping[str, Keypoint] = field(default_factory=dict)
    score: float = 0.0

    def __post_init__(self) -> None:
        unknown = set(self.keypoints) - set(COCO18)
        if unknown:
            raise ValueError(f"unknown keypoint names {sorted(unknown)}; expected COCO-18 names")

    def to_json(self) -> dict[str, Any]:
        """``{"score", "keypoints": {NAME: [u, v, conf] or null}}`` as ``vgpn pose`` prints it."""
        return {
            "score": self.score,
            "keypoints": {
                name: None if (k := self.keypoints.get(name)) is None else [k.u, k.v, k.confidence]
                for name in COCO18
            },
        }
