"""The simulated Xtion: renders what a camera on the fake base sees, and where the people are.

It offers the camera-like interface every consumer uses (``grab(timeout_s) -> RgbdFrame``,
``intrinsics``) and, for the ``oracle`` pose backend, :meth:`SimCamera.true_people`: the true
COCO-18 keypoints of every person projected into the last grabbed frame, keeping only joints
inside the image and not hidden behind something nearer (checked against the rendered depth).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable

import numpy as np

from drivers.xtion.camera import CameraDisconnected
from drivers.xtion.frame import Intrinsics, RgbdFrame
from vgpn_bt.perception.keypoints import Keypoint, Person
from vgpn_bt.sim.person import SimPerson
from vgpn_bt.sim.renderer import SceneRenderer
from vgpn_bt.world.frames import T_base_camera as mount_transform
from vgpn_bt.world.frames import invert_transform

BasePoseProvider = Callable[[], tuple[float, float, float]]

# A joint lies inside its capsule, behind the surface the depth image shows by up to the
# capsule's radius (0.12 m at most for a 1.9 m person's torso); anything nearer than that
# in front of the joint hides it.
OCCLUSION_MARGIN_M = 0.15


def default_T_base_camera() -> np.ndarray:
    """DESIGN.md §4's mount: 0.60 m above the floor on the centre line, pitched up 15 degrees."""
    return mount_transform(None)


class SimCamera:
    """A camera riding on the simulated base.

    Args:
        renderer: draws the scene (its people are the ones :meth:`true_people` reports).
        base_pose: returns the base's true (x, y, theta) in the map (the fake firmware's pose).
        T_base_camera: the optical frame in the base frame; default :func:`default_T_base_camera`.
        intrinsics: the image model; default the Xtion's 640x480 from its field of view.
        clock: monotonic seconds, stamped (as microseconds) on each frame.
    """

    def __init__(
        self,
        renderer: SceneRenderer,
        base_pose: BasePoseProvider,
        *,
        T_base_camera: np.ndarray | None = None,
        intrinsics: Intrinsics | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.renderer = renderer
        self.base_pose = base_pose
        self.T_base_camera = (
            default_T_base_camera() if T_base_camera is None else np.asarray(T_base_camera, float)
        )
        self.intrinsics = intrinsics or Intrinsics.from_fov(width=640, height=480)
        self._clock = clock
        self._lock = threading.Lock()
        self._frames = 0
        self._last: tuple[RgbdFrame, np.ndarray] | None = None
        self._unplugged_until: float | None = None

    def T_map_camera(self) -> np.ndarray:
        """Where the optical frame is now, from the base's true pose."""
        x, y, theta = self.base_pose()
        c, s = math.cos(theta), math.sin(theta)
        T_map_base = np.array(
            [[c, -s, 0.0, x], [s, c, 0.0, y], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
        )
        return T_map_base @ self.T_base_camera

    def grab(self, timeout_s: float = 1.0) -> RgbdFrame:
        """Render one fresh colour + depth pair from the current pose.

        Args:
            timeout_s: accepted for interface compatibility; rendering never waits on a device.

        Returns:
            The frame (frame_index counts from 1, timestamps from the clock).

        Raises:
            CameraDisconnected: while unplugged (:meth:`disconnect`), as the Xtion's driver
                does when the device went away and could not be reopened.
        """
        with self._lock:
            if self._unplugged_until is not None:
                if self._clock() < self._unplugged_until:
                    raise CameraDisconnected("the simulated camera is unplugged")
                self._unplugged_until = None
            pose = self.T_map_camera()
            self._frames += 1
            frame = self.renderer.render(
                pose,
                self.intrinsics,
                timestamp_us=int(self._clock() * 1e6),
                frame_index=self._frames,
            )
            self._last = (frame, pose)
        return frame

    def disconnect(self, downtime_s: float = 0.5) -> None:
        """Unplug: every grab fails for ``downtime_s`` (on the camera's clock), then the
        camera is back."""
        with self._lock:
            self._unplugged_until = self._clock() + downtime_s

    @property
    def last_frame(self) -> RgbdFrame | None:
        """The most recently grabbed frame, or None."""
        return None if self._last is None else self._last[0]

    @property
    def last_T_map_camera(self) -> np.ndarray | None:
        """The camera pose the last frame was rendered from, or None."""
        return None if self._last is None else self._last[1].copy()

    def true_people(self) -> list[Person]:
        """The people's true keypoints in the last grabbed frame (grabs one if none yet).

        Returns:
            One Person per simulated person with at least one visible joint; each visible
            joint has confidence 1; the score is the fraction of the 18 joints visible.
        """
        with self._lock:
            last = self._last
        if last is None:
            self.grab()
            last = self._last
        frame, pose = last
        people = []
        for person in self.renderer.people:
            seen = project_joints(person, pose, frame)
            if seen is not None:
                people.append(seen)
        return people


def project_joints(
    person: SimPerson,
    T_map_camera: np.ndarray,
    frame: RgbdFrame,
    *,
    occlusion_margin_m: float = OCCLUSION_MARGIN_M,
) -> Person | None:
    """A person's joints as image keypoints, keeping those in view and not occluded.

    Args:
        person: the simulated person.
        T_map_camera: the pose the frame was rendered from.
        frame: its depth decides occlusion (a pixel with no depth reading does not hide).
        occlusion_margin_m: how far in front of a joint the surface may be and still be its own.

    Returns:
        The Person, or None when no joint is visible.
    """
    intrinsics = frame.intrinsics
    joints = person.joints_map()
    names = list(joints)
    points = np.array([joints[n] for n in names])
    camera = points @ invert_transform(T_map_camera)[:3, :3].T + invert_transform(
        T_map_camera
    )[:3, 3]
    keypoints = {}
    for name, p in zip(names, camera, strict=True):
        if p[2] <= 0.05:
            continue
        u, v = intrinsics.project(p)
        col, row = int(round(u)), int(round(v))
        if not (0 <= col < intrinsics.width and 0 <= row < intrinsics.height):
            continue
        depth_m = frame.depth_mm[row, col] / 1000.0
        if depth_m > 0.0 and depth_m < p[2] - occlusion_margin_m:
            continue
        keypoints[name] = Keypoint(u=float(u), v=float(v), confidence=1.0)
    if not keypoints:
        return None
    return Person(keypoints=keypoints, score=len(keypoints) / len(names))
