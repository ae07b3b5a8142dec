"""The renderer against analytic geometry, and the camera's true keypoints."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drivers.xtion.frame import Intrinsics
from vgpn_bt.sim.camera import SimCamera, default_T_base_camera, project_joints
from vgpn_bt.sim.person import SimPerson
from vgpn_bt.sim.renderer import RenderError, SceneRenderer
from vgpn_bt.sim.shapes import Box

INTRINSICS = Intrinsics.from_fov(width=640, height=480)
HEIGHT = 0.60


def level_camera(x: float = 0.0, y: float = 0.0, z: float = HEIGHT) -> np.ndarray:
    """A level camera at (x, y, z) looking along map +x (optical z = map x, y = -map z)."""
    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    T[:3, 3] = (x, y, z)
    return T


def test_floor_depth_matches_the_analytic_value_for_a_level_camera():
    frame = SceneRenderer().render(level_camera(), INTRINSICS)
    for v in (300, 400, 479):
        expected = HEIGHT * INTRINSICS.fy / (v - INTRINSICS.cy)
        for u in (0, 320, 639):
            assert frame.depth_mm[v, u] == pytest.approx(expected * 1000.0, abs=1.0)
    # The horizon and everything above it never meet the floor: no reading.
    assert np.all(frame.depth_mm[: int(INTRINSICS.cy) + 1] == 0)


def test_floor_depth_for_the_pitched_default_mount_matches_the_ray_floor_intersection():
    T_map_camera = default_T_base_camera()
    frame = SceneRenderer().render(T_map_camera, INTRINSICS)
    u, v = 200, 470
    ray = T_map_camera[:3, :3] @ np.array(
        [(u - INTRINSICS.cx) / INTRINSICS.fx, (v - INTRINSICS.cy) / INTRINSICS.fy, 1.0]
    )
    t = -T_map_camera[2, 3] / ray[2]  # the ray has unit optical z, so t is the depth
    assert frame.depth_mm[v, u] == pytest.approx(t * 1000.0, abs=1.0)


def test_a_box_face_reads_its_distance_and_far_or_near_hits_read_zero():
    near = Box(center=(0.30, 1.0), size=(0.2, 0.2, 2.0))  # 0.2 m in front, left of centre
    wall = Box(center=(3.05, 0.0), size=(0.1, 0.6, 2.0), rgb=(1.0, 0.0, 0.0))
    far = Box(center=(9.05, -2.5), size=(0.1, 2.0, 3.0))
    frame = SceneRenderer(boxes=[wall, far, near]).render(level_camera(), INTRINSICS)
    assert frame.depth_mm[240, 320] == 3000  # the face at x = 3.0
    assert tuple(frame.rgb[240, 320]) != tuple(frame.rgb[100, 100])
    assert frame.rgb[240, 320, 0] > 2 * frame.rgb[240, 320, 1]  # red
    # The far box fills the right of the view at 9 m: beyond 8 m reads 0.
    u_far = int(INTRINSICS.cx + INTRINSICS.fx * 2.5 / 9.0)
    assert frame.depth_mm[200, u_far] == 0
    # The near box is closer than the sensor's minimum range.
    u_near = int(INTRINSICS.cx - INTRINSICS.fx * 1.0 / 0.2)
    assert u_near < 0 or frame.depth_mm[200, max(u_near, 0)] == 0


def test_a_rotated_box_is_hit_at_its_corner():
    box = Box(center=(3.0, 0.0), size=(1.0, 1.0, 2.0), yaw=math.pi / 4)
    frame = SceneRenderer(boxes=[box]).render(level_camera(), INTRINSICS)
    corner = 3.0 - math.sqrt(0.5)
    # Pixel 320 looks half a pixel off the axis, so it meets the 45-degree face a little behind
    # the corner: x = corner + |lateral offset| = corner + x * 0.5 / fx.
    expected = corner / (1.0 - (320 - INTRINSICS.cx) / INTRINSICS.fx)
    assert frame.depth_mm[240, 320] == pytest.approx(expected * 1000.0, abs=0.6)


def test_nearer_surfaces_win_whatever_the_drawing_order():
    front = Box(center=(2.0, 0.0), size=(0.2, 0.4, 2.0))
    back = Box(center=(4.0, 0.0), size=(0.2, 4.0, 2.0))
    for boxes in ([front, back], [back, front]):
        frame = SceneRenderer(boxes=boxes).render(level_camera(), INTRINSICS)
        assert frame.depth_mm[240, 320] == 1900


def test_render_rejects_a_matrix_that_is_not_a_rigid_transform():
    with pytest.raises(RenderError):
        SceneRenderer().render(np.ones((4, 4)), INTRINSICS)


def person_in_front(distance: float = 2.5) -> SimPerson:
    return SimPerson(position=(distance, 0.0), yaw=math.pi)


def test_the_persons_joints_project_onto_the_persons_pixels():
    person = person_in_front()
    T = level_camera(z=1.0)
    frame = SceneRenderer(people=[person]).render(T, INTRINSICS)
    seen = project_joints(person, T, frame)
    assert seen is not None
    for name in ("nose", "neck", "right_eye", "left_wrist", "right_hip", "left_knee"):
        joint = person.joints_map()[name]
        camera = np.linalg.inv(T)[:3, :3] @ joint + np.linalg.inv(T)[:3, 3]
        u, v = INTRINSICS.project(camera)
        assert seen.keypoints[name].u == pytest.approx(u, abs=1e-6)
        depth = frame.depth_mm[int(round(v)), int(round(u))] / 1000.0
        # The pixel shows the body part the joint belongs to: just in front of the joint.
        assert camera[2] - 0.13 <= depth <= camera[2] + 0.01, name
    # The person faces the camera: their right side is on the image's left.
    assert seen.keypoints["right_shoulder"].u < seen.keypoints["left_shoulder"].u


def test_occluded_and_out_of_view_joints_are_left_out():
    person = person_in_front(3.0)
    screen = Box(center=(1.5, 0.0), size=(0.1, 2.0, 0.8))  # hides the legs below 0.8 m
    camera = SimCamera(
        SceneRenderer(boxes=[screen], people=[person]),
        lambda: (0.0, 0.0, 0.0),
    )
    camera.grab()
    (seen,) = camera.true_people()
    assert {"right_eye", "left_eye", "nose", "neck"} <= set(seen.keypoints)
    assert not {"right_knee", "left_knee", "right_ankle", "left_ankle"} & set(seen.keypoints)
    assert seen.score == pytest.approx(len(seen.keypoints) / 18)


def test_a_person_behind_the_camera_is_not_reported():
    camera = SimCamera(SceneRenderer(people=[person_in_front(-2.0)]), lambda: (0.0, 0.0, 0.0))
    assert camera.true_people() == []


def test_the_default_mount_sees_eyes_and_wrists_from_1_5_to_4_m():
    for distance in (1.5, 2.0, 3.0, 4.0):
        person = SimPerson(position=(distance, 0.3), yaw=math.pi)
        person.point_at((distance - 1.0, -1.0))
        camera = SimCamera(SceneRenderer(people=[person]), lambda: (0.0, 0.0, 0.0))
        (seen,) = camera.true_people()
        wanted = {"right_eye", "left_eye", "right_wrist", "left_wrist"}
        assert wanted <= set(seen.keypoints), (distance, wanted - set(seen.keypoints))


def test_the_camera_follows_the_base_pose():
    pose = [0.0, 0.0, 0.0]
    camera = SimCamera(SceneRenderer(), lambda: tuple(pose))
    first = camera.grab()
    pose[:] = [1.0, 2.0, math.pi / 2]
    second = camera.grab()
    assert second.frame_index == first.frame_index + 1
    T = camera.last_T_map_camera
    assert T[:3, 3] == pytest.approx([1.0, 2.0, HEIGHT])
    assert T[:3, 2] @ np.array([0.0, 1.0, 0.0]) == pytest.approx(math.cos(math.radians(15)))


def test_reusing_the_room_between_frames_never_shows_a_stale_view():
    person = person_in_front()
    renderer = SceneRenderer(boxes=[Box(center=(4.0, 1.0), size=(0.5, 0.5, 1.0))],
                             people=[person])
    here, there = level_camera(), level_camera(x=0.5, y=-0.3)
    first = renderer.render(here, INTRINSICS)
    renderer.render(there, INTRINSICS)
    again = renderer.render(here, INTRINSICS)
    assert np.array_equal(first.depth_mm, again.depth_mm)
    assert np.array_equal(first.rgb, again.rgb)
    person.point_at((1.0, -1.5))  # the person moves while the camera stands still
    pointing = renderer.render(here, INTRINSICS)
    fresh = SceneRenderer(boxes=renderer.boxes, people=[person]).render(here, INTRINSICS)
    assert not np.array_equal(pointing.depth_mm, first.depth_mm)
    assert np.array_equal(pointing.depth_mm, fresh.depth_mm)


def test_an_unchanged_scene_gives_equal_but_separate_images():
    renderer = SceneRenderer(people=[person_in_front()])
    first = renderer.render(level_camera(), INTRINSICS, frame_index=1)
    second = renderer.render(level_camera(), INTRINSICS, frame_index=2)
    assert np.array_equal(first.depth_mm, second.depth_mm)
    first.depth_mm[:] = 0  # a consumer scribbling on its frame does not reach the next one
    third = renderer.render(level_camera(), INTRINSICS, frame_index=3)
    assert np.array_equal(third.depth_mm, second.depth_mm)
    assert second.frame_index == 2
