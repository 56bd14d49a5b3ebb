"""The ATV: an MJCF model after the paper's Polaris RZR (wheelbase 2.4 m, track 1.5 m, about 700 kg).

A free-floating chassis carries four wheel assemblies, each on a sprung, damped slide joint (suspension);
the front two steer on hinges driven by position servos; all four wheels are driven by torque motors (4WD).
Wheels collide with the terrain as spheres, the most robust primitive against heightfields. Every MJCF
name lives in this module.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class AtvSpec:
    """Geometry and dynamics of the vehicle (metres, kilograms, newtons, seconds)."""

    wheelbase_m: float = 2.4
    track_m: float = 1.5
    wheel_radius_m: float = 0.36
    chassis_mass_kg: float = 600.0
    wheel_mass_kg: float = 25.0
    ride_height_m: float = 0.75
    """Chassis centre above the ground at rest."""
    spring_n_per_m: float = 24000.0
    damper_ns_per_m: float = 2400.0
    suspension_travel_m: float = 0.18
    max_wheel_torque_nm: float = 550.0
    max_steer_rad: float = 0.6
    steer_kp: float = 4000.0
    camera_height_m: float = 1.8
    camera_forward_m: float = 0.6
    camera_pitch_deg: float = 8.0
    """Downward tilt of the camera's optical axis."""
    camera_fovy_deg: float = 50.0
    lidar_height_m: float = 2.05
    lidar_forward_m: float = 0.2
    body_box_m: tuple[float, float, float] = (2.9, 1.6, 1.1)
    """Length, width, height of the box that bounds the vehicle (self-hits of LiDAR and camera rays)."""

    @property
    def total_mass_kg(self) -> float:
        return self.chassis_mass_kg + 4 * self.wheel_mass_kg


WHEELS = ("fl", "fr", "rl", "rr")
CHASSIS = "chassis"
CAMERA = "front_camera"
LIDAR_SITE = "lidar"
STEER_ACTUATORS = ("steer_fl", "steer_fr")
DRIVE_ACTUATORS = tuple(f"drive_{w}" for w in WHEELS)
VEHICLE_GROUP = 1
"""Geom group of the vehicle's visual geoms."""
COLLISION_GROUP = 3
"""Geom group of collision-only geoms (never drawn)."""


def _wheel_xml(spec: AtvSpec, name: str) -> str:
    front = name[0] == "f"
    x = spec.wheelbase_m / 2 if front else -spec.wheelbase_m / 2
    y = spec.track_m / 2 if name[1] == "l" else -spec.track_m / 2
    z = spec.wheel_radius_m - spec.ride_height_m
    r = spec.wheel_radius_m
    sag = spec.total_mass_kg * 9.81 / 4 / spec.spring_n_per_m
    travel = spec.suspension_travel_m
    steer = (f'<joint name="steer_{name}" type="hinge" axis="0 0 1" range="-{spec.max_steer_rad} '
             f'{spec.max_steer_rad}" damping="60" armature="2"/>') if front else ""
    return f"""
      <body name="susp_{name}" pos="{x} {y} {z + sag}">
        <joint name="susp_{name}" type="slide" axis="0 0 1" stiffness="{spec.spring_n_per_m}"
               springref="{sag}" damping="{spec.damper_ns_per_m}" range="{-travel} {travel}" limited="true"
               armature="5"/>
        <geom type="box" size="0.06 0.06 0.1" mass="8" group="{VEHICLE_GROUP}" contype="0" conaffinity="0"
              rgba="0.15 0.15 0.15 1"/>
        <body name="knuckle_{name}">
          {steer}
          <geom type="sphere" size="0.05" mass="4" contype="0" conaffinity="0" group="{VEHICLE_GROUP}"/>
          <body name="wheel_{name}">
            <joint name="spin_{name}" type="hinge" axis="0 1 0" damping="0.8"/>
            <geom name="tyre_{name}" type="sphere" size="{r}" mass="{spec.wheel_mass_kg}" friction="1.1 0.02 0.002"
                  group="{COLLISION_GROUP}" contype="1" conaffinity="0" condim="3"/>
            <geom type="cylinder" size="{r} 0.14" euler="1.570796 0 0" mass="0.01" contype="0" conaffinity="0"
                  group="{VEHICLE_GROUP}" rgba="0.08 0.08 0.08 1"/>
          </body>
        </body>
      </body>"""


