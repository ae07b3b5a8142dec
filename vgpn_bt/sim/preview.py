"""See a scenario the way the robot will: the camera's colour and depth images for each turn,
the top-down plot, and a check that the person is staged where the camera can see them.

    python -m vgpn_bt.sim.preview vgpn_bt/sim/data/scenarios/scene2_chair.yaml --out /tmp/preview

Writes ``turn<N>_rgb.png``, ``turn<N>_depth.png`` (near = dark, no reading = black) and
``turn<N>_map.png``, and prints one line per turn: the person's distance, which of the eyes and
wrists the camera sees, and where the true pointing ray meets the floor.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from vgpn_bt.sim.plot import plot_interaction
from vgpn_bt.sim.scenario import Scenario, load_scenario
from vgpn_bt.sim.world import SimWorld

POINTING_JOINTS = ("right_eye", "left_eye", "right_wrist", "left_wrist")


@dataclass(frozen=True)
class TurnPreview:
    """What the camera sees in one turn.

    Args:
        index: the turn's position in the scenario.
        say: its utterance.
        person_distance_m: from the robot's start to the person (None: nobody).
        missing_joints: eyes and wrists the camera does not see (all four when nobody is seen).
        floor_point: where the true (deflected) eye→wrist ray meets the floor, or None.
        images: the files written.
    """

    index: int
    say: str
    person_distance_m: float | None
    missing_joints: tuple[str, ...]
    floor_point: tuple[float, float] | None
    images: tuple[Path, ...]

    def line(self) -> str:
        """One human-readable line."""
        distance = "nobody" if self.person_distance_m is None else f"{self.person_distance_m:.2f} m"
        seen = "eyes+wrists seen" if not self.missing_joints else (
            "not seen: " + ", ".join(self.missing_joints))
        floor = "" if self.floor_point is None else (
            f"; floor point ({self.floor_point[0]:.2f}, {self.floor_point[1]:.2f})")
        return f"turn {self.index} {self.say!r}: person {distance}, {seen}{floor}"


def preview_scenario(scenario: Scenario, out_dir: str | Path) -> list[TurnPreview]:
    """Render every turn of a scenario from the robot's starting pose.

    Args:
        scenario: the loaded scenario.
        out_dir: where the PNGs go (created).

    Returns:
        One TurnPreview per turn.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    world = SimWorld.from_scenario(scenario, start=False)
    x, y, theta = scenario.robot_pose
    previews = []
    for index, turn in enumerate(scenario.turns):
        world.begin_turn(turn)
        frame = world.camera.grab()
        seen = world.camera.true_people()
        visible = set(seen[0].keypoints) if seen else set()
        rgb_path, depth_path = out / f"turn{index}_rgb.png", out / f"turn{index}_depth.png"
        Image.fromarray(frame.rgb).save(rgb_path)
        Image.fromarray(depth_image(frame.depth_mm)).save(depth_path)
        person = world.person
        ray = {}
        if person is not None and person.pointing.arm is not None:
            ray = {"ray_origin": person.eye(person.pointing.arm),
                   "ray_direction": person.pointing_direction()}
        map_path = plot_interaction(
            out / f"turn{index}_map.png",
            semantic_map=world.semantic_map,
            occupancy=world.occupancy,
            robot_pose=(x, y, theta),
            person=None if person is None else (*person.position, person.yaw),
            floor_point=None if person is None else person.floor_point(),
            title=f"{scenario.name}: {turn.say!r}",
            **ray,
        )
        previews.append(
            TurnPreview(
                index=index,
                say=turn.say,
                person_distance_m=None if person is None
                else math.dist(person.position, (x, y)),
                missing_joints=tuple(j for j in POINTING_JOINTS if j not in visible),
                floor_point=None if person is None else person.floor_point(),
                images=(rgb_path, depth_path, map_path),
            )
        )
    return previews


def depth_image(depth_mm: np.ndarray, *, far_mm: int = 8000) -> np.ndarray:
    """A uint8 picture of a depth image: near dark, far light, no reading black."""
    picture = np.clip(depth_mm.astype(np.float32) / far_mm, 0.0, 1.0) * 205 + 50
    return np.where(depth_mm > 0, picture, 0).astype(np.uint8)


def main(argv: list[str] | None = None) -> int:
    """Preview scenarios from the command line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", type=Path, nargs="+")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    args = parser.parse_args(argv)
    for path in args.scenario:
        scenario = load_scenario(path)
        print(f"{scenario.name}:")
        for preview in preview_scenario(scenario, args.out / scenario.name):
            print("  " + preview.line())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
