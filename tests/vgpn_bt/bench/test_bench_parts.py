"""Statistics, noise, the human pointing-error model and tree variants of the bench package."""

import math

import numpy as np
import pytest

from vgpn_bt.bench.noise import noisy_depth
from vgpn_bt.bench.rig import TREES, tree_variant
from vgpn_bt.bench.stats import mean_sd
from vgpn_bt.bench.users import (
    ASSUMED_HUMAN_ERROR_M,
    USERS,
    PointingErrorModel,
    calibrate_sigma,
    human_floor_error,
)
from vgpn_bt.sim.person import SimPerson


def test_mean_sd_is_the_sample_statistics():
    summary = mean_sd([1.0, 2.0, 3.0, 4.0])
    assert summary == {"mean": 2.5, "sd": round(math.sqrt(5.0 / 3.0), 2), "n": 4}
    assert mean_sd([]) == {"mean": None, "sd": None, "n": 0}
    assert mean_sd([7.0])["sd"] == 0.0


def test_mean_sd_refuses_a_broken_measurement():
    with pytest.raises(ValueError, match="non-finite"):
        mean_sd([1.0, float("nan")])


def test_depth_noise_keeps_invalid_pixels_and_grows_with_range_squared():
    rng = np.random.default_rng(0)
    near = np.full((200, 200), 1000, np.uint16)
    far = np.full((200, 200), 4000, np.uint16)
    near[0, 0] = 0
    noisy_near = noisy_depth(near, rng)
    noisy_far = noisy_depth(far, rng)
    assert noisy_near[0, 0] == 0
    assert noisy_near.dtype == np.uint16
    sd_near = float(np.std(noisy_near[1:].astype(float) - 1000))
    sd_far = float(np.std(noisy_far.astype(float) - 4000))
    assert 1.2 < sd_near < 2.0  # 1.5 mm at 1 m (plus quantisation)
    assert 20.0 < sd_far < 28.0  # 1.5 mm * 16 at 4 m


def test_the_error_model_is_reproducible_and_exact_at_zero_sigma():
    a = PointingErrorModel(sigma_rad=0.05, seed=4)
    b = PointingErrorModel(sigma_rad=0.05, seed=4)
    assert [a.draw(USERS[0]) for _ in range(5)] == [b.draw(USERS[0]) for _ in range(5)]
    assert PointingErrorModel(sigma_rad=0.0, seed=1).draw(USERS[1]) == (0.0, 0.0)
    with pytest.raises(ValueError):
        PointingErrorModel(sigma_rad=-1.0, seed=0)


def test_an_exact_gesture_hits_its_target():
    person = SimPerson(position=(0.0, 0.0), yaw=math.pi, height=1.7)
    error = human_floor_error(person, (-2.0, 1.0), "right", (0.0, 0.0))
    assert error is not None and error < 1e-6


def test_calibration_matches_the_assumed_figures_and_grows_with_distance():
    calibration = calibrate_sigma()
    model = calibration["model_error_m"]
    for band, assumed in ASSUMED_HUMAN_ERROR_M.items():
        assert model[band] == pytest.approx(assumed, rel=0.2)
    assert model["near"] < model["middle"] < model["far"]
    assert 0.5 < calibration["sigma_deg"] < 8.0


def test_tree_variant_edits_the_xml_and_keeps_its_includes(tmp_path):
    path = tree_variant(TREES / "vgpn.xml", out_dir=tmp_path,
                        replacements={'rule="nearest"': 'rule="ray"'})
    text = path.read_text(encoding="utf-8")
    assert 'rule="ray"' in text and 'rule="nearest"' not in text
    assert (tmp_path / "subtrees.xml").is_file()
    with pytest.raises(ValueError, match="not found"):
        tree_variant(TREES / "vgpn.xml", out_dir=tmp_path / "x", replacements={"<nope/>": ""})
