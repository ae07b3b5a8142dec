"""The two selection rules: nearest-to-floor-point and ray-to-3D-box."""

import math

import numpy as np
import pytest

from vgpn_bt.decision.rules import (
    angle_to_box,
    ray_hits_box,
    score_candidates,
)
from vgpn_bt.world.semantic_map import WorldObject

EYE = np.array([0.0, 0.0, 1.5])


def unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def test_ray_hits_and_misses_box_with_yaw():
    box = WorldObject(
        id="b", category="box", position=(2.0, 0.0), size=(1.0, 0.2, 1.0), yaw=math.pi / 2
    )
    # Rotated: 0.2 m along x, 1.0 m along y.
    assert ray_hits_box(box, EYE, unit([2.0, 0.45, -1.0]))
    assert not ray_hits_box(box, EYE, unit([2.0, 0.7, -1.0]))
    assert not ray_hits_box(box, EYE, unit([-2.0, 0.0, -1.0]))  # behind the origin


def test_angle_to_box_zero_on_hit_and_grows_with_miss():
    box = WorldObject(id="b", category="box", position=(2.0, 0.0), size=(0.4, 0.4, 0.8))
    assert angle_to_box(box, EYE, unit([2.0, 0.0, -1.0])) == 0.0
    small = angle_to_box(box, EYE, unit([2.0, 0.5, -1.0]))
    large = angle_to_box(box, EYE, unit([2.0, 1.5, -1.0]))
    assert 0.0 < small < large


def test_ray_rule_does_not_penalise_a_tall_object():
    # The ray passes through the top of a tall cupboard at 3 m and reaches the floor at 4.5 m,
    # right next to a low box. Nearest-to-P picks the low box; the ray rule the cupboard.
    cupboard = WorldObject(
        id="cupboard", category="furniture", position=(3.0, 0.0), size=(0.6, 0.6, 2.0)
    )
    low = WorldObject(id="low", category="furniture", position=(4.6, 0.0), size=(0.3, 0.3, 0.3))
    p = np.array([4.5, 0.0, 0.0])
    direction = unit(p - EYE)
    assert ray_hits_box(cupboard, EYE, direction)
    nearest = score_candidates("nearest", [cupboard, low], floor_point=p[:2])
    ray = score_candidates("ray", [cupboard, low], ray_origin=EYE, ray_direction=direction)
    assert nearest.best == "low"
    assert ray.best == "cupboard"
    assert ray.unit == "rad" and nearest.unit == "m"


def test_ray_rule_is_fair_to_far_targets():
    # The same angular error moves P by much more at 5 m than at 2 m; the angle stays the same.
    near = WorldObject(id="near", category="c", position=(2.0, 0.0), size=(0.3, 0.3, 0.5))
    far = WorldObject(id="far", category="c", position=(5.0, 1.0), size=(0.3, 0.3, 0.5))
    error = math.radians(4)
    to_far = unit(np.array([5.0, 1.0, 0.25]) - EYE)
    c, s = math.cos(error), math.sin(error)
    off = np.array([c * to_far[0] - s * to_far[1], s * to_far[0] + c * to_far[1], to_far[2]])
    ray = score_candidates("ray", [near, far], ray_origin=EYE, ray_direction=off)
    assert ray.best == "far"


def test_scores_sorted_and_gap():
    a = WorldObject(id="a", category="c", position=(1.0, 0.0))
    b = WorldObject(id="b", category="c", position=(2.0, 0.0))
    scores = score_candidates("nearest", [b, a], floor_point=(1.1, 0.0))
    assert [name for name, _ in scores.scores] == ["a", "b"]
    assert scores.gap() == pytest.approx(0.8)
    single = score_candidates("nearest", [a], floor_point=(0, 0))
    assert single.gap() == math.inf


def test_missing_input_and_unknown_rule():
    a = WorldObject(id="a", category="c")
    with pytest.raises(ValueError):
        score_candidates("nearest", [a])
    with pytest.raises(ValueError):
        score_candidates("ray", [a], ray_origin=EYE)
    with pytest.raises(KeyError):
        score_candidates("best", [a], floor_point=(0, 0))
