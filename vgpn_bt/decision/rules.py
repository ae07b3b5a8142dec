"""Target selection rules: which candidate the pointing singles out.

* ``nearest`` (the paper's rule): the candidate whose centre is nearest the floor point P.
* ``ray``: the candidate whose 3D box the pointing ray passes closest to, measured as the angle
  between the ray and the direction from the ray's origin to the box (0 when the ray goes
  through it). Because it measures an angle, not a floor distance, a tall object whose top the
  ray crosses before reaching the floor, or a far object where a small angular error moves P by
  a lot, is not penalised.

Each rule scores every candidate (lower is better) in its own unit; ``margin`` is how much
better the best must be than the runner-up for the pointing to count as separating them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from vgpn_bt.world.semantic_map import WorldObject


@dataclass(frozen=True)
class RuleScores:
    """Scores of each candidate under one rule (lower is better).

    Args:
        rule: the rule's name.
        unit: "m" or "rad".
        scores: (object id, score) best first.
    """

    rule: str
    unit: str
    scores: tuple[tuple[str, float], ...]

    @property
    def best(self) -> str:
        """The best candidate's id."""
        return self.scores[0][0]

    def gap(self) -> float:
        """How much better the best is than the runner-up (inf with one candidate)."""
        if len(self.scores) < 2:
            return math.inf
        return self.scores[1][1] - self.scores[0][1]


def nearest_to_floor_point(
    candidates: Sequence[WorldObject], floor_point: np.ndarray
) -> list[float]:
    """Distance (m) from the floor point P to each candidate's centre."""
    p = np.asarray(floor_point, dtype=float)[:2]
    return [float(np.hypot(*(o.xy - p))) for o in candidates]


def _box_surface(obj: WorldObject, per_side: int = 7) -> np.ndarray:
    """Points on the box surface in the map frame, (6 * per_side**2, 3)."""
    hx, hy, dz = obj.size[0] / 2.0, obj.size[1] / 2.0, obj.size[2]
    t = np.linspace(-1.0, 1.0, per_side)
    a, b = np.meshgrid(t, t)
    a, b = a.ravel(), b.ravel()
    ones = np.ones_like(a)
    faces = [
        np.stack((hx * ones, hy * a, dz * (b + 1) / 2), -1),
        np.stack((-hx * ones, hy * a, dz * (b + 1) / 2), -1),
        np.stack((hx * a, hy * ones, dz * (b + 1) / 2), -1),
        np.stack((hx * a, -hy * ones, dz * (b + 1) / 2), -1),
        np.stack((hx * a, hy * b, dz * ones), -1),
        np.stack((hx * a, hy * b, 0.0 * ones), -1),
    ]
    local = np.concatenate(faces)
    c, s = math.cos(obj.yaw), math.sin(obj.yaw)
    x = c * local[:, 0] - s * local[:, 1] + obj.position[0]
    y = s * local[:, 0] + c * local[:, 1] + obj.position[1]
    return np.stack((x, y, local[:, 2]), -1)


def ray_entry(obj: WorldObject, origin: np.ndarray, direction: np.ndarray) -> float | None:
    """Where (ray parameter t >= 0) the ray enters the object's box, or None when it misses.

    A slab test in the box's frame; t is in units of ``direction``'s length.
    """
    o = obj.to_local(np.asarray(origin, dtype=float))
    c, s = math.cos(obj.yaw), math.sin(obj.yaw)
    d = np.asarray(direction, dtype=float)
    d = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]])
    low = np.array([-obj.size[0] / 2.0, -obj.size[1] / 2.0, 0.0])
    high = np.array([obj.size[0] / 2.0, obj.size[1] / 2.0, obj.size[2]])
    t_near, t_far = 0.0, math.inf
    for axis in range(3):
        if abs(d[axis]) < 1e-12:
            if not low[axis] <= o[axis] <= high[axis]:
                return None
            continue
        t1, t2 = (low[axis] - o[axis]) / d[axis], (high[axis] - o[axis]) / d[axis]
        t_near, t_far = max(t_near, min(t1, t2)), min(t_far, max(t1, t2))
        if t_near > t_far:
            return None
    return t_near


