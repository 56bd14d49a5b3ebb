"""The physics loop: a compiled world + ATV in MuJoCo, stepped at a fixed timestep in simulated time.

It exposes the vehicle's state (poses as 4x4 ``T_world_frame``, velocity) and takes commands (path
curvature and a drive/brake effort). Sensors read from it; they never step it.
"""

from __future__ import annotations

import mujoco
import numpy as np

from sim.mjscene import CameraView, build_model, clock
from sim.vehicle.atv import (
    CAMERA,
    CHASSIS,
    DRIVE_ACTUATORS,
    LIDAR_SITE,
    STEER_ACTUATORS,
    WHEELS,
    AtvSpec,
    ackermann,
)
from sim.world.world import World


def pose(rot: np.ndarray, pos: np.ndarray) -> np.ndarray:
    """4x4 homogeneous transform from a 3x3 rotation and a translation."""
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rot, pos
    return T


class Simulator:
    """World + vehicle physics. ``step`` advances one timestep; ``advance`` a span of simulated seconds."""

    def __init__(self, world: World, atv: AtvSpec = AtvSpec(), render_width: int = 1024,
                 render_height: int = 768) -> None:
        self.world, self.atv = world, atv
        self.model, self.scene_index = build_model(world, atv, render_width, render_height)
        self.data = mujoco.MjData(self.model)
        name = mujoco.mj_name2id
        self._chassis = name(self.model, mujoco.mjtObj.mjOBJ_BODY, CHASSIS)
        self._lidar = name(self.model, mujoco.mjtObj.mjOBJ_SITE, LIDAR_SITE)
        self._box = name(self.model, mujoco.mjtObj.mjOBJ_SITE, "body_box")
        self.camera_id = name(self.model, mujoco.mjtObj.mjOBJ_CAMERA, CAMERA)
        self._drive = [name(self.model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in DRIVE_ACTUATORS]
        self._steer = [name(self.model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in STEER_ACTUATORS]
        self._wheels = [name(self.model, mujoco.mjtObj.mjOBJ_BODY, f"wheel_{w}") for w in WHEELS]
        mujoco.mj_forward(self.model, self.data)

    @property
    def dt(self) -> float:
        return float(self.model.opt.timestep)

    @property
    def time(self) -> float:
        """Simulated seconds now, on whole nanoseconds (``sim.mjscene.clock``)."""
        return clock(self.data.time)

    def command(self, curvature: float, effort: float) -> None:
        """Set the path curvature (1/m, + left) and the drive effort in [-1, 1] (negative brakes)."""
        left, right = ackermann(self.atv, curvature)
        self.data.ctrl[self._steer[0]], self.data.ctrl[self._steer[1]] = left, right
        effort = float(np.clip(effort, -1.0, 1.0))
        if effort < 0:  # brake: oppose the wheel's spin rather than drive it backwards
            spins = self.data.qvel[self.model.jnt_dofadr[self.model.actuator_trnid[self._drive, 0]]]
            self.data.ctrl[self._drive] = effort * np.tanh(spins / 2.0)
        else:
            self.data.ctrl[self._drive] = effort

    def reset(self) -> None:
        """The vehicle back at its initial pose, at rest, time 0."""
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)

    def step(self) -> None:
        mujoco.mj_step(self.model, self.data)

    def chassis_pose(self) -> np.ndarray:
        """T_world_chassis (4x4)."""
        return pose(self.data.xmat[self._chassis].reshape(3, 3), self.data.xpos[self._chassis])

    def lidar_pose(self) -> np.ndarray:
        """T_world_lidar (4x4): the LiDAR frame is the chassis frame moved to the sensor (x forward, z up)."""
        return pose(self.data.site_xmat[self._lidar].reshape(3, 3), self.data.site_xpos[self._lidar])

    def lidar_mount(self) -> np.ndarray:
        """T_base_lidar: where the LiDAR sits on the chassis (the extrinsic calibration a log ships with)."""
        return np.linalg.inv(self.chassis_pose()) @ self.lidar_pose()

    def camera_mount(self) -> np.ndarray:
        """T_base_camera: where the camera sits on the chassis, OpenCV axes (the extrinsic a bag ships with)."""
        return np.linalg.inv(self.chassis_pose()) @ self.camera_pose()

    def camera_view(self) -> CameraView:
        """What the front camera renders (this simulator's scene and state)."""
        return CameraView(self.model, self.data, self.camera_id, self.scene_index, self.world.start_sky)

    def camera_pose(self) -> np.ndarray:
        """T_world_camera (4x4) in the OpenCV convention (x right, y down, z forward)."""
        return self.camera_view().pose()

    def body_box(self) -> tuple[np.ndarray, np.ndarray]:
        """T_world_box (4x4) and half-sizes (3,) of the box bounding the vehicle (metres)."""
        T = pose(self.data.site_xmat[self._box].reshape(3, 3), self.data.site_xpos[self._box])
        return T, self.model.site_size[self._box].copy()

    def wheel_centres(self) -> np.ndarray:
        """(4, 3) world positions of the wheel centres (front left, front right, rear left, rear right)."""
        return self.data.xpos[self._wheels].copy()

    def velocity(self) -> np.ndarray:
        """Chassis linear velocity in the world frame (m/s)."""
        return self.data.qvel[:3].copy()

    def speed(self) -> float:
        return float(np.linalg.norm(self.data.qvel[:2]))

    def is_rolled(self) -> bool:
        """Whether the chassis has tipped past 60 degrees from upright."""
        return float(self.data.xmat[self._chassis][8]) < 0.5
