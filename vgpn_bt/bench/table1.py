"""Table I - efficiency: voice command -> navigation goal, pointing-only vs VGPN.

The paper's Scene 1: a room with a unique door; each user says "go to that door" and points at
it (pointing-only needs the gesture; VGPN does not, the door being unique). Per try:

* T1 - speech recognition: the real pocketsphinx recogniser on the user's synthesised voice
  (flite, cached), its compute time from the end of speech to the transcript (both passes);
* T2 - pointing estimation: the real pose network (``openpose-mobilenet``) run on the rendered
  frame, plus the ray/floor geometry; the simulator's true keypoints supply the geometry (the
  network's cost is paid and counted, see :class:`vgpn_bt.bench.rig.NetworkCostOracle`); every
  attempt of a try is summed (pointing-only retries until it sees a pointing arm);
* T3 - everything else from the transcript to the navigation goal being issued: parsing, the
  pointing-needed check, the target decision (with its costmap checks), sending the goal;
* T = T1 + T2 + T3 (compute times, like the paper's). The rendering of the frame (a simulator
  cost, not a robot's) is reported apart as ``capture_ms``; ``latency_ms`` is the wall-clock
  time from the transcript to the goal, which also holds the waits for the next 20 Hz tick.

Both trees run on the same runtime, in the same world, with the same users and gestures.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Any

from vgpn_bt.bench.rig import SIM_WORLDS, TREES, BenchRig, PersonPlacement, SharedModels
from vgpn_bt.bench.stats import fmt, mean_sd, text_table
from vgpn_bt.bench.users import USERS, UserProfile

logger = logging.getLogger(__name__)

PAPER = {
    "pointing_only": {"T": 151.73},
    "vgpn": {"T": 30.61, "T3": 9.23},
    "reduction": 0.798,
}
WORLD = SIM_WORLDS / "scene1.yaml"
ROBOT_POSE = (2.5, 2.5, 0.46)
#: The user stands to the side of the room, the door (x = 6.95) at their side.
PERSON_SPOT = (5.3, 3.9)
#: The floor just in front of the door: where "that door" is pointed at.
DOOR_FLOOR = (6.4, 2.5)
SAY = "go to that door"
TREE_FILES = {"pointing_only": TREES / "pointing_only.xml", "vgpn": TREES / "vgpn.xml"}
COLUMNS = ("T1", "T2", "T3", "T")
#: A try that measured nothing (pre-empted, wake phrase missed) is repeated up to this often.
RETRIES = 3


def _summary(records: list[dict[str, Any]]) -> dict[str, Any]:
    goals = [r for r in records if r["outcome"] == "goal"]
    out: dict[str, Any] = {key: mean_sd(r[key] for r in goals) for key in COLUMNS}
    out["capture_ms"] = mean_sd(r["capture_ms"] for r in goals)
    out["network_ms"] = mean_sd(r["network_ms"] for r in goals if r["pointing_attempts"])
    out["latency_ms"] = mean_sd(r["latency_ms"] for r in goals if r["latency_ms"] is not None)
    out["tries"] = len(records)
    out["goals"] = len(goals)
    out["no_goal"] = sum(r["outcome"] == "no_goal" for r in records)
    out["no_wake"] = sum(r["outcome"] == "no_wake" for r in records)
    out["preempted"] = sum(r["outcome"] == "preempted" for r in records)
    out["discarded"] = sum(r["discarded"] for r in records)
    out["timeouts"] = sum(r["outcome"] == "timeout" for r in records)
    out["pointing_used"] = sum(bool(r["pointing_used"]) for r in goals)
    out["pointing_attempts"] = sum(r["pointing_attempts"] for r in goals)
    out["transcripts_correct"] = sum(r["transcript"] == SAY for r in records)
    out["to_door"] = sum(r["target_object"] == "door_1" for r in goals)
    return out


def run(*, users: tuple[UserProfile, ...] = USERS, tries: int = 20, seed: int = 1,
        models: SharedModels | None = None, timeout_s: float = 30.0) -> dict[str, Any]:
    """Run the experiment.

    Args:
        users: the simulated users.
        tries: tries per user and tree.
        seed: noise seed (the gesture is exact: this experiment measures time, not aim).
        models: shared models (loaded here when None).
        timeout_s: per-try limit.

    Returns:
        Every number: per tree ``{"T1": {"mean", "sd", "n"}, ..., "tries": [...]}``, the
        ``reduction`` (1 - VGPN T / pointing-only T), the paper's values and the settings.
    """
    models = models or SharedModels()
    started = time.monotonic()
    result: dict[str, Any] = {}
    for name, tree in TREE_FILES.items():
        records: list[dict[str, Any]] = []
        for k, user in enumerate(users):
            spot = (PERSON_SPOT[0] + user.offset[0], PERSON_SPOT[1] + user.offset[1])
            # The door is on the user's left: the left arm points at it.
            with BenchRig(world=WORLD, robot_pose=ROBOT_POSE,
                          person=PersonPlacement(spot, height=user.height), tree=tree,
                          models=models, audio=True, voice=user.voice, estimator="network",
                          seed=seed + k) as rig:
                rig.warm_up(SAY)
                for i in range(tries):
                    record, discarded = rig.run_counted(SAY, retries=RETRIES,
                                                        point_at=DOOR_FLOOR, arm="left",
                                                        timeout_s=timeout_s)
                    records.append({"user": user.name, "try": i, "discarded": discarded,
                                    **record.to_json()})
            logger.info("table1 %s: %s done", name, user.name)
        result[name] = {**_summary(records), "records": records}
    po, vg = result["pointing_only"]["T"]["mean"], result["vgpn"]["T"]["mean"]
    result["reduction"] = None if not po or vg is None else round(1.0 - vg / po, 4)
    result["ratio"] = None if not po or vg is None else round(vg / po, 4)
    po_rest = _rest(result["pointing_only"])
    vg_rest = _rest(result["vgpn"])
    result["reduction_after_stt"] = (
        None if not po_rest or vg_rest is None else round(1.0 - vg_rest / po_rest, 4))
    result["paper"] = PAPER
    result["settings"] = {
        "users": [u.name for u in users], "voices": [u.voice for u in users], "tries": tries,
        "seed": seed, "say": SAY, "world": WORLD.name, "robot_pose": ROBOT_POSE,
        "person_spot": PERSON_SPOT, "pointing_at": DOOR_FLOOR, "estimator": "openpose-mobilenet",
        "rate_hz": 20.0, "wall_s": round(time.monotonic() - started, 1),
    }
    return result


def _rest(summary: dict[str, Any]) -> float | None:
    """T2 + T3: the part of T that the trees differ in (both run the same T1)."""
    t2, t3 = summary["T2"]["mean"], summary["T3"]["mean"]
    return None if t2 is None or t3 is None else t2 + t3


def table(result: dict[str, Any]) -> str:
    """The table as the paper lays it out, with the paper's T beside ours."""
    rows = []
    for name, label in (("pointing_only", "pointing-only"), ("vgpn", "VGPN")):
        s = result[name]
        paper = PAPER[name].get("T")
        rows.append((label, *(fmt(s[c]) for c in COLUMNS), f"{paper:.2f}",
                     fmt(s["capture_ms"]), fmt(s["latency_ms"]),
                     f"{s['goals']}/{s['tries']}", s["pointing_used"]))
    header = ("tree", "T1 (ms)", "T2 (ms)", "T3 (ms)", "T (ms)", "paper T", "render (ms)",
              "latency (ms)", "goals", "pointing")
    lines = [text_table(header, rows)]
    if result["reduction"] is not None:
        lines.append(
            f"reduction of T: {100 * result['reduction']:.1f} % (paper "
            f"{100 * PAPER['reduction']:.1f} %); VGPN T = {100 * result['ratio']:.1f} % of "
            f"pointing-only's; after STT (T2 + T3): "
            f"{100 * (result['reduction_after_stt'] or 0):.1f} % less")
    return "\n".join(lines)


