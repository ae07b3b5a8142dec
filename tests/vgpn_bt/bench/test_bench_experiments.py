"""Small versions of each experiment: structure and invariants of the results (never timing)."""

import json
import subprocess
import sys

import pytest

from vgpn_bt.bench import fig6, micro, table1, table2
from vgpn_bt.bench.rig import SharedModels
from vgpn_bt.bench.users import USERS


@pytest.fixture(scope="module")
def models():
    return SharedModels()


@pytest.mark.timeout(240)
def test_table1_vgpn_needs_no_pointing_for_the_unique_door(models):
    result = table1.run(users=USERS[:1], tries=2, models=models)
    for name in ("pointing_only", "vgpn"):
        for column in ("T1", "T2", "T3", "T"):
            assert set(result[name][column]) == {"mean", "sd", "n"}
        assert len(result[name]["records"]) == 2
    vgpn = [r for r in result["vgpn"]["records"] if r["outcome"] == "goal"]
    assert vgpn, result["vgpn"]["records"]
    for record in vgpn:
        assert record["pointing_used"] is False
        assert record["pointing_attempts"] == 0
        assert record["T2"] == 0.0
        assert record["target_object"] == "door_1"
        assert record["T"] == pytest.approx(record["T1"] + record["T3"], abs=1e-2)
    pointing = [r for r in result["pointing_only"]["records"] if r["outcome"] == "goal"]
    assert pointing, result["pointing_only"]["records"]
    for record in pointing:
        assert record["pointing_used"] is True
        assert record["pointing_attempts"] >= 1
        assert record["network_ms"] > 0.0  # the pose network really ran on the frame
        assert record["target_object"] is None  # pointing-only goes to the floor point
    assert result["reduction"] is not None and result["reduction"] < 1.0
    assert json.loads(json.dumps(result))["paper"]["reduction"] == 0.798


@pytest.mark.timeout(240)
def test_fig6_picks_the_intended_object_under_zero_pointing_error(models):
    result = fig6.run(users=USERS[:1], gestures=2, error_scale=0.0, keypoint_noise_px=0.0,
                      depth_noise_mm=0.0, models=models)
    for method in ("vgpn_nearest", "vgpn_ray"):
        diff = result["DIFF"][method]
        assert diff["success_rate"] == 1.0
        assert diff["pointing_used"] == 0  # the category alone decides in DIFF
        same = result["SAME"][method]
        assert same["success_rate"] == 1.0
        assert all(t["pointing_used"] for t in same["tries"])  # only pointing decides in SAME
        assert all(t["score"] == 5 for t in same["tries"])
    for layout in ("SAME", "DIFF"):
        tries = result[layout]["pointing_only"]["tries"]
        assert all(t["chosen"] is None for t in tries)
        assert {t["intended"] for t in tries} == set(fig6.LAYOUTS[layout]["objects"])


def test_fig6_score_bands():
    assert [fig6.score(d) for d in (0.0, 0.2, 0.35, 0.6, 0.9)] == [5, 4, 3, 2, 1]


@pytest.mark.timeout(120)
def test_table2_chain_adds_little_with_perfect_sensing():
    result = table2.run(users=USERS[:1], gestures=1, keypoint_noise_px=0.0, depth_noise_mm=0.0)
    assert set(result["bands"]) == {"near", "middle", "far"}
    assert len(result["samples"]) == len(table2.TARGET_DISTANCES_M)
    for entry in result["bands"].values():
        assert entry["gestures"] >= 1
        for kind in ("human", "chain", "added"):
            assert set(entry[kind]) == {"x", "y", "distance"}
    near = result["bands"]["near"]["added"]["distance"]["mean"]
    assert near is not None and near < 0.15
    assert [table2.band_of(d) for d in (1.5, 2.0, 2.5, 3.0, 3.5)] == [
        "near", "near", "middle", "middle", "far"]


@pytest.mark.timeout(180)
def test_micro_quick_reports_every_part(models):
    result = micro.run(quick=True, models=models)
    assert {"parser", "tree_tick", "kobuki_codec", "planner", "pose_network", "stt"} <= set(
        result)
    assert result["kobuki_codec"]["frames_recovered"] == result["kobuki_codec"]["frames"]
    assert result["stt"]["rows"][0]["audio_s"] > 0
    assert "parser" in micro.table(result)


def test_cli_rejects_bad_counts():
    done = subprocess.run([sys.executable, "-m", "vgpn_bt", "bench", "table2", "--users", "9",
                           "--json"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert "--users" in done.stderr


@pytest.mark.timeout(120)
def test_cli_table2_json_and_plot(tmp_path):
    done = subprocess.run([sys.executable, "-m", "vgpn_bt", "bench", "table2", "--users", "1",
                           "--tries", "1", "--json", "--plot", str(tmp_path)],
                          capture_output=True, text=True, timeout=110)
    assert done.returncode == 0, done.stderr
    payload = json.loads(done.stdout)
    assert set(payload["table2"]["bands"]) == {"near", "middle", "far"}
    assert (tmp_path / "table2_accuracy.png").is_file()
