"""Figure 6 - target choice under imprecise pointing: two objects 20 cm apart, 2 m away.

Layouts: SAME (two identical black chairs: only pointing can tell them apart) and DIFF (a
chair and a box: the spoken category alone picks the target). 5 users x 10 imprecise gestures
(the human model's sigma x :data:`vgpn_bt.bench.users.IMPRECISE_FACTOR`, each user's habits
included), the intended object alternating between the two. Methods, each a shipped tree run
by the same runtime: pointing-only (the target is P), VGPN with the nearest-to-P rule
(``trees/vgpn.xml``) and VGPN with the ray rule (``vgpn.xml`` with ``rule="ray"``, an XML
edit). Every method sees the same gestures. The user's words go in as text: this experiment
is about the target, Table I covers the speech path.

Scores, from where the robot is sent (the goal's target point) to the intended object's centre:
success = the robot goes to the intended object (VGPN: it chose that object; pointing-only: P
is nearer the intended object than the other one and within :data:`REACH_M` of it);
score 1-5 = 5 within 10 cm, 4 within 25 cm, 3 within 40 cm, 2 within 70 cm (the other object
of the pair is 60 cm away), 1 beyond or no goal. The paper's scores were users' ratings; ours
is a distance proxy for them.
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path
from typing import Any

from vgpn_bt.bench.noise import DEPTH_NOISE_MM_AT_1M
from vgpn_bt.bench.rig import (
    BENCH_DATA,
    SIM_WORLDS,
    TREES,
    BenchRig,
    PersonPlacement,
    SharedModels,
    tree_variant,
)
from vgpn_bt.bench.stats import mean_sd, text_table
from vgpn_bt.bench.users import (
    IMPRECISE_FACTOR,
    USERS,
    PointingErrorModel,
    UserProfile,
    calibrate_sigma,
)

LAYOUTS = {
    "SAME": {"world": BENCH_DATA / "same_identical.yaml",
             "objects": {"chair_a": "chair", "chair_b": "chair"}},
    "DIFF": {"world": SIM_WORLDS / "diff_pair.yaml",
             "objects": {"chair_a": "chair", "box_b": "box"}},
}
ROBOT_POSE = (1.0, 2.5, 0.0)
PERSON_SPOT = (3.0, 3.0)
METHODS = ("pointing_only", "vgpn_nearest", "vgpn_ray")
REACH_M = 0.45
SCORE_BANDS_M = ((0.10, 5), (0.25, 4), (0.40, 3), (0.70, 2))
KEYPOINT_NOISE_PX = 2.0


def score(distance_m: float) -> int:
    """1-5 from the distance between where the robot went and the intended object."""
    for limit, value in SCORE_BANDS_M:
        if distance_m <= limit:
            return value
    return 1


def _trees(tmp: Path) -> dict[str, Path]:
    return {
        "pointing_only": TREES / "pointing_only.xml",
        "vgpn_nearest": TREES / "vgpn.xml",
        "vgpn_ray": tree_variant(TREES / "vgpn.xml", out_dir=tmp / "ray",
                                 replacements={'rule="nearest"': 'rule="ray"'}),
    }


def run(*, users: tuple[UserProfile, ...] = USERS, gestures: int = 10, seed: int = 3,
        layouts: tuple[str, ...] = ("SAME", "DIFF"), models: SharedModels | None = None,
        error_scale: float | None = None, keypoint_noise_px: float = KEYPOINT_NOISE_PX,
        depth_noise_mm: float = DEPTH_NOISE_MM_AT_1M, timeout_s: float = 30.0) -> dict[str, Any]:
    """Run the experiment.

    Args:
        error_scale: the gestures' sigma as a multiple of the calibrated human sigma (default
            :data:`IMPRECISE_FACTOR`; 0: exact gestures).

    Returns:
        ``{layout: {method: {"success_rate", "score": {mean, sd, n}, "tries": [...]}}}`` plus
        settings.
    """
    models = models or SharedModels()
    started = time.monotonic()
    calibration = calibrate_sigma()
    factor = IMPRECISE_FACTOR if error_scale is None else error_scale
    sigma = calibration["sigma_rad"] * factor
    result: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="vgpn-fig6-") as tmp:
        trees = _trees(Path(tmp))
        for layout in layouts:
            spec = LAYOUTS[layout]
            objects = list(spec["objects"])
            result[layout] = {}
            for method in METHODS:
                # The same gestures for every method: the generator restarts per method.
                model = PointingErrorModel(sigma_rad=sigma, seed=seed)
                tries: list[dict[str, Any]] = []
                for k, user in enumerate(users):
                    with BenchRig(world=spec["world"], robot_pose=ROBOT_POSE,
                                  person=PersonPlacement(PERSON_SPOT, height=user.height),
                                  tree=trees[method], models=models, audio=False,
                                  estimator="oracle", keypoint_noise_px=keypoint_noise_px,
                                  depth_noise_mm=depth_noise_mm, seed=seed * 100 + k) as rig:
                        centres = {o: tuple(rig.world.semantic_map.get(o).position)
                                   for o in objects}
                        for g in range(gestures):
                            intended = objects[(g + k) % 2]
                            say = f"go to that {spec['objects'][intended]}"
                            error = model.draw(user)
                            record, discarded = rig.run_counted(
                                say, retries=3, point_at=centres[intended], arm=user.arm,
                                error_rad=error, timeout_s=timeout_s)
                            tries.append({**_judge(record, user, g, intended, say, error,
                                                   centres), "discarded": discarded})
                result[layout][method] = _summary(tries)
    result["settings"] = {
        "users": [u.name for u in users], "gestures": gestures, "seed": seed,
        "layouts": {name: str(LAYOUTS[name]["world"].name) for name in layouts},
        "robot_pose": ROBOT_POSE, "person_spot": PERSON_SPOT, "sigma_deg":
        round(math.degrees(sigma), 2), "error_scale": factor,
        "keypoint_noise_px": keypoint_noise_px, "depth_noise_mm_at_1m": depth_noise_mm,
        "reach_m": REACH_M, "score_bands_m": SCORE_BANDS_M,
        "wall_s": round(time.monotonic() - started, 1),
    }
    return result


def _judge(record: Any, user: UserProfile, gesture: int, intended: str, say: str,
           error: tuple[float, float], centres: dict[str, tuple[float, float]]) -> dict:
    where = record.target_xy
    if where is None:
        success, distance = False, math.inf
    else:
        distance = math.dist(where, centres[intended])
        if record.target_object is not None:
            success = record.target_object == intended
        else:
            nearest = min(centres, key=lambda o: math.dist(where, centres[o]))
            success = nearest == intended and distance <= REACH_M
    return {
        "user": user.name, "gesture": gesture, "say": say, "intended": intended,
        "error_deg": [round(math.degrees(e), 2) for e in error], "outcome": record.outcome,
        "chosen": record.target_object, "rule": record.rule, "target_xy": where,
        "floor_point": record.floor_point,
        "pointing_used": record.pointing_used, "prompts": record.prompts,
        "distance_m": None if math.isinf(distance) else round(distance, 3),
        "success": success, "score": score(distance),
    }


def _summary(tries: list[dict[str, Any]]) -> dict[str, Any]:
    n = len(tries)
    return {
        "success_rate": round(sum(t["success"] for t in tries) / n, 4) if n else None,
        "successes": sum(t["success"] for t in tries),
        "score": mean_sd((t["score"] for t in tries), digits=2),
        "goals": sum(t["outcome"] == "goal" for t in tries),
        "pointing_used": sum(t["pointing_used"] for t in tries),
        "tries": tries,
    }


LABELS = {"pointing_only": "pointing-only", "vgpn_nearest": "VGPN nearest",
          "vgpn_ray": "VGPN ray"}


def table(result: dict[str, Any]) -> str:
    rows = []
    for layout in ("SAME", "DIFF"):
        if layout not in result:
            continue
        for method in METHODS:
            s = result[layout][method]
            rows.append((layout, LABELS[method], f"{100 * s['success_rate']:.0f} %",
                         f"{s['successes']}/{len(s['tries'])}",
                         f"{s['score']['mean']:.2f} ± {s['score']['sd']:.2f}",
                         f"{s['goals']}/{len(s['tries'])}", s["pointing_used"]))
    header = ("layout", "method", "success", "n", "score 1-5", "goals", "pointing used")
    st = result["settings"]
    return (text_table(header, rows) + f"\ngesture sigma {st['sigma_deg']}° "
            f"({st['error_scale']}x the human model), keypoint noise {st['keypoint_noise_px']} "
            f"px, depth noise {st['depth_noise_mm_at_1m']} mm·(z/1 m)²")


def plot(result: dict[str, Any], out_dir: Path) -> Path:
    """Success rate and mean score per layout and method."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    out_dir.mkdir(parents=True, exist_ok=True)
    layouts = [name for name in ("SAME", "DIFF") if name in result]
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.8))
    x = np.arange(len(layouts))
    width = 0.26
    colours = {"pointing_only": "#8c8c8c", "vgpn_nearest": "#4c72b0", "vgpn_ray": "#55a868"}
    for i, method in enumerate(METHODS):
        rates = [100 * result[name][method]["success_rate"] for name in layouts]
        scores = [result[name][method]["score"]["mean"] for name in layouts]
        sds = [result[name][method]["score"]["sd"] for name in layouts]
        left.bar(x + (i - 1) * width, rates, width, label=LABELS[method], color=colours[method])
        right.bar(x + (i - 1) * width, scores, width, yerr=sds, capsize=3,
                  label=LABELS[method], color=colours[method])
    for ax, label in ((left, "success rate (%)"), (right, "score (1-5)")):
        ax.set_xticks(x, layouts)
        ax.set_ylabel(label)
    left.set_ylim(0, 105)
    right.set_ylim(0, 5.5)
    left.legend(fontsize=8)
    fig.suptitle("Figure 6: two objects 20 cm apart at 2 m, imprecise pointing", fontsize=11)
    fig.tight_layout()
    path = out_dir / "fig6_target_choice.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