def plot(result: dict[str, Any], out_dir: Path) -> Path:
    """Stacked T1/T2/T3 bars with the SD of T, ours beside the paper's T."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    labels = ("pointing-only", "VGPN")
    names = ("pointing_only", "vgpn")
    bottom = [0.0, 0.0]
    colours = {"T1": "#4c72b0", "T2": "#dd8452", "T3": "#55a868"}
    for column in ("T1", "T2", "T3"):
        values = [result[n][column]["mean"] or 0.0 for n in names]
        ax.bar(labels, values, bottom=bottom, color=colours[column], label=column, width=0.5)
        bottom = [b + v for b, v in zip(bottom, values, strict=True)]
    sds = [result[n]["T"]["sd"] or 0.0 for n in names]
    ax.errorbar(labels, bottom, yerr=sds, fmt="none", ecolor="black", capsize=5)
    paper = [PAPER[n]["T"] for n in names]
    ax.scatter(labels, paper, marker="D", color="black", zorder=3, label="paper T")
    ax.set_ylabel("voice -> goal compute time (ms)")
    title = "Table I: efficiency (unique door, pointing unnecessary)"
    if result["reduction"] is not None:
        title += f"\nreduction {100 * result['reduction']:.1f} % (paper 79.8 %)"
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    ax.set_ylim(0, max(max(bottom) + max(sds), max(paper)) * 1.15 or 1.0)
    path = out_dir / "table1_efficiency.png"
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path

