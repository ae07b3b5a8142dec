"""Simulated users and the human pointing-error model.

Five users differ in voice (flite voices, so pocketsphinx hears five different speakers), body
height, preferred arm and their pointing habits. A gesture's error is a deflection of the
eye->wrist ray (the ray the chain reconstructs, DESIGN.md §1.3): azimuth (about the vertical)
and elevation (in the vertical plane), in radians, drawn per gesture as

    azimuth   ~ N(bias_az_k * sigma, sigma)
    elevation ~ N(bias_el_k * sigma, sigma)

where ``sigma`` is one angular scale shared by everybody and ``bias_*_k`` are user k's habits
in units of sigma (people consistently over- or under-shoot). ``sigma`` is calibrated
(:func:`calibrate_sigma`) so that the model's floor-point error with *perfect* keypoints and
depth matches the assumed human figures per distance band (:data:`ASSUMED_HUMAN_ERROR_M`).

The paper's Table II values are not in our reference material: the band figures below are OUR
ASSUMPTIONS, stated in the README's results section, not the paper's numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np

from vgpn_bt.sim.person import SimPerson

#: Assumed mean floor-point error (m) of a human gesture by target distance band, perfect
#: keypoints. Our assumption (the paper's Table II is not available to us).
ASSUMED_HUMAN_ERROR_M = {"near": 0.15, "middle": 0.25, "far": 0.40}
#: Representative target distances (m, from the person's feet) used for the calibration.
CALIBRATION_DISTANCES_M = {"near": (1.5, 2.0), "middle": (2.5, 2.9), "far": (3.5,)}
#: fig6's "imprecise" gestures: this many times the calibrated human sigma.
IMPRECISE_FACTOR = 2.0


@dataclass(frozen=True)
class UserProfile:
    """One simulated user.

    Args:
        name: label in the tables.
        voice: flite voice.
        height: body height (m).
        arm: preferred pointing arm, "left" or "right".
        bias: (azimuth, elevation) habit in units of the model's sigma.
        offset: (dx, dy) of where this user stands relative to an experiment's nominal spot (m).
    """

    name: str
    voice: str
    height: float
    arm: str
    bias: tuple[float, float]
    offset: tuple[float, float]


#: Voices: of the synthetic voices installed, pocketsphinx's wake word hears flite's slt, rms
#: and kal16 ("hey robot, go to that door" recognised exactly); flite's awb, kal and every
#: espeak-ng voice tried are missed by the wake word, so the five users share those three.
USERS: tuple[UserProfile, ...] = (
    UserProfile("u1", "slt", 1.65, "right", (0.3, -0.4), (0.0, 0.0)),
    UserProfile("u2", "rms", 1.80, "right", (-0.2, 0.5), (0.2, -0.2)),
    UserProfile("u3", "kal16", 1.75, "left", (0.1, 0.2), (-0.2, 0.2)),
    UserProfile("u4", "rms", 1.70, "right", (-0.4, -0.2), (0.15, 0.25)),
    UserProfile("u5", "slt", 1.58, "left", (0.0, 0.6), (-0.15, -0.25)),
)


class PointingErrorModel:
    """Draws gesture errors (azimuth, elevation) in radians, reproducibly.

    Args:
        sigma_rad: the shared angular scale.
        seed: generator seed.
    """

    def __init__(self, *, sigma_rad: float, seed: int) -> None:
        if sigma_rad < 0.0:
            raise ValueError(f"sigma must be >= 0, got {sigma_rad}")
        self.sigma_rad = float(sigma_rad)
        self._rng = np.random.default_rng(seed)

    def draw(self, user: UserProfile) -> tuple[float, float]:
        """One gesture's (azimuth, elevation) error for ``user``."""
        bias = np.asarray(user.bias, float) * self.sigma_rad
        az, el = self._rng.normal(bias, self.sigma_rad, size=2)
        return float(az), float(el)


def standard_directions(count: int) -> tuple[float, ...]:
    """Target bearings (rad) relative to the person's facing, spread to both sides, never
    straight at the camera (a ray along the line of sight is degenerate for everybody)."""
    angles = (-1.1, 1.1, -0.65, 0.65, -1.4, 1.4)
    return tuple(angles[i % len(angles)] for i in range(count))


def human_floor_error(person: SimPerson, target: tuple[float, float], arm: str,
                      error_rad: tuple[float, float]) -> float | None:
    """Distance (m) between ``target`` and where the deflected eye->wrist ray meets the floor
    (None when it does not)."""
    person.point_at(target, arm=arm, error_rad=error_rad)
    hit = person.floor_point()
    return None if hit is None else math.dist(hit, target)


def _mean_errors(sigma: float, seed: int, gestures: int) -> dict[str, float]:
    model = PointingErrorModel(sigma_rad=sigma, seed=seed)
    out = {}
    for band, distances in CALIBRATION_DISTANCES_M.items():
        errors = []
        for user in USERS:
            person = SimPerson(position=(0.0, 0.0), yaw=math.pi, height=user.height)
            for d in distances:
                for bearing in standard_directions(4):
                    target = (d * math.cos(math.pi + bearing), d * math.sin(math.pi + bearing))
                    for _ in range(gestures):
                        e = human_floor_error(person, target, user.arm, model.draw(user))
                        errors.append(10.0 if e is None else e)
        out[band] = float(np.mean(errors))
    return out


@cache
def calibrate_sigma(*, seed: int = 7, gestures: int = 4) -> dict:
    """The sigma (rad) whose human-only floor error best matches :data:`ASSUMED_HUMAN_ERROR_M`
    (least squares on the relative error over the three bands; grid 0.1° steps).

    Returns:
        ``{"sigma_deg", "sigma_rad", "model_error_m": {band: m}, "assumed_error_m": {...}}``.
    """
    best = None
    for tenth in range(2, 80):
        sigma = math.radians(tenth / 10.0)
        errors = _mean_errors(sigma, seed, gestures)
        cost = sum(((errors[b] - t) / t) ** 2 for b, t in ASSUMED_HUMAN_ERROR_M.items())
        if best is None or cost < best[0]:
            best = (cost, sigma, errors)
        elif cost > 4 * best[0]:
            break  # past the minimum: the cost grows monotonically from here
    _, sigma, errors = best
    return {
        "sigma_deg": round(math.degrees(sigma), 2),
        "sigma_rad": sigma,
        "model_error_m": {b: round(e, 3) for b, e in errors.items()},
        "assumed_error_m": dict(ASSUMED_HUMAN_ERROR_M),
    }
