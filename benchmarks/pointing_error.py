"""Floor-point error the pointing chain adds on synthetic depth with Xtion-like noise.

A person stands ``--person-m`` in front of the robot's camera (0.60 m high, pitched up 15°,
DESIGN.md §4) and points at floor targets 1–5 m from their feet, in four directions (±45°, ±90°
from the camera). The 2D keypoints are exact projections; the depth image carries, per pixel,
the true depth of the skin (eyes 1.2 cm, wrists 2.5 cm in front of the joint centres, as the
chain assumes) plus Gaussian noise σ = 1.5 mm·(z / 1 m)², quantised to whole millimetres, over a
wall at 6 m. The error is the distance between the estimated floor point and the true one (the
intersection of the true eye→wrist line with the floor): what lifting, windowed medians and
the ray construction add, not the user's own pointing error.

    .venv/bin/python benchmarks/pointing_error.py [--json] [--trials 25] [--person-m 2.5]
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from drivers.xtion.frame import Intrinsics, RgbdFrame
from vgpn_bt.perception.keypoints import Keypoint, Person
from vgpn_bt.pointing import PointingFailure, estimate_pointing
from vgpn_bt.pointing.config import JOINT_DEPTH_OFFSETS_M

INTRINSICS = Intrinsics.from_fov(width=640, height=480)
CAMERA_HEIGHT_M = 0.60
CAMERA_PITCH_RAD = math.radians(15.0)
WALL_M = 6.0
PATCH_PX = 8  # radius of the body surface drawn around each keypoint
EYE_TO_WRIST_M = 0.55
AZIMUTHS_RAD = tuple(math.radians(a) for a in (-90.0, -45.0, 45.0, 90.0))


def camera_pose() -> np.ndarray:
    """T_map_camera: at (0, 0, 0.6) looking along +x, pitched up."""
    optical = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    c, s = math.cos(CAMERA_PITCH_RAD), math.sin(CAMERA_PITCH_RAD)
    pitch = np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])
    T = np.eye(4)
    T[:3, :3] = pitch @ optical
    T[:3, 3] = (0.0, 0.0, CAMERA_HEIGHT_M)
    return T


def person_joints(distance_m: float, target: np.ndarray) -> dict[str, np.ndarray]:
    """Map-frame joints of a person at (distance, 0) facing the camera, right arm on the ray."""
    centre = np.array([distance_m, 0.0, 0.0])

    def at(left: float, up: float, towards: float = 0.0) -> np.ndarray:
        return centre + np.array([-towards, left, up])

    joints = {
        "nose": at(0.0, 1.58, 0.08), "right_eye": at(-0.032, 1.62, 0.06),
        "left_eye": at(0.032, 1.62, 0.06), "neck": at(0.0, 1.45),
        "right_shoulder": at(-0.19, 1.42), "left_shoulder": at(0.19, 1.42),
        "right_hip": at(-0.11, 0.95), "left_hip": at(0.11, 0.95),
        "left_wrist": at(0.24, 0.80),
    }  # fmt: skip
    eye = joints["right_eye"]
    direction = (target - eye) / np.linalg.norm(target - eye)
    joints["right_wrist"] = eye + EYE_TO_WRIST_M * direction
    return joints


def sensor_noise_m(z_m: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    return rng.normal(0.0, 1.5e-3 * z_m**2)


def render(joints, T_map_camera, rng, keypoint_noise_px=0.0) -> tuple[Person, RgbdFrame]:
    T_camera_map = np.linalg.inv(T_map_camera)
    true_z = np.full((INTRINSICS.height, INTRINSICS.width), WALL_M)
    vv, uu = np.mgrid[0 : INTRINSICS.height, 0 : INTRINSICS.width]
    keypoints = {}
    # Far to near, so nearer body parts cover farther ones, as a real surface would.
    cameras = {n: T_camera_map[:3, :3] @ p + T_camera_map[:3, 3] for n, p in joints.items()}
    for name, pc in sorted(cameras.items(), key=lambda item: -item[1][2]):
        u, v = INTRINSICS.project(pc)
        # The sensor sees the skin, in front of the joint centre along the line of sight.
        skin = pc * (1.0 - JOINT_DEPTH_OFFSETS_M.get(name, 0.0) / np.linalg.norm(pc))
        true_z[(uu - u) ** 2 + (vv - v) ** 2 <= PATCH_PX**2] = skin[2]
        du, dv = rng.normal(0.0, keypoint_noise_px, size=2) if keypoint_noise_px else (0.0, 0.0)
        keypoints[name] = Keypoint(u=float(u + du), v=float(v + dv), confidence=0.9)
    measured = np.rint((true_z + sensor_noise_m(true_z, rng)) * 1000.0)
    depth = np.clip(measured, 0, 65535).astype(np.uint16)
    rgb = np.zeros((INTRINSICS.height, INTRINSICS.width, 3), np.uint8)
    return Person(keypoints=keypoints, score=1.0), RgbdFrame(rgb, depth, INTRINSICS)


def run(distances_m, person_m: float, trials: int, seed: int, noise_px: float) -> list[dict]:
    T = camera_pose()
    rng = np.random.default_rng(seed)
    rows = []
    for distance in distances_m:
        errors, failures = [], 0
        for azimuth in AZIMUTHS_RAD:
            # Directions measured from the person's feet, 0 = towards the camera.
            feet = np.array([person_m, 0.0, 0.0])
            target = feet + distance * np.array([-math.cos(azimuth), math.sin(azimuth), 0.0])
            joints = person_joints(person_m, target)
            eye, wrist = joints["right_eye"], joints["right_wrist"]
            truth = eye + (-eye[2] / (wrist - eye)[2]) * (wrist - eye)
            for _ in range(trials):
                person, frame = render(joints, T, rng, noise_px)
                try:
                    result = estimate_pointing([person], frame, T)
                except PointingFailure:
                    failures += 1
                    continue
                errors.append(float(np.hypot(*(np.array(result.floor_point) - truth[:2]))))
        errors_cm = np.array(errors) * 100.0
        rows.append({
            "target_m": distance, "person_m": person_m, "estimates": len(errors),
            "failures": failures,
            "mean_cm": float(errors_cm.mean()) if errors else None,
            "p95_cm": float(np.percentile(errors_cm, 95)) if errors else None,
            "max_cm": float(errors_cm.max()) if errors else None,
        })  # fmt: skip
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--trials", type=int, default=25, help="noise draws per target")
    parser.add_argument("--person-m", type=float, default=2.5, help="person's distance to camera")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--keypoint-noise-px", type=float, default=0.0,
        help="also jitter the 2D keypoints (Gaussian, pixels), as a pose network would",
    )  # fmt: skip
    args = parser.parse_args(argv)
    common = (args.trials, args.seed, args.keypoint_noise_px)
    rows = run((1.0, 2.0, 3.0, 4.0, 5.0), args.person_m, *common)
    rows += run((2.0,), 1.5, *common) + run((2.0,), 3.5, *common)
    if args.json:
        print(json.dumps({"noise": "1.5 mm (z/1 m)^2, mm quantised",
                          "keypoint_noise_px": args.keypoint_noise_px, "rows": rows}))  # fmt: skip
        return 0
    keypoints = f"2D keypoint noise {args.keypoint_noise_px:g} px"
    print(f"floor-point error added by the chain (Xtion-like depth noise, {keypoints})")
    print(f"{'person':>7} {'target':>7} {'n':>5} {'fail':>5} {'mean':>8} {'p95':>8} {'max':>8}")
    for row in rows:
        print(f"{row['person_m']:>6.1f}m {row['target_m']:>6.1f}m {row['estimates']:>5} "
              f"{row['failures']:>5} {row['mean_cm']:>6.2f}cm {row['p95_cm']:>6.2f}cm "
              f"{row['max_cm']:>6.2f}cm")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
