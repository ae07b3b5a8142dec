"""The real network on a real photo: scikit-image's astronaut, against hand-labelled keypoints."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from skimage import data

LABELS = json.loads((Path(__file__).with_name("astronaut_labels.json")).read_text())


@pytest.fixture(scope="module")
def astronaut() -> np.ndarray:
    return data.astronaut()


def net_scale(image: np.ndarray, scale: float = 1.0) -> float:
    """How much smaller the network sees the astronaut than the 512x512 photo in the default
    320x240 box: pixel errors grow with it, the network's own resolution being fixed."""
    fitted = min(320 / image.shape[1], 240 / image.shape[0]) * scale
    return max(1.0, (240 / 512) / fitted)


def assert_near_labels(person, *, scale=1.0, dx=0.0, dy=0.0, flip=None, net_scale=1.0):
    """Each labelled keypoint within its tolerance, after the image was scaled / padded / mirrored.

    Tolerances are in the photo's pixels at the reference size, times ``scale`` and ``net_scale``.
    """
    for name, (u, v) in LABELS["keypoints"].items():
        if flip is not None:  # mirrored image: sides swap, u mirrors
            name = name.replace("right", "LEFT").replace("left", "right").replace("LEFT", "left")
            u = flip - 1 - u
        tolerance = LABELS["tolerance_px"][name] * scale * net_scale
        assert name in person.keypoints, name
        k = person.keypoints[name]
        error = float(np.hypot(k.u - (u * scale + dx), k.v - (v * scale + dy)))
        assert error <= tolerance, f"{name}: {error:.1f} px from the label (tolerance {tolerance})"


def test_the_astronaut_is_found_where_labelled(pose_estimator, astronaut):
    people = pose_estimator.estimate(astronaut)
    assert len(people) == 1
    assert_near_labels(people[0])
    assert people[0].score > 0.3


@pytest.mark.parametrize(
    ("pad", "scale"), [((0, 0), 0.6), ((120, 0), 1.0), ((0, 200), 1.0), ((37, 91), 1.0)]
)
def test_other_sizes_and_aspect_ratios_give_the_same_keypoints(
    pose_estimator, astronaut, pad, scale
):
    import cv2

    image = astronaut
    if scale != 1.0:
        size = round(512 * scale)
        image = cv2.resize(image, (size, size), interpolation=cv2.INTER_AREA)
    image = np.pad(image, ((pad[0], pad[0]), (pad[1], pad[1]), (0, 0)), constant_values=128)
    (person,) = pose_estimator.estimate(image)
    loosen = net_scale(image, scale=scale)
    assert_near_labels(person, scale=scale, dx=pad[1], dy=pad[0], net_scale=loosen)


def test_two_people_side_by_side_are_told_apart(pose_estimator, astronaut):
    pair = np.concatenate([astronaut, astronaut[:, ::-1]], axis=1)
    people = pose_estimator.estimate(pair)
    assert len(people) == 2
    left, right = sorted(people, key=lambda p: p.keypoints["neck"].u)
    loosen = net_scale(pair)  # 1024x512 fits the box at 320/1024 instead of 240/512
    assert_near_labels(left, net_scale=loosen)
    mirrored = type(right)(
        keypoints={n: type(k)(k.u - 512, k.v, k.confidence) for n, k in right.keypoints.items()},
        score=right.score,
    )
    assert_near_labels(mirrored, flip=512, net_scale=loosen)


def test_an_empty_scene_has_nobody(pose_estimator):
    rng = np.random.default_rng(3)
    wall = np.clip(rng.normal(128, 10, size=(480, 640, 3)), 0, 255).astype(np.uint8)
    assert pose_estimator.estimate(wall) == []
    assert pose_estimator.timings.network_ms > 0
