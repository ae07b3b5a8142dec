"""Sensor noise for the experiments: Xtion-like depth noise on the rendered frames.

The renderer draws exact depth. A structured-light sensor's depth noise grows with the square
of the range: sigma = 1.5 mm * (z / 1 m)^2 (the figure benchmarks/pointing_error.py uses), and
the device reports whole millimetres. Invalid pixels (0) stay invalid.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from drivers.xtion.frame import RgbdFrame

DEPTH_NOISE_MM_AT_1M = 1.5


def noisy_depth(depth_mm: np.ndarray, rng: np.random.Generator, *,
                sigma_mm_at_1m: float = DEPTH_NOISE_MM_AT_1M) -> np.ndarray:
    """``depth_mm`` (uint16, 0 invalid) plus range-squared Gaussian noise, quantised to 1 mm."""
    z_m = depth_mm.astype(np.float64) / 1000.0
    noise = rng.normal(0.0, 1.0, size=depth_mm.shape) * (sigma_mm_at_1m * z_m**2)
    measured = np.rint(depth_mm + noise)
    measured[depth_mm == 0] = 0
    return np.clip(measured, 0, 65535).astype(np.uint16)


class NoisyDepthCamera:
    """A camera whose frames carry :func:`noisy_depth` noise (everything else passes through).

    Args:
        camera: anything with ``grab(timeout_s) -> RgbdFrame`` (the SimCamera).
        seed: noise generator seed.
        sigma_mm_at_1m: noise at 1 m (0: exact depth).
    """

    def __init__(self, camera: Any, *, seed: int, sigma_mm_at_1m: float = DEPTH_NOISE_MM_AT_1M):
        self.camera = camera
        self.sigma_mm_at_1m = sigma_mm_at_1m
        self._rng = np.random.default_rng(seed)

    def grab(self, timeout_s: float = 1.0) -> RgbdFrame:
        frame = self.camera.grab(timeout_s=timeout_s)
        if self.sigma_mm_at_1m <= 0.0:
            return frame
        depth = noisy_depth(frame.depth_mm, self._rng, sigma_mm_at_1m=self.sigma_mm_at_1m)
        return dataclasses.replace(frame, depth_mm=depth)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.camera, name)
