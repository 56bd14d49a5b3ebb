"""Recording a drive to disk in the sensor-log format of ``docs/log-format.md`` (odometry, sweeps, images
with their calibration, and per-pixel truth), so ``alter`` can replay it as it would a vehicle's log and
pretraining can read it. Written into a hidden sibling of DIR and renamed when whole."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np

from sim.drive import Drive, DriveSpec, DriveTap
from sim.faults.schedule import FaultSchedule
from sim.output_dir import OutputError, is_ours, publish, staging_dir
from sim.ros_bag import BagWriter
from sim.sensors.measurements import FrameWithTruth, LidarScan, Measurement, OdometrySample
from sim.world.classes import Surface, Traversability
from sim.world.world import World

FORMAT, VERSION = "alter-sensor-log", 1


class LogWriter:
    """Appends measurements in arrival order; ``finish`` writes the stream indices, ``publish`` puts the log in
    place."""

    def __init__(self, out: Path, T_base_lidar: np.ndarray, source: dict, truth: bool = True) -> None:
        self.out = Path(out)
        if self.out.exists() and any(self.out.iterdir()) and not is_ours(self.out):
            raise OutputError(f"{self.out}: exists and was not written by alter-sim: choose another --out")
        self.tmp = staging_dir(self.out)
        for sub in ("images", "sweeps") + (("truth",) if truth else ()):
            (self.tmp / sub).mkdir(parents=True)
        self.T_base_lidar, self.source, self.truth = np.asarray(T_base_lidar, float), source, truth
        self.odometry: list[OdometrySample] = []
        self.camera: list[tuple[float, np.ndarray, np.ndarray]] = []
        self.lidar: list[tuple[float, float, float]] = []

    def add(self, m: Measurement, arrival_t: float | None = None) -> None:
        """Log one measurement; ``arrival_t`` (s) is when a sweep was delivered (by default its end stamp)."""
        {"odometry": self._add_pose, "lidar": self._add_sweep, "camera": self._add_frame}[m.sensor](m, arrival_t)

    def _add_pose(self, m: OdometrySample, arrival_t: float | None) -> None:
        self.odometry.append(m)

    def _add_sweep(self, m: LidarScan, arrival_t: float | None) -> None:
        np.savez(self.tmp / "sweeps" / f"{len(self.lidar):06d}.npz", points_lidar=m.points_lidar,
                 time_offset_s=m.time_offset_s, ring=m.ring.astype(np.uint8))
        self.lidar.append((m.t_start, m.t_end, m.t_end if arrival_t is None else arrival_t))

    def _add_frame(self, m: FrameWithTruth, arrival_t: float | None) -> None:
        i = len(self.camera)
        f = m.frame
        if not cv2.imwrite(str(self.tmp / "images" / f"{i:06d}.png"), np.ascontiguousarray(f.image[..., ::-1])):
            raise OSError(f"could not write image {i} under {self.tmp}")
        self.camera.append((f.t, f.K, f.pose_camera_in_world))
        if self.truth:
            if m.truth is None:
                raise ValueError("this log records truth, but a frame came without it (DriveSpec.truth=False)")
            t = m.truth
            np.savez(self.tmp / "truth" / f"{i:06d}.npz", surface=t.surface, range_m=t.range_m, depth_m=t.depth_m,
                     cost=t.cost, traversability=t.traversability)

    def finish(self) -> None:
        """Write the indices and metadata into the staging directory (nothing is in place yet)."""
        o = self.odometry
        np.savez(self.tmp / "odometry.npz", t=np.array([m.t for m in o], float),
                 T_world_base=np.array([m.pose_base_in_world for m in o], float).reshape(-1, 4, 4),
                 velocity_world=np.array([m.velocity_world for m in o], float).reshape(-1, 3))
        np.savez(self.tmp / "camera.npz", t=np.array([c[0] for c in self.camera], float),
                 K=np.array([c[1] for c in self.camera], float).reshape(-1, 3, 3),
                 T_world_camera=np.array([c[2] for c in self.camera], float).reshape(-1, 4, 4))
        spans = np.array(self.lidar, float).reshape(-1, 3)
        np.savez(self.tmp / "lidar.npz", t_start=spans[:, 0], t_end=spans[:, 1], t_arrival=spans[:, 2])
        meta = {"format": FORMAT, "version": VERSION, "T_base_lidar": self.T_base_lidar.tolist(),
                "counts": {"odometry": len(o), "camera": len(self.camera), "lidar": len(self.lidar)},
                "source": self.source, "truth": self.truth}
        if self.truth:
            meta["classes"] = {"surface": {int(s): s.name.lower() for s in Surface},
                               "traversability": {int(c): c.name.lower() for c in Traversability}}
        (self.tmp / "log.json").write_text(json.dumps(meta, indent=1))

    def publish(self) -> Path:
        """Move the finished log into place; returns its directory."""
        publish(self.tmp, self.out)
        return self.out

    def abort(self) -> None:
        shutil.rmtree(self.tmp, ignore_errors=True)


def record_drive(world: World, spec: DriveSpec, seconds: float, out: Path | None, source: dict | None = None,
                 progress: Callable[[float], None] | None = None, faults: FaultSchedule | None = None,
                 bag: Path | None = None, tap: DriveTap | None = None) -> list[Path]:
    """Drive the autopilot for ``seconds`` of simulated time (or to the route's end) and log everything as
    delivered (through ``faults``, if any) to a sensor log at ``out`` and/or a ROS 2 bag at ``bag``;
    ``progress`` gets the simulated time after each camera frame, ``tap`` (a recording) the drive and every
    measurement. Returns the directories written."""
    if out is None and bag is None and tap is None:
        raise ValueError("record_drive needs a log directory, a bag directory or a tap")
    drive = Drive(world, spec, faults)
    source = dict(source or {}, seconds=seconds, seed=spec.seed, world_seed=world.spec.seed)
    writers: list[LogWriter | BagWriter] = []
    try:
        if out is not None:
            writers.append(LogWriter(out, drive.sim.lidar_mount(), source,
                                     truth=spec.truth and spec.camera is not None))
        if bag is not None:
            writers.append(BagWriter(bag, drive.sim.lidar_mount(), drive.sim.camera_mount(), source))
        if tap is not None:
            tap.started(drive)
        for m in drive.run(seconds):
            for w in writers:
                w.add(m, arrival_t=drive.sim.time)
            if tap is not None:
                tap.measured(drive.sim.time, m)
            if progress is not None and m.sensor == "camera":
                progress(m.frame.t)
        for w in writers:  # every output whole before any is put in place
            w.finish()
        return [w.publish() for w in writers]
    except BaseException:
        for w in writers:
            w.abort()
        raise
    finally:
        drive.close()
