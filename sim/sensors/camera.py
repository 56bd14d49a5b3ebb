"""The forward RGB camera: MuJoCo offscreen rendering at the native 1024x750, resized to 512x384.

Intrinsics follow MuJoCo's vertical field of view with square native pixels and the principal point at the
image centre; pixel (u, v) spans [u, u+1) x [v, v+1), so its centre is at (u+0.5, v+0.5) (Open3D's
``create_rays_pinhole`` convention). The resize scales x and y separately (0.5 and 0.512 by default), and K
with them.

Renderers hold an OpenGL context: ``Camera.close`` frees it, and so does an exit hook for every camera still
open when the interpreter ends (MuJoCo's own ``Renderer.__del__`` would run during module teardown, when its
OSMesa bindings are gone, and print a traceback).
"""

from __future__ import annotations

import atexit
import weakref
from dataclasses import dataclass

import cv2
import mujoco
import numpy as np

from sim.mjscene import EXTENT_M, HIDDEN_GROUP, SUN_LIGHT, VISIBLE_GROUP, CameraView
from sim.sensors.camera_isp import CameraIsp, motion_flow
from sim.sensors.camera_light import SceneLight
from sim.sensors.camera_profile import DEFAULT_PROFILE, load_profile
from sim.sensors.measurements import CameraFrame
from sim.world.biome import SkySpec
from sim.world.limits import MAX_MATERIALS, WorldSizeError


@dataclass(frozen=True)
class CameraSpec:
    """Native render size, output size, and the culling distance for terrain tiles (metres)."""

    native_width: int = 1024
    native_height: int = 750
    width: int = 512
    height: int = 384
    draw_distance_m: float = 260.0
    haze: bool = True
    profile: str = DEFAULT_PROFILE
    """The camera profile (``sim/cameras``: a bundled name or a YAML path): shade and what the camera does."""

    @classmethod
    def for_output(cls, width: int, height: int, profile: str = DEFAULT_PROFILE) -> CameraSpec:
        """An output of ``width`` x ``height`` pixels rendered at twice its width and the default 1024x750
        aspect (as 1024x750 -> 512x384), the supersampling every drive uses."""
        return cls(native_width=2 * width, native_height=round(height * 750 / 384), width=width, height=height,
                   profile=profile)


def intrinsics(fovy_deg: float, native_w: int, native_h: int, out_w: int, out_h: int) -> np.ndarray:
    """K of the resized image for a native render with vertical field of view ``fovy_deg``."""
    f = (native_h / 2) / np.tan(np.radians(fovy_deg) / 2)
    sx, sy = out_w / native_w, out_h / native_h
    return np.array([[f * sx, 0, native_w / 2 * sx], [0, f * sy, native_h / 2 * sy], [0, 0, 1.0]])


SUN_BACK_M = 500.0
"""How far back along the sun's direction its light sits from the shadow map's centre (the map's depth range is
the camera's, 0.05-1200 m)."""

_OPEN_CAMERAS: weakref.WeakSet[Camera] = weakref.WeakSet()
"""Cameras whose renderer is not closed yet, closed at exit (weak: a dropped camera frees itself)."""
_exit_hook_registered = False


def _close_open_cameras() -> None:
    """Free every renderer still open while the GL bindings it needs are alive (atexit runs before teardown)."""
    for camera in list(_OPEN_CAMERAS):
        camera.close()


def _track(camera: Camera) -> None:
    """Close ``camera`` at exit unless closed before. The hook is registered after the first renderer exists,
    so it runs before any exit hook of the GL backend that renderer started (EGL terminates its display)."""
    global _exit_hook_registered
    if not _exit_hook_registered:
        atexit.register(_close_open_cameras)
        _exit_hook_registered = True
    _OPEN_CAMERAS.add(camera)


