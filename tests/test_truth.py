"""Ground truth: Open3D camera rays against MuJoCo's own depth render, and the class rules."""

from __future__ import annotations

import mujoco
import numpy as np

from sim.sensors.camera import Camera, CameraSpec, intrinsics
from sim.simulator import Simulator
from sim.truth import classes_from_cost, cost_from_attributes, frame_truth
from sim.world.classes import Surface, Traversability


def test_truth_range_agrees_with_mujoco_depth(small_world):
    sim = Simulator(small_world, render_width=1024, render_height=768)
    for _ in range(100):
        sim.step()
    cam = Camera(sim.camera_view(), CameraSpec())
    cam.cull(sim.camera_pose())
    spec = cam.spec
    renderer = mujoco.Renderer(sim.model, spec.native_height, spec.native_width)
    renderer.enable_depth_rendering()
    renderer.update_scene(sim.data, camera=sim.camera_id, scene_option=cam.option)
    depth_mj = renderer.render()
    renderer.close()
    cam.close()
    K = intrinsics(float(sim.model.cam_fovy[sim.camera_id]), spec.native_width, spec.native_height,
                   spec.native_width, spec.native_height)
    truth = frame_truth(small_world, K, sim.camera_pose(), spec.native_width, spec.native_height,
                        sim.body_box())
    valid = np.isfinite(truth.depth_m) & (depth_mj < 0.95 * 1200) & (truth.depth_m < 150)
    assert valid.mean() > 0.3
    rel = np.abs(depth_mj[valid] - truth.depth_m[valid]) / truth.depth_m[valid]
    assert np.median(rel) < 0.01
    sky_truth = truth.surface == Surface.SKY
    assert (depth_mj[sky_truth] > 0.95 * 1200).mean() > 0.95  # where truth sees sky, MuJoCo sees nothing


def test_cost_rules():
    s = np.array([Surface.TRAIL, Surface.TRAIL, Surface.GRASS, Surface.TALL_GRASS, Surface.BUSH,
                  Surface.BUSH, Surface.ROCK, Surface.TREE, Surface.GRASS, Surface.SKY])
    h = np.array([0, 0, 0, 0, 0.5, 1.2, 1.0, 8.0, 0, 0], float)
    slope = np.array([3, 20, 5, 5, 0, 0, 0, 0, 40, 0], float)
    cost = cost_from_attributes(s, h, slope)
    cls = classes_from_cost(cost)
    L, M, H, X = Traversability.LOW, Traversability.MEDIUM, Traversability.HIGH, Traversability.IGNORE
    assert list(cls) == [L, M, M, M, M, H, H, H, H, X]
    assert cost[0] < 1.0 and 4 <= cost[2] <= 6 and cost[5] == 10


def test_truth_frame_shows_trail_grass_and_trees(small_world):
    sim = Simulator(small_world)
    cam = Camera(sim.camera_view())
    frame = cam.render()
    cam.close()
    truth = frame_truth(small_world, frame.K, frame.pose_camera_in_world, 512, 384, sim.body_box())
    top = truth.traversability[:192]
    for c in (Traversability.LOW, Traversability.MEDIUM, Traversability.HIGH):
        assert (top == c).mean() > 0.01, c
    # the trail is straight ahead at the start: the bottom-centre pixel is trail, low cost
    assert truth.surface[-1, 256] == Surface.TRAIL
    assert truth.traversability[-1, 256] == Traversability.LOW


def test_the_body_box_masks_the_pixels_it_covers_wherever_the_vehicle_is(small_world):
    """A box in front of the camera: its pixels read VEHICLE at the box's z-depth, from a cached image that
    holds however the vehicle (camera and box together) is placed in the world."""
    K = np.array([[100.0, 0.0, 64.0], [0.0, 100.0, 48.0], [0.0, 0.0, 1.0]])
    half = np.array([0.5, 0.5, 0.5])
    T_cam_box = np.eye(4)
    T_cam_box[:3, 3] = [0.3, 0.2, 2.0]  # box centre 2 m ahead (z forward), a little right and down
    for yaw in (0.0, 0.7):
        T_world_cam = np.eye(4)
        c, s = np.cos(yaw), np.sin(yaw)
        looking_along_x = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # OpenCV axes
        T_world_cam[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ looking_along_x
        T_world_cam[:3, 3] = [10.0 + yaw, -5.0, 30.0]  # above the ground, nothing else in the way
        truth = frame_truth(small_world, K, T_world_cam, 128, 96, (T_world_cam @ T_cam_box, half))
        mine = truth.surface == Surface.VEHICLE
        u, v = np.meshgrid(np.arange(128) + 0.5, np.arange(96) + 0.5)
        x, y = (u - K[0, 2]) / K[0, 0] * 1.5, (v - K[1, 2]) / K[1, 1] * 1.5  # the box's front face, z = 1.5 m
        inside = (np.abs(x - 0.3) < 0.49) & (np.abs(y - 0.2) < 0.49)
        assert inside.sum() > 100 and mine[inside].all()
        np.testing.assert_allclose(truth.depth_m[inside], 1.5, atol=1e-4)
        assert np.isnan(truth.cost[mine]).all()


def test_truth_cost_is_the_rule_applied_at_each_hit(small_world):
    """The per-face cost lookup (with per-hit rules on faces that straddle an edge) equals the cost rules
    applied to every pixel's own surface, object height and slope."""
    sim = Simulator(small_world)
    for _ in range(50):
        sim.step()
    K = intrinsics(60.0, 256, 192, 256, 192)
    T = sim.camera_pose()
    truth = frame_truth(small_world, K, T, 256, 192, sim.body_box())
    u, v = np.meshgrid(np.arange(256) + 0.5, np.arange(192) + 0.5)
    dirs = np.stack([u.ravel(), v.ravel(), np.ones(u.size)], 1) @ np.linalg.inv(K).T @ T[:3, :3].T
    _, face = small_world.cast(np.broadcast_to(T[:3, 3], dirs.shape), dirs)
    f = np.maximum(face, 0)
    tri = small_world.triangles
    assert tri.mixed[f[face >= 0]].any()  # the frame has edge faces, where the surface is decided per hit
    expect = cost_from_attributes(truth.surface.ravel(), tri.object_height[f], tri.slope_deg[f])
    expect[truth.surface.ravel() == Surface.VEHICLE] = np.nan
    np.testing.assert_array_equal(truth.cost.ravel(), expect)
