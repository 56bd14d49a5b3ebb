"""From a validated scenario to the simulator's objects: the world (its seed set by the scenario seed and
the route's biome sequences, so sequence 2 of a biome is another stretch of country than sequence 1) and
the drive's sensors."""

from __future__ import annotations

import dataclasses

from alter.config import AlterLabelConfig
from scenarios.schema import Scenario
from sim.drive import DriveSpec
from sim.faults.schedule import FaultSchedule
from sim.sensors.camera import CameraSpec
from sim.sensors.lidar import LidarSpec
from sim.vehicle.driver import DriverSpec
from sim.world.route import RouteSpec, Segment
from sim.world.world import World, WorldSpec


def world_for(sc: Scenario) -> World:
    route = RouteSpec(segments=tuple(Segment(s.biome, s.length_m, s.sequence) for s in sc.route))
    return World(WorldSpec(route=route, seed=sc.world_seed))


def drive_spec_for(sc: Scenario, truth: bool = True) -> DriveSpec:
    """Camera rendered at twice its output size (as the default 1024x750 -> 512x384), LiDAR, autopilot and
    the light events; the sensors' draws seeded from the scenario's sensor seed."""
    c = sc.camera
    camera = CameraSpec.for_output(c.width, c.height, c.profile)
    lidar = LidarSpec(rpm=sc.lidar.rpm, range_noise_m=sc.lidar.range_noise_m)
    return DriveSpec(camera_hz=c.hz, camera=camera, lidar=lidar, driver=DriverSpec(target_speed_mps=sc.speed_mps),
                     truth=truth, seed=sc.sensors_seed, light=sc.light_events())


def faults_for(sc: Scenario) -> FaultSchedule:
    """The scenario's fault timeline, its random draws seeded from the sensors' seed."""
    return FaultSchedule.from_specs([f.spec() for f in sc.faults], seed=sc.sensors_seed,
                                    allow_overlap=sc.faults_may_overlap)


def label_config_for(sc: Scenario) -> AlterLabelConfig:
    """ALTER's labelling settings with the scenario's delay and cost scales."""
    base, lab = AlterLabelConfig(), sc.labels
    return dataclasses.replace(
        base, labels=dataclasses.replace(base.labels, delay_s=lab.delay_s),
        cost=dataclasses.replace(base.cost, s_p=lab.planarity_scale, s_s=lab.slope_scale,
                                 h_thresh_m=lab.obstacle_height_m))
