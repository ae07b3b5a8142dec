"""Ray-cast RGB-D rendering of the simulated room: the floor, boxes and the people's capsules.

One ray per pixel of the colour image, from the camera's optical centre. Depth is the camera-z
distance (what the Xtion reports, not the range along the ray), in millimetres as uint16, 0
where nothing was hit or the hit is outside the sensor's range.

Everything is computed in the optical frame, where a pixel's ray is ``t (X, Y, 1)`` with
``X = (u - cx) / fx``, ``Y = (v - cy) / fy`` and ``t`` is the depth itself:

* the floor and each visible box face are planes ``n . p = c``, so ``depth = c / (n . r)``;
  a face's pixels are the projection of its (near-plane clipped) quadrilateral, filled by
  OpenCV (whose fill includes edge pixels, so a box's silhouette may be one pixel wider than
  an exact ray cast would make it);
* capsules are solved as quadratics inside the image rectangle that bounds them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import cv2
import numpy as np

from drivers.xtion.frame import Intrinsics, RgbdFrame
from vgpn_bt.sim.person import SimPerson
from vgpn_bt.sim.shapes import Box, Capsule

FLOOR_RGB = ((0.78, 0.74, 0.66), (0.68, 0.64, 0.56))
BACKGROUND_RGB = (0.55, 0.62, 0.70)
_LIGHT = np.array([0.4, 0.3, 1.0]) / np.linalg.norm([0.4, 0.3, 1.0])
_NEAR_M = 0.02
_SUBPIXEL_BITS = 4  # fixed-point precision of the polygon fill
# Corner index pairs of the 12 edges of a box whose corners are listed as in Box.corners().
_BOX_EDGES = np.array(
    [[i, j] for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]
)


class RenderError(ValueError):
    """A camera pose the renderer cannot use."""


class SceneRenderer:
    """Renders a static set of boxes plus the (posable) people.

    Args:
        boxes: furniture and walls (fixed: the floor and boxes seen from an unchanged camera
            pose are drawn once and reused).
        people: the people; their capsules are read at every render, so a new pointing pose
            shows in the next frame (an unchanged camera and unchanged bodies give the last
            images again, copied).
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
        self._rays: dict[Intrinsics, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._static: tuple[tuple, np.ndarray, np.ndarray] | None = None
        self._last: tuple[tuple, np.ndarray, np.ndarray] | None = None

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
        view = _View(T, intrinsics, *self._camera_rays(intrinsics))
        bodies = tuple(tuple(person.capsules()) for person in self.people)
        key = (view.intrinsics, T.tobytes(), bodies)
        if self._last is None or self._last[0] != key:
            zbuf, colour = self._static_layer(view)
            for body in bodies:
                for capsule in body:
                    self._draw_capsule(capsule, view, zbuf, colour)
            valid = (zbuf >= self.min_depth_m) & (zbuf <= self.max_depth_m)
            zbuf[~valid] = 0.0
            zbuf *= 1000.0
            zbuf += 0.5
            self._last = (key, colour, zbuf.astype(np.uint16))
        return RgbdFrame(
            rgb=self._last[1].copy(),
            depth_mm=self._last[2].copy(),
            intrinsics=intrinsics,
            timestamp_us=timestamp_us,
            frame_index=frame_index,
            color_timestamp_us=timestamp_us,
            color_frame_index=frame_index,
        )

    def _static_layer(self, view: _View) -> tuple[np.ndarray, np.ndarray]:
        """Depth and colour of the floor and the boxes (copies), reused while the camera stays
        where it was: a robot waiting for a command sees the same room every frame."""
        key = (view.intrinsics, view.T.tobytes())
        if self._static is None or self._static[0] != key:
            h, w = view.intrinsics.height, view.intrinsics.width
            zbuf = np.full((h, w), np.inf, dtype=np.float32)
            colour = np.empty((h, w, 3), dtype=np.uint8)
            colour[:] = _to_rgb8(BACKGROUND_RGB)
            self._draw_floor(view, zbuf, colour)
            for box in self.boxes:
                self._draw_box(box, view, zbuf, colour)
            self._static = (key, zbuf, colour)
        return self._static[1].copy(), self._static[2].copy()

    def _camera_rays(self, intrinsics: Intrinsics) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-pixel X, Y of the rays (X, Y, 1) and their squared lengths, (H, W) float32."""
        cached = self._rays.get(intrinsics)
        if cached is None:
            v, u = np.mgrid[0 : intrinsics.height, 0 : intrinsics.width].astype(np.float32)
            x = ((u - intrinsics.cx) / intrinsics.fx).astype(np.float32)
            y = ((v - intrinsics.cy) / intrinsics.fy).astype(np.float32)
            cached = x, y, (x * x + y * y + 1.0).astype(np.float32)
            self._rays[intrinsics] = cached
        return cached

    def _draw_floor(self, view: _View, zbuf, colour) -> None:
        """The plane z = 0 with a checkerboard; lit from above, so one shade per tile."""
        height = float(view.origin[2])
        if height <= 0.0:
            return
        up = view.R[2]  # the map's z axis: p_map.z = up . p_camera + height
        denom = view.dot(up)
        hit = denom < -1e-6
        with np.errstate(divide="ignore"):
            t = (-height / denom).astype(np.float32)
        x = view.dot(view.R[0])
        x *= t
        x += float(view.origin[0])
        y = view.dot(view.R[1])
        y *= t
        y += float(view.origin[1])
        tiles = np.floor(x / self.floor_tile_m) + np.floor(y / self.floor_tile_m)
        odd = (tiles.astype(np.int32) & 1).astype(bool)
        shade = 0.3 + 0.7 * float(_LIGHT[2])
        np.copyto(zbuf, t, where=hit)
        colour[hit & ~odd] = _to_rgb8(np.asarray(FLOOR_RGB[0]) * shade)
        colour[hit & odd] = _to_rgb8(np.asarray(FLOOR_RGB[1]) * shade)

    def _draw_box(self, box: Box, view: _View, zbuf, colour) -> None:
        """The faces turned toward the camera, as filled polygons with plane depth.

        Filled polygons share their edge pixels, where a neighbour face's plane extends in front
        of the box; for a convex body seen from outside the visible face is the *farthest* of
        the front-face planes, so faces are combined by maximum before the depth test.
        """
        c, s = math.cos(box.yaw), math.sin(box.yaw)
        half = np.array([box.size[0] / 2.0, box.size[1] / 2.0, box.size[2] / 2.0])
        centre = np.array([box.center[0], box.center[1], box.base_z + half[2]])
        axes = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # rows: the box's axes
        local_origin = axes @ (view.origin - centre)
        corners = box.corners()
        corner_local = (corners - centre) @ axes.T
        faces = []
        for axis in range(3):
            if abs(local_origin[axis]) <= half[axis]:
                continue  # the camera is between this pair of faces: neither faces it
            sign = 1.0 if local_origin[axis] > 0 else -1.0
            on_face = np.isclose(corner_local[:, axis], sign * half[axis])
            loop = corners[on_face][[0, 1, 3, 2]]  # corner order -> a loop round the face
            normal = sign * axes[axis]
            face = self._face_depth(loop, normal, view)
            if face is not None:
                rgb = np.asarray(box.rgb) * _shade(
                    float(normal @ _LIGHT), float(normal @ _unit(view.origin - centre))
                )
                faces.append((*face, _to_rgb8(rgb)))
        if not faces:
            return
        v0 = min(f[0] for f in faces)
        v1 = max(f[1] for f in faces)
        u0 = min(f[2] for f in faces)
        u1 = max(f[3] for f in faces)
        depth = np.full((v1 - v0, u1 - u0), -np.inf, dtype=np.float32)
        which = np.full(depth.shape, -1, dtype=np.int8)
        for index, (fv0, fv1, fu0, fu1, mask, t, _) in enumerate(faces):
            sub = depth[fv0 - v0 : fv1 - v0, fu0 - u0 : fu1 - u0]
            farther = mask & (t > sub)
            np.copyto(sub, t, where=farther)
            which[fv0 - v0 : fv1 - v0, fu0 - u0 : fu1 - u0][farther] = index
        rows, cols = slice(v0, v1), slice(u0, u1)
        sub_z = zbuf[rows, cols]
        hit = (which >= 0) & (depth < sub_z) & (depth > _NEAR_M)
        np.copyto(sub_z, depth, where=hit)
        sub_colour = colour[rows, cols]
        for index, face in enumerate(faces):
            sub_colour[hit & (which == index)] = face[-1]

    def _face_depth(self, face_map, normal_map, view: _View):
        """A face's pixels and their plane depth: (v0, v1, u0, u1, mask, depth) or None."""
        polygon = _clip_near(view.to_camera(face_map))
        if polygon is None:
            return None
        pixels = view.intrinsics.project(polygon)
        w, h = view.intrinsics.width, view.intrinsics.height
        u0 = int(np.clip(math.floor(pixels[:, 0].min()), 0, w))
        u1 = int(np.clip(math.ceil(pixels[:, 0].max()) + 1, 0, w))
        v0 = int(np.clip(math.floor(pixels[:, 1].min()), 0, h))
        v1 = int(np.clip(math.ceil(pixels[:, 1].max()) + 1, 0, h))
        if u0 >= u1 or v0 >= v1:
            return None
        mask = np.zeros((v1 - v0, u1 - u0), dtype=np.uint8)
        # Keep the fixed-point coordinates well inside int32 for faces reaching the near plane.
        limit = 2**30 >> _SUBPIXEL_BITS
        local = np.clip(pixels - (u0, v0), -limit, limit) * (1 << _SUBPIXEL_BITS)
        cv2.fillConvexPoly(mask, np.rint(local).astype(np.int32), 1, cv2.LINE_8, _SUBPIXEL_BITS)
        normal = view.R.T @ normal_map  # in the optical frame
        offset = float(normal @ polygon[0])  # the plane: normal . p = offset
        with np.errstate(divide="ignore", invalid="ignore"):
            t = offset / view.dot(normal, slice(v0, v1), slice(u0, u1))
        return v0, v1, u0, u1, mask.view(bool), t

    def _draw_capsule(self, capsule: Capsule, view: _View, zbuf, colour) -> None:
        window = _window(view.to_camera(capsule.bounds()), view.intrinsics)
        if window is None:
            return
        rows, cols = window
        a = view.to_camera(np.asarray(capsule.a, float)[None])[0]
        b = view.to_camera(np.asarray(capsule.b, float)[None])[0]
        x, y, dd = view.x[rows, cols], view.y[rows, cols], view.dd[rows, cols]
        t = _ray_capsule(x, y, dd, a, b, capsule.radius)
        sub_z = zbuf[rows, cols]
        hit = (t > _NEAR_M) & (t < sub_z)
        if not hit.any():
            return
        th = t[hit]
        points = np.stack((x[hit] * th, y[hit] * th, th), axis=-1)  # optical frame
        ab = b - a
        k = np.clip((points - a) @ ab / max(float(ab @ ab), 1e-12), 0.0, 1.0)
        normals = points - (a + k[:, None] * ab)
        normals /= np.maximum(np.linalg.norm(normals, axis=-1, keepdims=True), 1e-9)
        facing = -np.sum(normals * points, axis=-1) / np.linalg.norm(points, axis=-1)
        shade = _shade(normals @ (view.R.T @ _LIGHT), facing)
        sub_z[hit] = th
        colour[rows, cols][hit] = _to_rgb8(np.asarray(capsule.rgb) * shade[:, None])


class _View:
    """A camera pose with the image's static rays: frame changes and per-pixel dot products."""

    def __init__(self, T_map_camera, intrinsics, x, y, dd) -> None:
        self.T = T_map_camera
        self.R = T_map_camera[:3, :3]
        self.origin = T_map_camera[:3, 3]
        self.intrinsics = intrinsics
        self.x, self.y, self.dd = x, y, dd

    def to_camera(self, points_map: np.ndarray) -> np.ndarray:
        """Map points (N, 3) in the optical frame."""
        return (points_map - self.origin) @ self.R

    def dot(self, vector_camera, rows=slice(None), cols=slice(None)) -> np.ndarray:
        """``vector . (X, Y, 1)`` for the pixels in [rows, cols], float32."""
        out = self.x[rows, cols] * np.float32(vector_camera[0])
        out += self.y[rows, cols] * np.float32(vector_camera[1])
        out += np.float32(vector_camera[2])
        return out


def _unit(v: np.ndarray) -> np.ndarray:
    return v / max(float(np.linalg.norm(v)), 1e-12)


def _to_rgb8(rgb: np.ndarray | tuple) -> np.ndarray:
    """Colours in [0, 1] as uint8."""
    return np.clip(np.asarray(rgb, dtype=float) * 255.0 + 0.5, 0, 255).astype(np.uint8)


def _shade(light_cos, facing_cos):
    """Ambient + sun + a headlight, so faces turned toward the camera stay readable."""
    return 0.30 + 0.40 * np.maximum(light_cos, 0.0) + 0.30 * np.maximum(facing_cos, 0.0)


def _clip_near(polygon: np.ndarray) -> np.ndarray | None:
    """A convex polygon (N, 3) in the optical frame, cut to the part in front of the near
    plane; None if nothing is left."""
    out = []
    count = len(polygon)
    for i in range(count):
        p, q = polygon[i], polygon[(i + 1) % count]
        p_in, q_in = p[2] > _NEAR_M, q[2] > _NEAR_M
        if p_in:
            out.append(p)
        if p_in != q_in:
            k = (_NEAR_M - p[2]) / (q[2] - p[2])
            crossing = p + k * (q - p)
            crossing[2] = _NEAR_M * (1.0 + 1e-6)
            out.append(crossing)
    return np.array(out) if len(out) >= 3 else None


def _window(corners_camera: np.ndarray, intrinsics: Intrinsics):
    """The pixel rectangle (rows, cols slices) a convex body inside these box corners (8, 3)
    can cover, or None.

    Perspective maps the part of a convex body in front of the camera to a convex image
    region, so the corners in front plus the points where the box's edges cross the near plane
    bound it.
    """
    z = corners_camera[:, 2]
    front = z > _NEAR_M
    if not front.any():
        return None
    bounding = [corners_camera[front]]
    if not front.all():
        p, q = corners_camera[_BOX_EDGES[:, 0]], corners_camera[_BOX_EDGES[:, 1]]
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
    return slice(v0, v1), slice(u0, u1)


def _ray_capsule(
    x: np.ndarray, y: np.ndarray, dd: np.ndarray, a: np.ndarray, b: np.ndarray, radius: float
) -> np.ndarray:
    """Depth of the first hit of the rays ``t (x, y, 1)`` from the origin on a capsule (ends a,
    b in the optical frame); inf on a miss.

    The capsule is the union of a finite cylinder and two end spheres, so for an outside
    origin its first hit is the nearest of the three first hits (an end disc lies inside its
    sphere, which is met first there).
    """
    result = np.full(dd.shape, np.inf, dtype=np.float32)
    ba = b - a
    oa = -a
    baba = float(ba @ ba)
    if baba > 1e-12:
        bard = x * float(ba[0]) + y * float(ba[1]) + float(ba[2])
        rdoa = x * float(oa[0]) + y * float(oa[1]) + float(oa[2])
        baoa = float(ba @ oa)
        qa = baba * dd - bard * bard
        qb = baba * rdoa - baoa * bard
        qc = baba * float(oa @ oa) - baoa * baoa - radius * radius * baba
        disc = qb * qb - qa * qc
        with np.errstate(divide="ignore", invalid="ignore"):
            t_body = (-qb - np.sqrt(disc)) / qa
        along = baoa + t_body * bard
        body = (disc >= 0) & (qa > 1e-9) & (along > 0) & (along < baba) & (t_body > 0)
        result[body] = t_body[body]
    for end in (a, b) if baba > 1e-12 else (a,):
        sb = -(x * float(end[0]) + y * float(end[1]) + float(end[2]))
        disc = sb * sb - dd * (float(end @ end) - radius * radius)
        with np.errstate(invalid="ignore"):
            t_end = (-sb - np.sqrt(disc)) / dd
        sphere = (disc > 0) & (t_end > 0) & (t_end < result)
        result[sphere] = t_end[sphere]
    return result
