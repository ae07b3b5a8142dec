"""Ray-cast RGB-D rendering of the simulated room: the floor, boxes and the people's capsules.

One ray per pixel of the colour image, cast from the camera's optical centre. Depth is the
camera-z distance (what the Xtion reports, not the range along the ray), in millimetres as
uint16, 0 where nothing was hit or the hit is outside the sensor's range. Each primitive is only
tested against the pixels inside its projected bounding box, so small objects cost little.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from drivers.xtion.frame import Intrinsics, RgbdFrame
from vgpn_bt.sim.person import SimPerson
from vgpn_bt.sim.shapes import Box, Capsule

FLOOR_RGB = ((0.78, 0.74, 0.66), (0.68, 0.64, 0.56))
BACKGROUND_RGB = (0.55, 0.62, 0.70)
_LIGHT = np.array([0.4, 0.3, 1.0]) / np.linalg.norm([0.4, 0.3, 1.0])
_NEAR_M = 0.02
# Corner index pairs of the 12 edges of a box whose corners are listed as in Box.corners().
_BOX_EDGES = np.array(
    [[i, j] for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]
)


class RenderError(ValueError):
    """A camera pose or intrinsics the renderer cannot use."""


@dataclass(frozen=True)
class _Window:
    """A pixel rectangle [v0, v1) x [u0, u1)."""

    v0: int
    v1: int
    u0: int
    u1: int

    @property
    def slices(self) -> tuple[slice, slice]:
        return slice(self.v0, self.v1), slice(self.u0, self.u1)


class SceneRenderer:
    """Renders a static set of boxes plus the (posable) people.

    Args:
        boxes: furniture and walls.
        people: the people; their capsules are read at every render, so a new pointing pose
            shows in the next frame.
        max_depth_m: hits farther than this read 0 in the depth image (the Xtion gives up at
            about 8 m).
        min_depth_m: hits nearer than this read 0 (the Xtion's minimum range).
        floor_tile_m: side of the floor's checkerboard tiles (texture for the colour image).
    """

    def __init__(
        self,
        *,
        boxes: Sequence[Box] = (),
        people: Sequence[SimPerson] = (),
        max_depth_m: float = 8.0,
        min_depth_m: float = 0.5,
        floor_tile_m: float = 0.5,
    ) -> None:
        self.boxes = tuple(boxes)
        self.people = list(people)
        self.max_depth_m = float(max_depth_m)
        self.min_depth_m = float(min_depth_m)
        self.floor_tile_m = float(floor_tile_m)
        self._rays: dict[Intrinsics, np.ndarray] = {}

    def render(
        self,
        T_map_camera: np.ndarray,
        intrinsics: Intrinsics,
        *,
        timestamp_us: int = 0,
        frame_index: int = 0,
    ) -> RgbdFrame:
        """One registered colour + depth pair seen from a camera pose.

        Args:
            T_map_camera: 4x4 pose of the optical frame (x right, y down, z forward) in the map.
            intrinsics: the pinhole model of the image.
            timestamp_us, frame_index: stamped on the frame (colour and depth alike).

        Returns:
            The RgbdFrame.

        Raises:
            RenderError: the pose is not a 4x4 rigid transform.
        """
        T = np.asarray(T_map_camera, dtype=float)
        if T.shape != (4, 4) or not np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-6):
            raise RenderError(f"T_map_camera must be a 4x4 rigid transform, got {T!r}")
        rotation, origin = T[:3, :3], T[:3, 3]
        rays_camera, dd = self._camera_rays(intrinsics)
        h, w = intrinsics.height, intrinsics.width
        rays = (rotation.astype(np.float32) @ rays_camera.reshape(3, -1)).reshape(3, h, w)
        zbuf = np.full((h, w), np.inf, dtype=np.float32)
        colour = np.empty((h, w, 3), dtype=np.uint8)
        colour[:] = _to_rgb8(BACKGROUND_RGB)
        self._draw_floor(origin, rays, zbuf, colour)
        T_camera_map = np.linalg.inv(T)
        for box in self.boxes:
            window = _window(box.corners(), _BOX_EDGES, T_camera_map, intrinsics)
            if window is not None:
                self._draw_box(box, origin, rays, window, zbuf, colour)
        for person in self.people:
            for capsule in person.capsules():
                window = _window(capsule.bounds(), _BOX_EDGES, T_camera_map, intrinsics)
                if window is not None:
                    self._draw_capsule(capsule, origin, rays, dd, window, zbuf, colour)
        valid = (zbuf >= self.min_depth_m) & (zbuf <= self.max_depth_m)
        zbuf[~valid] = 0.0
        zbuf *= 1000.0
        zbuf += 0.5
        depth_mm = zbuf.astype(np.uint16)
        return RgbdFrame(
            rgb=colour,
            depth_mm=depth_mm,
            intrinsics=intrinsics,
            timestamp_us=timestamp_us,
            frame_index=frame_index,
            color_timestamp_us=timestamp_us,
            color_frame_index=frame_index,
        )

    def _camera_rays(self, intrinsics: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
        """Per-pixel ray directions in the optical frame with z = 1, (3, H, W) float32, and
        their squared lengths (H, W) (the same in any frame)."""
        cached = self._rays.get(intrinsics)
        if cached is None:
            v, u = np.mgrid[0 : intrinsics.height, 0 : intrinsics.width].astype(np.float32)
            rays = np.stack(
                (
                    (u - intrinsics.cx) / intrinsics.fx,
                    (v - intrinsics.cy) / intrinsics.fy,
                    np.ones_like(u),
                )
            ).astype(np.float32)
            cached = rays, np.sum(rays * rays, axis=0)
            self._rays[intrinsics] = cached
        return cached

    def _draw_floor(self, origin, rays, zbuf, colour) -> None:
        """The floor plane z = 0 with a checkerboard; lit from above, so one shade per tile."""
        if origin[2] <= 0.0:
            return
        dz = rays[2]
        with np.errstate(divide="ignore"):
            t = -float(origin[2]) / dz
        hit = dz < -1e-6
        x = t * rays[0]
        x += float(origin[0])
        y = t * rays[1]
        y += float(origin[1])
        x /= self.floor_tile_m
        y /= self.floor_tile_m
        parity = (np.floor(x) + np.floor(y)).astype(np.int32) & 1
        shade = 0.3 + 0.7 * float(_LIGHT[2])
        np.copyto(zbuf, t, where=hit)
        for tile in (0, 1):
            colour[hit & (parity == tile)] = _to_rgb8(np.asarray(FLOOR_RGB[tile]) * shade)

    def _draw_box(self, box: Box, origin, rays, window: _Window, zbuf, colour) -> None:
        """Slab test; each visible face gets one flat shade (the camera is outside the box)."""
        rows, cols = window.slices
        dx, dy, dz = rays[0][rows, cols], rays[1][rows, cols], rays[2][rows, cols]
        c, s = math.cos(box.yaw), math.sin(box.yaw)
        half = (box.size[0] / 2.0, box.size[1] / 2.0, box.size[2] / 2.0)
        ox, oy = float(origin[0]) - box.center[0], float(origin[1]) - box.center[1]
        o_local = (c * ox + s * oy, -s * ox + c * oy, float(origin[2]) - box.base_z - half[2])
        d_local = (c * dx + s * dy, -s * dx + c * dy, dz)
        near_axes = []
        t_near = t_far = None
        with np.errstate(divide="ignore", invalid="ignore"):
            for axis in range(3):
                inv = 1.0 / d_local[axis]
                t1 = (-half[axis] - o_local[axis]) * inv
                t2 = (half[axis] - o_local[axis]) * inv
                lo = np.fmin(t1, t2)
                near_axes.append(lo)
                t_near = lo if t_near is None else np.fmax(t_near, lo)
                hi = np.fmax(t1, t2)
                t_far = hi if t_far is None else np.fmin(t_far, hi)
        sub_z = zbuf[rows, cols]
        hit = (t_near <= t_far) & (t_near > _NEAR_M) & (t_near < sub_z)
        if not hit.any():
            return
        # Face normals: the face of each slab that looks toward the camera, in the map frame.
        signs = [1.0 if o >= 0 else -1.0 for o in o_local]
        normals = np.array([[c * signs[0], s * signs[0], 0.0], [-s * signs[1], c * signs[1], 0.0],
                            [0.0, 0.0, signs[2]]])
        to_camera = origin - np.array([box.center[0], box.center[1], box.base_z + half[2]])
        to_camera /= max(float(np.linalg.norm(to_camera)), 1e-9)
        face_rgb = np.asarray(box.rgb) * _shade(normals @ _LIGHT, normals @ to_camera)[:, None]
        np.copyto(sub_z, t_near, where=hit)
        sub_colour = colour[rows, cols]
        remaining = hit
        for axis in range(3):
            face = remaining & (near_axes[axis] == t_near) if axis < 2 else remaining
            sub_colour[face] = _to_rgb8(face_rgb[axis])
            remaining = remaining & ~face

    def _draw_capsule(
        self, capsule: Capsule, origin, rays, dd, window: _Window, zbuf, colour
    ) -> None:
        rows, cols = window.slices
        d = (rays[0][rows, cols], rays[1][rows, cols], rays[2][rows, cols])
        a, b = np.asarray(capsule.a, float), np.asarray(capsule.b, float)
        t = _ray_capsule(origin, d, dd[rows, cols], a, b, capsule.radius)
        sub_z = zbuf[rows, cols]
        hit = (t > _NEAR_M) & (t < sub_z)
        if not hit.any():
            return
        th = t[hit]
        points = np.stack([float(origin[i]) + th * d[i][hit] for i in range(3)], axis=-1)
        ab = b - a
        denom = float(ab @ ab)
        k = np.clip((points - a) @ ab / denom, 0.0, 1.0) if denom > 0 else np.zeros(len(points))
        normals = points - (a + k[:, None] * ab)
        normals /= np.maximum(np.linalg.norm(normals, axis=-1, keepdims=True), 1e-9)
        to_camera = origin - points
        to_camera /= np.maximum(np.linalg.norm(to_camera, axis=-1, keepdims=True), 1e-9)
        shade = _shade(normals @ _LIGHT, np.sum(normals * to_camera, axis=-1))
        sub_z[hit] = th
        colour[rows, cols][hit] = _to_rgb8(np.asarray(capsule.rgb) * shade[:, None])


def _to_rgb8(rgb: np.ndarray | tuple) -> np.ndarray:
    """Colours in [0, 1] as uint8."""
    return np.clip(np.asarray(rgb, dtype=float) * 255.0 + 0.5, 0, 255).astype(np.uint8)


def _shade(light_cos: np.ndarray | float, facing_cos: np.ndarray) -> np.ndarray:
    """Ambient + sun + a headlight, so faces turned toward the camera stay readable."""
    return (
        0.30 + 0.40 * np.maximum(light_cos, 0.0) + 0.30 * np.maximum(facing_cos, 0.0)
    ).astype(np.float32)


def _window(
    corners_map: np.ndarray, edges: np.ndarray, T_camera_map: np.ndarray, intrinsics: Intrinsics
) -> _Window | None:
    """The pixels a convex body inside this box (8 corners, 12 edges) can cover; None if none.

    Perspective maps the part of a convex body in front of the camera to a convex image
    region, so the corners in front plus the points where the box's edges cross the near plane
    bound it.
    """
    points = corners_map @ T_camera_map[:3, :3].T + T_camera_map[:3, 3]
    z = points[:, 2]
    front = z > _NEAR_M
    if not front.any():
        return None
    bounding = [points[front]]
    if not front.all():
        p, q = points[edges[:, 0]], points[edges[:, 1]]
        crossing = (p[:, 2] > _NEAR_M) != (q[:, 2] > _NEAR_M)
        p, q = p[crossing], q[crossing]
        k = (2.0 * _NEAR_M - p[:, 2]) / (q[:, 2] - p[:, 2])  # just in front of the near plane
        bounding.append(p + k[:, None] * (q - p))
    pixels = intrinsics.project(np.concatenate(bounding))
    w, h = intrinsics.width, intrinsics.height
    u0 = int(np.clip(math.floor(pixels[:, 0].min()), 0, w))
    u1 = int(np.clip(math.ceil(pixels[:, 0].max()) + 1, 0, w))
    v0 = int(np.clip(math.floor(pixels[:, 1].min()), 0, h))
    v1 = int(np.clip(math.ceil(pixels[:, 1].max()) + 1, 0, h))
    if u0 >= u1 or v0 >= v1:
        return None
    return _Window(v0, v1, u0, u1)


def _ray_capsule(
    origin: np.ndarray,
    d: tuple[np.ndarray, np.ndarray, np.ndarray],
    dd: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    radius: float,
) -> np.ndarray:
    """Ray parameter of the first hit of rays ``origin + t d`` on a capsule; inf on a miss.

    ``d`` are the ray directions' components (any length, ``dd`` their squared lengths), so t
    is in the rays' own scale (camera-z depth for the renderer's rays). The capsule is the
    union of a finite cylinder and two end spheres, so for an outside origin its first hit is
    the nearest of the three first hits (an end disc lies inside its sphere, which is met
    first there).
    """
    result = np.full(dd.shape, np.inf, dtype=np.float32)
    ba = b - a
    oa = origin - a
    baba = float(ba @ ba)
    if baba > 1e-12:
        bx, by, bz = (float(v) for v in ba)
        bard = d[0] * bx + d[1] * by + d[2] * bz
        rdoa = d[0] * float(oa[0]) + d[1] * float(oa[1]) + d[2] * float(oa[2])
        baoa = float(ba @ oa)
        qa = baba * dd - bard * bard
        qb = baba * rdoa - baoa * bard
        qc = baba * float(oa @ oa) - baoa * baoa - radius * radius * baba
        disc = qb * qb - qa * qc
        with np.errstate(divide="ignore", invalid="ignore"):
            t_body = (-qb - np.sqrt(disc)) / qa
        y = baoa + t_body * bard
        body = (disc >= 0) & (qa > 1e-9) & (y > 0) & (y < baba) & (t_body > 0)
        result[body] = t_body[body]
    for end in (a, b) if baba > 1e-12 else (a,):
        oc = origin - end
        sb = d[0] * float(oc[0]) + d[1] * float(oc[1]) + d[2] * float(oc[2])
        disc = sb * sb - dd * (float(oc @ oc) - radius * radius)
        with np.errstate(invalid="ignore"):
            t_end = (-sb - np.sqrt(disc)) / dd
        sphere = (disc > 0) & (t_end > 0) & (t_end < result)
        result[sphere] = t_end[sphere]
    return result
