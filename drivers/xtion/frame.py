"""The RGB-D frame type shared by the camera, the .oni player and the simulator's renderer."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

XTION_HFOV_RAD = 1.0226
XTION_VFOV_RAD = 0.79662


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of the colour image that depth is registered to (pixels).

    Args:
        fx, fy: focal lengths.
        cx, cy: principal point.
        width, height: image size.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    @classmethod
    def from_fov(cls, *, width: int, height: int, vfov_rad: float = XTION_VFOV_RAD) -> Intrinsics:
        """Uncalibrated intrinsics the way openni2_camera derives them (reference §12).

        f = height / (2 tan(VFOV / 2)) for both axes, cx = width/2 - 0.5, cy = height/2 - 0.5.
        """
        f = height / (2.0 * math.tan(vfov_rad / 2.0))
        return cls(
            fx=f, fy=f, cx=width / 2.0 - 0.5, cy=height / 2.0 - 0.5, width=width, height=height
        )

    def deproject(
        self, u: np.ndarray | float, v: np.ndarray | float, z_m: np.ndarray | float
    ) -> np.ndarray:
        """Pixels and depths (m) to camera-optical points (x right, y down, z forward), (..., 3)."""
        u, v, z = np.asarray(u, float), np.asarray(v, float), np.asarray(z_m, float)
        return np.stack(((u - self.cx) * z / self.fx, (v - self.cy) * z / self.fy, z), axis=-1)

    def project(self, points_camera: np.ndarray) -> np.ndarray:
        """Camera-optical points (..., 3) to pixels (..., 2). Points must have z > 0."""
        p = np.asarray(points_camera, float)
        return np.stack(
            (self.fx * p[..., 0] / p[..., 2] + self.cx, self.fy * p[..., 1] / p[..., 2] + self.cy),
            axis=-1,
        )


@dataclass(frozen=True, eq=False)
class RgbdFrame:
    """One colour image and the depth image registered to it.

    Args:
        rgb: H×W×3 uint8.
        depth_mm: H×W uint16 millimetres, 0 = invalid.
        intrinsics: of the colour image (depth shares them once registered).
        timestamp_us: device timestamp of the depth frame, microseconds.
        frame_index: the depth frame's number (1-based in recordings).
        color_timestamp_us, color_frame_index: the same for the colour frame.
    """

    rgb: np.ndarray
    depth_mm: np.ndarray
    intrinsics: Intrinsics
    timestamp_us: int = 0
    frame_index: int = 0
    color_timestamp_us: int = 0
    color_frame_index: int = 0

    def __post_init__(self) -> None:
        h, w = self.intrinsics.height, self.intrinsics.width
        if self.rgb.shape != (h, w, 3) or self.rgb.dtype != np.uint8:
            raise ValueError(f"rgb must be {h}x{w}x3 uint8, got {self.rgb.shape} {self.rgb.dtype}")
        if self.depth_mm.shape != (h, w) or self.depth_mm.dtype != np.uint16:
            raise ValueError(
                f"depth_mm must be {h}x{w} uint16, got {self.depth_mm.shape} {self.depth_mm.dtype}"
            )

    def point_cloud(self) -> np.ndarray:
        """All valid depth pixels as camera-optical points in metres, shape (N, 3)."""
        v, u = np.nonzero(self.depth_mm)
        return self.intrinsics.deproject(u, v, self.depth_mm[v, u] / 1000.0)

    def colored_point_cloud(self) -> tuple[np.ndarray, np.ndarray]:
        """Valid depth pixels as points (N, 3) in metres and their colours (N, 3) uint8."""
        v, u = np.nonzero(self.depth_mm)
        return self.intrinsics.deproject(u, v, self.depth_mm[v, u] / 1000.0), self.rgb[v, u]

    def deproject_pixel(self, u: float, v: float) -> np.ndarray | None:
        """The camera-optical point (3,) in metres seen at pixel (u, v), or None without depth.

        The depth is read at the nearest pixel; (u, v) may be sub-pixel (keypoints are).

        Raises:
            ValueError: (u, v) outside the image.
        """
        col, row = int(round(u)), int(round(v))
        width, height = self.intrinsics.width, self.intrinsics.height
        if not (0 <= col < width and 0 <= row < height):
            raise ValueError(f"pixel ({u}, {v}) outside the {width}x{height} image")
        depth = int(self.depth_mm[row, col])
        if depth == 0:
            return None
        return self.intrinsics.deproject(u, v, depth / 1000.0)
