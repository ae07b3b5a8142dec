"""PAF grouping on synthetic maps with known people; the oracle backend; the backend factory."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vgpn_bt.perception.estimator import ImageError, OracleEstimator, check_image, create_estimator
from vgpn_bt.perception.keypoints import COCO18, Keypoint, Person
from vgpn_bt.perception.paf import LIMB_PAF_CHANNELS, LIMBS, find_peaks, group_people

H, W = 96, 128


def skeleton(x0: float, y0: float, s: float) -> dict[int, tuple[float, float]]:
    """Map positions of the 18 parts of an upright person (x0, y0 = neck, s = scale)."""
    offsets = {
        0: (0, -3), 1: (0, 0), 2: (-2, 0), 3: (-3, 3), 4: (-3, 6), 5: (2, 0), 6: (3, 3),
        7: (5, 4), 8: (-1, 6), 9: (-1, 10), 10: (-1, 14), 11: (1, 6), 12: (1, 10), 13: (1, 14),
        14: (-0.7, -3.7), 15: (0.7, -3.7), 16: (-1.5, -3.3), 17: (1.5, -3.3),
    }  # fmt: skip
    return {part: (x0 + s * dx, y0 + s * dy) for part, (dx, dy) in offsets.items()}


def render_maps(people: list[dict[int, tuple[float, float]]]) -> tuple[np.ndarray, np.ndarray]:
    yy, xx = np.mgrid[0:H, 0:W].astype(float)
    heat = np.zeros((19, H, W))
    pafs = np.zeros((38, H, W))
    for parts in people:
        for part, (x, y) in parts.items():
            heat[part] = np.maximum(heat[part], np.exp(-((xx - x) ** 2 + (yy - y) ** 2) / 4.0))
        for (a, b), (cx, cy) in zip(LIMBS, LIMB_PAF_CHANNELS, strict=True):
            (xa, ya), (xb, yb) = parts[a], parts[b]
            d = np.array([xb - xa, yb - ya])
            length = np.linalg.norm(d)
            u = d / length
            along = (xx - xa) * u[0] + (yy - ya) * u[1]
            across = np.abs(-(xx - xa) * u[1] + (yy - ya) * u[0])
            on = (along >= -1) & (along <= length + 1) & (across <= 1.5)
            pafs[cx][on], pafs[cy][on] = u[0], u[1]
    return heat, pafs


def test_two_people_are_separated_with_every_part():
    truth = [skeleton(30.0, 20.0, 3.0), skeleton(90.0, 25.0, 2.5)]
    heat, pafs = render_maps(truth)
    peaks, people = group_people(heat, pafs)
    assert len(people) == 2
    found = sorted(people, key=lambda p: peaks[p.parts[1]].x)
    for person, parts in zip(found, truth, strict=True):
        for part, (x, y) in parts.items():
            peak = peaks[person.parts[part]]
            assert peak.part == part
            assert abs(peak.x - x) < 0.6 and abs(peak.y - y) < 0.6, COCO18[part]


def test_missing_limbs_leave_parts_absent_and_weak_fragments_are_dropped():
    parts = skeleton(60.0, 20.0, 3.0)
    heat, pafs = render_maps([parts])
    heat[7] = 0.0  # left wrist not seen
    heat[10] = heat[13] = 0.0  # nor the ankles
    peaks, people = group_people(heat, pafs)
    assert len(people) == 1
    assert people[0].parts[7] == -1 and people[0].parts[10] == -1
    assert people[0].parts[4] >= 0
    lonely = np.zeros_like(heat)
    lonely[0, 10, 10] = 1.0  # a single nose peak: no limb, no person
    assert group_people(lonely, np.zeros_like(pafs))[1] == []


def test_two_fragments_of_one_person_are_merged():
    # Without the neck-right shoulder field the right arm starts a fragment of its own; the
    # right shoulder-right ear limb then joins it to the rest of the person.
    parts = skeleton(60.0, 20.0, 3.0)
    heat, pafs = render_maps([skeleton(20.0, 20.0, 2.0), parts])
    neck_to_right_shoulder = LIMB_PAF_CHANNELS[LIMBS.index((1, 2))]
    pafs[list(neck_to_right_shoulder)] = 0.0
    peaks, people = group_people(heat, pafs)
    merged = max(people, key=lambda p: peaks[p.parts[1]].x)
    assert all(index >= 0 for index in merged.parts)
    assert abs(peaks[merged.parts[4]].x - parts[4][0]) < 0.6  # the right wrist came along


@st.composite
def crowded_maps(draw):
    """Maps of 2-5 people, overlapping or not, with fields and parts missing and stray peaks."""
    people = [
        skeleton(draw(st.floats(5.0, 123.0)), draw(st.floats(5.0, 70.0)), draw(st.floats(1.0, 4.0)))
        for _ in range(draw(st.integers(2, 5)))
    ]
    heat, pafs = render_maps(people)
    for limb in draw(st.sets(st.integers(0, len(LIMBS) - 1), max_size=8)):
        pafs[list(LIMB_PAF_CHANNELS[limb])] = 0.0
    for part in draw(st.sets(st.integers(0, len(COCO18) - 1), max_size=4)):
        heat[part] = 0.0
    yy, xx = np.mgrid[0:H, 0:W].astype(float)
    for _ in range(draw(st.integers(0, 6))):
        part, x, y = draw(st.integers(0, 17)), draw(st.floats(0, W)), draw(st.floats(0, H))
        heat[part] = np.maximum(heat[part], np.exp(-((xx - x) ** 2 + (yy - y) ** 2) / 4.0))
    return heat, pafs


@settings(max_examples=80, derandomize=True, deadline=None)
@given(maps=crowded_maps())
def test_grouping_never_raises_and_gives_each_peak_to_one_person(maps):
    heat, pafs = maps
    peaks, people = group_people(heat, pafs)
    used = [index for person in people for index in person.parts if index >= 0]
    assert len(used) == len(set(used))
    for person in people:
        assert sum(index >= 0 for index in person.parts) >= 4
        assert all(index < 0 or peaks[index].part == part
                   for part, index in enumerate(person.parts))


def test_peaks_are_refined_to_sub_pixel():
    yy, xx = np.mgrid[0:20, 0:20].astype(float)
    heat = np.exp(-((xx - 7.3) ** 2 + (yy - 11.6) ** 2) / 8.0)[None]
    (peak,) = find_peaks(heat, threshold=0.1)
    assert peak.x == pytest.approx(7.3, abs=0.1) and peak.y == pytest.approx(11.6, abs=0.1)


def test_oracle_adds_reproducible_gaussian_noise():
    truth = [Person(keypoints={n: Keypoint(100.0, 200.0, 1.0) for n in COCO18}, score=1.0)]
    exact = OracleEstimator(source=lambda: truth)
    assert exact.estimate()[0].keypoints["nose"] == Keypoint(100.0, 200.0, 1.0)
    noisy = [OracleEstimator(source=lambda: truth, noise_px=3.0, seed=5) for _ in range(2)]
    a, b = (est.estimate()[0] for est in noisy)
    assert a.keypoints == b.keypoints  # same seed, same noise
    offsets = np.array([[k.u - 100.0, k.v - 200.0] for k in a.keypoints.values()])
    assert 1.0 < offsets.std() < 6.0
    with pytest.raises(ValueError, match="noise_px"):
        OracleEstimator(source=lambda: truth, noise_px=-1.0)
    assert create_estimator("oracle", source=lambda: truth).name == "oracle"
    with pytest.raises(ValueError, match="unknown pose backend 'yolo'"):
        create_estimator("yolo")


@pytest.mark.parametrize(
    ("image", "message"),
    [
        (np.zeros((64, 64), np.uint8), "H×W×3"),
        (np.zeros((64, 64, 3), np.float32), "uint8"),
        (np.zeros((8, 64, 3), np.uint8), "too small"),
        ("photo.png", "H×W×3"),
    ],
)
def test_bad_images_are_refused(image, message):
    with pytest.raises(ImageError, match=message):
        check_image(image)
