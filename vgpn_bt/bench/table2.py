"""Table II - floor-point accuracy: where the chain puts P against where the user aimed.

5 users x 5 targets (2 near <= 2 m, 2 middle 2-3 m, 1 far > 3 m, distances from the user's
feet) x 5 gestures. Each gesture deflects the user's eye->wrist ray by the human pointing-error
model (:mod:`vgpn_bt.bench.users`, calibrated to assumed per-band figures); the simulator
renders the RGB-D frame from the robot's camera; depth carries Xtion-like noise
(:mod:`vgpn_bt.bench.noise`) and the keypoints Gaussian pixel noise; the real pointing chain
(:func:`vgpn_bt.pointing.estimate_pointing`: lift eye and wrist with depth, ray, floor) gives P.

Errors are reported in the user's frame: X along the user -> target direction (positive:
beyond the target), Y across it (positive: to the user's left), and the distance. Three
comparisons: human (where the deflected ray truly meets the floor, vs the target), chain (P vs
the target: what the robot uses) and added (P vs the human hit: what our sensing adds).
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from vgpn_bt.bench.noise import DEPTH_NOISE_MM_AT_1M, NoisyDepthCamera
from vgpn_bt.bench.rig import SIM_WORLDS
from vgpn_bt.bench.stats import fmt, mean_sd, text_table
from vgpn_bt.bench.users import (
    ASSUMED_HUMAN_ERROR_M,
    USERS,
    PointingErrorModel,
    UserProfile,
    calibrate_sigma,
)

WORLD = SIM_WORLDS / "diff_pair.yaml"
ROBOT_POSE = (0.5, 2.5, 0.0)
PERSON_SPOT = (3.0, 2.5)
#: Target distances (m from the user's feet): 2 near, 2 middle, 1 far.
TARGET_DISTANCES_M = (1.5, 2.0, 2.5, 2.9, 3.5)
#: Bearings (rad from the user's facing) cycled over targets and users.
BEARINGS_RAD = (-1.1, 1.1, -0.65, 0.65, 1.4, -1.4)
KEYPOINT_NOISE_PX = 2.0
BANDS = ("near", "middle", "far")


def band_of(distance_m: float) -> str:
    """near <= 2 m < middle <= 3 m < far."""
    return "near" if distance_m <= 2.0 else "middle" if distance_m <= 3.0 else "far"


def _components(vector: np.ndarray, along: np.ndarray) -> tuple[float, float, float]:
    """(X along, Y left of ``along``, length) of a 2D error vector."""
    left = np.array([-along[1], along[0]])
    return float(vector @ along), float(vector @ left), float(np.linalg.norm(vector))


def run(*, users: tuple[UserProfile, ...] = USERS, gestures: int = 5,
        distances_m: tuple[float, ...] = TARGET_DISTANCES_M, seed: int = 2,
        keypoint_noise_px: float = KEYPOINT_NOISE_PX,
        depth_noise_mm: float = DEPTH_NOISE_MM_AT_1M) -> dict[str, Any]:
    """Run the experiment.

    Returns:
        ``{"bands": {band: {"human"|"chain"|"added": {"x", "y", "distance": {mean, sd, n}}}},
        "failures": {...}, "calibration": {...}, "samples": [...], "settings": {...}}``.
    """
    from vgpn_bt.perception.estimator import OracleEstimator
    from vgpn_bt.pointing import PointingFailure, estimate_pointing
    from vgpn_bt.sim.scenario import scenario_from_dict
    from vgpn_bt.sim.world import SimWorld

    started = time.monotonic()
    calibration = calibrate_sigma()
    model = PointingErrorModel(sigma_rad=calibration["sigma_rad"], seed=seed)
    samples: list[dict[str, Any]] = []
    for k, user in enumerate(users):
        spot = PERSON_SPOT
        scenario = scenario_from_dict({
            "world": str(WORLD.resolve()), "robot": {"pose": list(ROBOT_POSE)},
            "person": {"position": list(spot), "height": user.height},
            "turns": [{"say": "go there"}],
        })
        world = SimWorld.from_scenario(scenario, start=False)
        try:
            camera = NoisyDepthCamera(world.camera, seed=seed * 100 + k,
                                      sigma_mm_at_1m=depth_noise_mm)
            oracle = OracleEstimator(world.camera.true_people, noise_px=keypoint_noise_px,
                                     seed=seed * 100 + k)
            facing = world.person.yaw
            for t, distance in enumerate(distances_m):
                bearing = BEARINGS_RAD[(t + k) % len(BEARINGS_RAD)]
                heading = facing + bearing
                along = np.array([math.cos(heading), math.sin(heading)])
                target = np.asarray(spot) + distance * along
                for g in range(gestures):
                    error = model.draw(user)
                    world.person.point_at(tuple(target), arm=user.arm, error_rad=error)
                    hit = world.person.floor_point()
                    frame = camera.grab()
                    sample: dict[str, Any] = {
                        "user": user.name, "target": [round(float(v), 3) for v in target],
                        "distance_m": distance, "band": band_of(distance), "gesture": g,
                        "error_deg": [round(math.degrees(e), 3) for e in error],
                        "human": None, "chain": None, "added": None, "failure": None,
                    }
                    if hit is None:
                        sample["failure"] = "human ray misses the floor"
                        samples.append(sample)
                        continue
                    hit = np.asarray(hit, float)
                    sample["human"] = _components(hit - target, along)
                    try:
                        result = estimate_pointing(oracle.estimate(frame.rgb), frame,
                                                   world.camera.T_map_camera())
                    except PointingFailure as failure:
                        sample["failure"] = type(failure).__name__
                        samples.append(sample)
                        continue
                    p = np.asarray(result.floor_point, float)
                    sample["chain"] = _components(p - target, along)
                    sample["added"] = _components(p - hit, along)
                    samples.append(sample)
        finally:
            world.close()
    bands: dict[str, Any] = {}
    for band in BANDS:
        rows = [s for s in samples if s["band"] == band]
        entry: dict[str, Any] = {"gestures": len(rows),
                                 "failures": sum(s["failure"] is not None for s in rows),
                                 "assumed_human_distance_m": ASSUMED_HUMAN_ERROR_M[band]}
        for kind in ("human", "chain", "added"):
            good = [s[kind] for s in rows if s[kind] is not None]
            entry[kind] = {axis: mean_sd((g[i] for g in good), digits=3)
                           for i, axis in enumerate(("x", "y", "distance"))}
        bands[band] = entry
    failures: dict[str, int] = {}
    for s in samples:
        if s["failure"] is not None:
            failures[s["failure"]] = failures.get(s["failure"], 0) + 1
    return {
        "bands": bands,
        "failures": failures,
        "calibration": calibration,
        "samples": samples,
        "settings": {
            "users": [u.name for u in users], "gestures": gestures,
            "distances_m": list(distances_m), "seed": seed, "world": WORLD.name,
            "robot_pose": ROBOT_POSE, "person_spot": PERSON_SPOT,
            "keypoint_noise_px": keypoint_noise_px, "depth_noise_mm_at_1m": depth_noise_mm,
            "sigma_deg": calibration["sigma_deg"], "wall_s": round(time.monotonic() - started, 1),
        },
    }


def _m(summary: dict) -> str:
    return fmt({k: (None if v is None else 100 * v) if k in ("mean", "sd") else v
                for k, v in summary.items()})


def table(result: dict[str, Any]) -> str:
    """Mean ± SD per band in centimetres."""
    rows = []
    for band in BANDS:
        entry = result["bands"][band]
        for kind in ("human", "chain", "added"):
            e = entry[kind]
            rows.append((band if kind == "human" else "", kind, _m(e["x"]), _m(e["y"]),
                         _m(e["distance"]),
                         f"{100 * entry['assumed_human_distance_m']:.0f}" if kind == "human"
                         else "", f"{entry['gestures'] - entry['failures']}/{entry['gestures']}"
                         if kind == "chain" else ""))
    header = ("band", "error", "X (cm)", "Y (cm)", "distance (cm)", "assumed human (cm)",
              "estimated")
    cal = result["calibration"]
    return (text_table(header, rows)
            + f"\nhuman model sigma = {cal['sigma_deg']}° (calibrated to the assumed figures);"
            f" keypoint noise {result['settings']['keypoint_noise_px']} px, depth noise "
            f"{result['settings']['depth_noise_mm_at_1m']} mm·(z/1 m)²; failures: "
            f"{result['failures'] or 'none'}")


def plot(result: dict[str, Any], out_dir: Path) -> Path:
    """Scatter of the errors (user frame) per band: human vs chain."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.9), sharex=True, sharey=True)
    for ax, band in zip(axes, BANDS, strict=True):
        rows = [s for s in result["samples"] if s["band"] == band]
        for kind, colour, marker in (("human", "#4c72b0", "o"), ("chain", "#dd8452", "x")):
            pts = np.array([s[kind][:2] for s in rows if s[kind] is not None]).reshape(-1, 2)
            ax.scatter(100 * pts[:, 1], 100 * pts[:, 0], s=14, c=colour, marker=marker,
                       label=kind)
        ax.axhline(0, color="grey", lw=0.5)
        ax.axvline(0, color="grey", lw=0.5)
        d = result["bands"][band]["chain"]["distance"]["mean"]
        ax.set_title(f"{band}: chain error {100 * (d or 0):.0f} cm", fontsize=10)
        ax.set_xlabel("Y across (cm, + left)")
        ax.set_aspect("equal", adjustable="box")
    axes[0].set_ylabel("X along (cm, + beyond)")
    axes[0].legend(fontsize=8)
    fig.suptitle("Table II: floor-point error (human model vs estimated P)", fontsize=11)
    fig.tight_layout()
    path = out_dir / "table2_accuracy.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