class Camera:
    """Renders the vehicle's front camera; only terrain tiles near and ahead of it are drawn."""

    def __init__(self, view: CameraView, spec: CameraSpec = CameraSpec()) -> None:
        self.view, self.spec = view, spec
        model = view.model
        if model.nmat > MAX_MATERIALS:  # MuJoCo would abort the process making the context
            raise WorldSizeError(f"the world has {model.nmat} materials, more than MuJoCo's renderer takes "
                                 f"({MAX_MATERIALS}): shorten the route")
        self.profile = load_profile(spec.profile)
        self._sun = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_LIGHT, SUN_LIGHT)
        shadows = self.profile.shadows
        if shadows is not None:  # the context sizes its shadow map and frustum when it is made
            model.vis.quality.shadowsize = shadows.map_px
            model.vis.map.shadowclip = shadows.half_m / EXTENT_M
            model.light_castshadow[self._sun] = 1
        self.renderer = mujoco.Renderer(model, spec.native_height, spec.native_width)
        _track(self)
        self.option = mujoco.MjvOption()
        self.option.geomgroup[HIDDEN_GROUP] = 0
        self.option.geomgroup[3] = 0
        self.K = intrinsics(float(model.cam_fovy[view.camera_id]), spec.native_width, spec.native_height,
                            spec.width, spec.height)
        self.light = SceneLight(model, view.data, self.renderer)
        self.sky = view.sky
        """The sky the scene renders under now (None: as compiled, unknown)."""
        self.isp: CameraIsp | None = None
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        """Start the camera's processing afresh (exposure, white balance, the drive's colour cast) drawing
        from ``rng``."""
        self.isp = CameraIsp(self.profile, rng) if self.profile.processes else None

    def set_sky(self, sky: SkySpec) -> None:
        """Render under ``sky`` (sun, ambient light, sky gradient, haze) from the next frame on."""
        if sky != self.sky:
            self.light.apply(sky)
            self.sky = sky

    def cull(self, pose_camera: np.ndarray) -> None:
        """Show tiles within the draw distance whose centre is not behind the camera."""
        idx = self.view.tiles
        rel = idx.tile_centres - pose_camera[:2, 3]
        fwd = pose_camera[:2, 2] / max(np.linalg.norm(pose_camera[:2, 2]), 1e-9)
        ahead = rel @ fwd
        dist = np.linalg.norm(rel, axis=1)
        show = (dist < self.spec.draw_distance_m) & ((ahead > -20.0) | (dist < 30.0))
        groups = self.view.model.geom_group
        for ids, visible in zip(idx.tile_geoms, show, strict=True):
            groups[ids] = VISIBLE_GROUP if visible else HIDDEN_GROUP

    def render(self) -> CameraFrame:
        """Render, resize, process and stamp the current view."""
        T = self.view.pose()
        self.cull(T)
        if self.profile.shadows is not None:
            self._follow_with_the_sun(T)
        self.renderer.update_scene(self.view.data, camera=self.view.camera_id, scene_option=self.option)
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_FOG] = self.spec.haze
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self.profile.shadows is not None
        blur = self.isp is not None and self.profile.shutter_s > 0
        native, depth = self._draw(depth=blur)
        img = cv2.resize(native, (self.spec.width, self.spec.height), interpolation=cv2.INTER_AREA)
        if self.isp is not None:
            flow = self._flow(depth) if blur else None
            img = self.isp.process(img, self.view.time, flow)
        return CameraFrame(self.view.time, img, self.K.copy(), T)

    def _follow_with_the_sun(self, T: np.ndarray) -> None:
        """Centre the sun's shadow map ``ahead_m`` in front of the camera: a directional light's map is a square
        around its position, so the light is put there, far back along its direction."""
        fwd = T[:3, 2].copy()
        fwd[2] = 0.0
        fwd /= max(float(np.linalg.norm(fwd)), 1e-9)
        centre = T[:3, 3] + fwd * self.profile.shadows.ahead_m
        pos = centre - self.view.model.light_dir[self._sun] * SUN_BACK_M
        self.view.model.light_pos[self._sun] = pos
        self.view.data.light_xpos[self._sun] = pos

    def _draw(self, depth: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """The native RGB render and, when asked, its z-depth (m) from the same draw."""
        r = self.renderer
        if not depth:
            return r.render(), None
        r._gl_context.make_current()
        rgb = np.empty((r.height, r.width, 3), np.uint8)
        z = np.empty((r.height, r.width), np.float32)
        mujoco.mjr_render(r._rect, r._scene, r._mjr_context)
        mujoco.mjr_readPixels(rgb, z, r._rect, r._mjr_context)
        return np.flipud(rgb), np.flipud(self._metric_depth(z))

    def _metric_depth(self, z: np.ndarray) -> np.ndarray:
        """MuJoCo's reversed-z depth buffer in metres along the view axis (MuJoCo's own conversion)."""
        m = self.view.model
        near, far = np.float32(m.vis.map.znear * m.stat.extent), np.float32(m.vis.map.zfar * m.stat.extent)
        c = np.float32(-0.5) * (-(far + near) / (far - near)) - np.float32(0.5)
        d = np.float32(-0.5) * (-(np.float32(2) * far * near) / (far - near))
        return (d / (z.astype(np.float64) + c)).astype(np.float32)

    def _flow(self, depth_native: np.ndarray) -> np.ndarray:
        """Image motion over the shutter at the output size, from the camera's velocity and the depth."""
        depth = cv2.resize(depth_native, (self.spec.width, self.spec.height), interpolation=cv2.INTER_NEAREST)
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(self.view.model, self.view.data, mujoco.mjtObj.mjOBJ_CAMERA, self.view.camera_id,
                                 vel, 1)
        to_cv = np.array([1.0, -1.0, -1.0])  # MuJoCo's camera axes (x right, y up, z back) to OpenCV's
        return motion_flow(depth, self.K, vel[3:] * to_cv, vel[:3] * to_cv, self.profile.shutter_s)

    def close(self) -> None:
        """Free the renderer's GL context; closing twice is harmless."""
        self.renderer.close()
        _OPEN_CAMERAS.discard(self)