def ray_hits_box(obj: WorldObject, origin: np.ndarray, direction: np.ndarray) -> bool:
    """True when the ray (t >= 0) passes through the object's box."""
    return ray_entry(obj, origin, direction) is not None


def angle_to_box(obj: WorldObject, origin: np.ndarray, direction: np.ndarray) -> float:
    """Smallest angle (rad) between the ray and a direction from its origin to the box.

    0 when the ray passes through the box.
    """
    origin = np.asarray(origin, dtype=float)
    direction = np.asarray(direction, dtype=float)
    direction = direction / np.linalg.norm(direction)
    if ray_hits_box(obj, origin, direction):
        return 0.0
    offsets = _box_surface(obj) - origin
    norms = np.linalg.norm(offsets, axis=1)
    cosines = np.clip(offsets @ direction / np.maximum(norms, 1e-9), -1.0, 1.0)
    return float(np.arccos(cosines.max()))


def angle_to_centre(obj: WorldObject, origin: np.ndarray, direction: np.ndarray) -> float:
    """Angle (rad) between the ray and the direction to the box's centre (half height)."""
    centre = np.array([obj.position[0], obj.position[1], obj.size[2] / 2.0])
    offset = centre - np.asarray(origin, dtype=float)
    direction = np.asarray(direction, dtype=float)
    cosine = offset @ direction / (np.linalg.norm(offset) * np.linalg.norm(direction))
    return float(np.arccos(np.clip(cosine, -1.0, 1.0)))


CENTRE_WEIGHT = 0.1
OCCLUDED_PENALTY = math.pi


def ray_to_box(
    candidates: Sequence[WorldObject], origin: np.ndarray, direction: np.ndarray
) -> list[float]:
    """Angle (rad) from the ray to each box, plus a tenth of the angle to the box's centre.

    The centre term breaks ties between near misses and ranks boxes the ray passes through
    (angle 0) by how centrally it does. A pointing ray stops at the first box it enters: a
    candidate it enters only behind another candidate is occluded and scored behind all others.
    """
    entries = [ray_entry(obj, origin, direction) for obj in candidates]
    hits = [t for t in entries if t is not None]
    first = min(hits) if hits else None
    scores = []
    for obj, entry in zip(candidates, entries, strict=True):
        score = angle_to_box(obj, origin, direction) + CENTRE_WEIGHT * angle_to_centre(
            obj, origin, direction
        )
        if entry is not None and entry > first:
            score += OCCLUDED_PENALTY
        scores.append(score)
    return scores


@dataclass(frozen=True)
class Rule:
    """A registered selection rule.

    Args:
        name: "nearest" or "ray".
        unit: the unit of its scores.
        needs: which pointing input it reads: "floor_point" or "ray".
        score: candidates + the input(s) -> scores (lower is better).
    """

    name: str
    unit: str
    needs: str
    score: Callable[..., list[float]]


RULES: dict[str, Rule] = {
    "nearest": Rule(name="nearest", unit="m", needs="floor_point", score=nearest_to_floor_point),
    "ray": Rule(name="ray", unit="rad", needs="ray", score=ray_to_box),
}


def score_candidates(
    rule: str,
    candidates: Sequence[WorldObject],
    *,
    floor_point: np.ndarray | None = None,
    ray_origin: np.ndarray | None = None,
    ray_direction: np.ndarray | None = None,
) -> RuleScores:
    """Score the candidates under a rule, best first.

    Raises:
        KeyError: unknown rule name.
        ValueError: the rule's input is missing.
    """
    try:
        chosen = RULES[rule]
    except KeyError:
        raise KeyError(f"unknown decision rule {rule!r}; known: {sorted(RULES)}") from None
    if chosen.needs == "floor_point":
        if floor_point is None:
            raise ValueError("the 'nearest' rule needs floor_point")
        scores = chosen.score(candidates, np.asarray(floor_point, dtype=float))
    else:
        if ray_origin is None or ray_direction is None:
            raise ValueError("the 'ray' rule needs ray_origin and ray_direction")
        scores = chosen.score(
            candidates, np.asarray(ray_origin, float), np.asarray(ray_direction, float)
        )
    ranked = sorted(zip((o.id for o in candidates), scores, strict=True), key=lambda p: p[1])
    return RuleScores(rule=chosen.name, unit=chosen.unit, scores=tuple(ranked))