def atv_body_xml(spec: AtvSpec, pos: np.ndarray, yaw: float) -> str:
    """The vehicle's <body> element, placed at ``pos`` (chassis centre, metres) with heading ``yaw`` (rad)."""
    lx, ly, lz = (d / 2 for d in spec.body_box_m)
    p = np.radians(spec.camera_pitch_deg)
    cam_z = spec.camera_height_m - spec.ride_height_m
    lidar_z = spec.lidar_height_m - spec.ride_height_m
    wheels = "".join(_wheel_xml(spec, w) for w in WHEELS)
    half_y = spec.track_m / 2 - 0.2
    return f"""
    <body name="{CHASSIS}" pos="{pos[0]} {pos[1]} {pos[2]}" euler="0 0 {yaw}">
      <freejoint name="root"/>
      <geom name="hull" type="box" size="1.35 0.62 0.22" mass="{spec.chassis_mass_kg}" pos="0 0 0"
            group="{VEHICLE_GROUP}" contype="1" conaffinity="0" rgba="0.55 0.12 0.10 1"/>
      <geom type="box" size="0.5 0.6 0.12" pos="0.95 0 0.22" mass="0.01" group="{VEHICLE_GROUP}"
            contype="0" conaffinity="0" rgba="0.45 0.10 0.08 1"/>
      <geom type="capsule" fromto="-0.6 {half_y} 0.2 -0.4 {half_y} {lidar_z - 0.1}" size="0.035" mass="0.01"
            group="{VEHICLE_GROUP}" contype="0" conaffinity="0" rgba="0.1 0.1 0.1 1"/>
      <geom type="capsule" fromto="-0.6 {-half_y} 0.2 -0.4 {-half_y} {lidar_z - 0.1}" size="0.035" mass="0.01"
            group="{VEHICLE_GROUP}" contype="0" conaffinity="0" rgba="0.1 0.1 0.1 1"/>
      <geom type="capsule" fromto="-0.4 {half_y} {lidar_z - 0.1} -0.4 {-half_y} {lidar_z - 0.1}" size="0.035"
            mass="0.01" group="{VEHICLE_GROUP}" contype="0" conaffinity="0" rgba="0.1 0.1 0.1 1"/>
      <geom type="cylinder" size="0.05 0.04" pos="{spec.lidar_forward_m} 0 {lidar_z}" mass="0.01"
            group="{VEHICLE_GROUP}" contype="0" conaffinity="0" rgba="0.2 0.2 0.2 1"/>
      <site name="{LIDAR_SITE}" pos="{spec.lidar_forward_m} 0 {lidar_z}"/>
      <site name="body_box" type="box" size="{lx} {ly} {lz}" pos="0 0 {lz - spec.ride_height_m}" group="5"/>
      <camera name="{CAMERA}" pos="{spec.camera_forward_m} 0 {cam_z}" fovy="{spec.camera_fovy_deg}"
              xyaxes="0 -1 0 {np.sin(p):.6f} 0 {np.cos(p):.6f}"/>
      {wheels}
    </body>"""


def actuators_xml(spec: AtvSpec) -> str:
    """Drive motors (torque, ctrl in [-1, 1]) and steering servos (angle, radians)."""
    drive = "".join(f'<motor name="drive_{w}" joint="spin_{w}" gear="{spec.max_wheel_torque_nm}" '
                    f'ctrlrange="-1 1" ctrllimited="true"/>' for w in WHEELS)
    steer = "".join(f'<position name="steer_{w}" joint="steer_{w}" kp="{spec.steer_kp}" '
                    f'ctrlrange="-{spec.max_steer_rad} {spec.max_steer_rad}" ctrllimited="true"/>'
                    for w in ("fl", "fr"))
    return f"<actuator>{drive}{steer}</actuator>"


def ackermann(spec: AtvSpec, curvature: float) -> tuple[float, float]:
    """Left and right steering angles (rad) for a path curvature (1/m, + turns left)."""
    if abs(curvature) < 1e-6:
        return 0.0, 0.0
    r = 1.0 / curvature
    left = np.arctan(spec.wheelbase_m / (r - spec.track_m / 2))
    right = np.arctan(spec.wheelbase_m / (r + spec.track_m / 2))
    lim = spec.max_steer_rad
    return float(np.clip(left, -lim, lim)), float(np.clip(right, -lim, lim))
