"""A drive or a run as one Rerun recording (``.rrd``) on a ``sim_time`` timeline: the world and the ATV in 3-D,
the vehicle's pose, the camera (pinhole, image, truth classes), every LiDAR sweep in the world frame by laser
id, the near-to-far labels as they arrive, the voxel map's cost, each method's prediction and source, per-frame
mIoU-H and the fault windows. Entity paths are listed in docs/rerun.md. Logging only reads: it
changes no metric (tests/test_rerun_log.py)."""

from __future__ import annotations

import os
import time
import uuid
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from scenarios.palette import TRAV_RGB
from sim.output_dir import RRD_APP
from sim.world.classes import Surface, Traversability

TIMELINE = "sim_time"
NONE_CLASS = 3
"""Class id of pixels a prediction or label leaves empty."""
CLASSES = [(0, "low", tuple(TRAV_RGB[0])), (1, "medium", tuple(TRAV_RGB[1])), (2, "high", tuple(TRAV_RGB[2])),
           (NONE_CLASS, "none", (255, 255, 255)), (int(Traversability.IGNORE), "ignore", (150, 150, 150))]
"""The annotation context of every class image: the reports' colours."""
SURFACE_RGB = {Surface.TRAIL: (140, 110, 80), Surface.GRASS: (90, 150, 60), Surface.TALL_GRASS: (120, 160, 70),
               Surface.BUSH: (60, 110, 50), Surface.TREE: (40, 90, 40), Surface.ROCK: (130, 130, 125),
               Surface.LOG: (110, 80, 50), Surface.SKY: (170, 200, 230), Surface.VEHICLE: (200, 60, 40)}
"""World meshes by surface class (the biome's own textures are for the camera only)."""
VOXEL_EVERY_S = 5.0
"""The voxel map's cost is logged this often (simulated s)."""


def cost_classes(cost: np.ndarray, height: int | None = None) -> np.ndarray:
    """A cost map (NaN: none) as class ids 0/1/2 and NONE_CLASS, padded with NONE_CLASS to ``height`` rows."""
    from scenarios.metrics import classes

    cls = classes(cost)
    if height is not None and cls.shape[0] < height:
        cls = np.vstack([cls, np.full((height - cls.shape[0], cls.shape[1]), NONE_CLASS, np.uint8)])
    return cls


def ring_colours(rings: int = 32) -> np.ndarray:
    from matplotlib import colormaps

    return (colormaps["turbo"](np.linspace(0, 1, rings))[:, :3] * 255).astype(np.uint8)


ROTATION_STEPS = 64
"""A sweep's rotation is interpolated at this many instants (the viewer's points lie within 1/128 of the
sweep's turn of their exact place: about 1 cm at 50 m in a 2 degree turn); positions are interpolated exactly."""


def world_points(scan) -> np.ndarray:
    """A sweep's points in the world frame, each moved by the sensor pose at its firing instant (interpolated
    between the sweep's start and end poses: slerp, at ``ROTATION_STEPS`` instants)."""
    span = max(scan.t_end - scan.t_start, 1e-9)
    s = np.clip(scan.time_offset_s.astype(np.float64) / span, 0.0, 1.0)
    A, B = scan.pose_start, scan.pose_end
    steps = np.linspace(0.0, 1.0, ROTATION_STEPS + 1)
    R = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([A[:3, :3], B[:3, :3]])))(steps).as_matrix()
    step = np.rint(s * ROTATION_STEPS).astype(np.int64)
    p = np.einsum("nij,nj->ni", R[step], scan.points_lidar.astype(np.float64))
    return (p + (1 - s)[:, None] * A[:3, 3] + s[:, None] * B[:3, 3]).astype(np.float32)


def layout(methods: tuple[str, ...] = ()):
    """The recording's default layout: the world in 3-D beside the camera, its truth and each method's
    prediction, over the mIoU-H and fault plots and the sources."""
    import rerun.blueprint as rrb

    def camera(name: str, entity: str):
        return rrb.Spatial2DView(name=name, origin="world/camera", contents=[f"/{entity}"])

    images = [camera("camera", "world/camera/image"), camera("truth", "world/camera/truth")]
    images += [camera(m, f"world/camera/prediction/{m}") for m in methods]
    return rrb.Blueprint(rrb.Vertical(
        rrb.Horizontal(rrb.Spatial3DView(name="world", origin="world",
                                         contents=["/world/**", "- /world/camera/**"]), rrb.Grid(*images)),
        rrb.Horizontal(rrb.TimeSeriesView(name="mIoU-H per frame", origin="metrics/miou_h"),
                       rrb.TimeSeriesView(name="fault windows", origin="faults"),
                       rrb.TextLogView(name="sources", origin="predictions")),
        row_shares=[3, 1]), collapse_panels=True)


class RerunLog:
    """One recording written to ``path`` as it goes; ``wall_s`` is the time spent logging (s)."""

    def __init__(self, path: Path, name: str, methods: tuple[str, ...] = ()) -> None:
        """``methods``: those whose predictions the default layout shows (a run's; none for a drive)."""
        try:
            import rerun as rr
        except ImportError:
            raise RuntimeError("--rerun needs the Rerun SDK: pip install 'alter-sim[rerun]'") from None

        self.rr, self.path = rr, Path(path)
        self.tmp = self.path.with_name(f".{self.path.name}.partial")
        self.rec = rr.RecordingStream(RRD_APP, recording_id=str(uuid.uuid4()))  # two files never merge into one
        self.rec.send_recording_name(name)
        self.rec.save(str(self.tmp))  # renamed to ``path`` when closed: a file at ``path`` is whole
        try:
            self._begin(name, methods)
        except BaseException:
            self.abort()
            raise

    def _begin(self, name: str, methods: tuple[str, ...]) -> None:
        rr = self.rr
        self.wall_s = 0.0
        self.rings = ring_colours()
        self._next_voxels = 0.0
        self._pinhole: tuple | None = None
        self.now = 0.0
        """The simulated time of the last measurement logged (s)."""
        self.rec.send_blueprint(layout(methods))
        self.rec.log("/", rr.AnnotationContext(CLASSES), static=True)
        self.rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

    def _at(self, t: float) -> None:
        self.rec.set_time(TIMELINE, duration=float(t))

    # --- what a drive holds ---------------------------------------------------------------------------------

    def started(self, drive) -> None:
        """The world's meshes and the ATV's body box (static), once the drive is built."""
        t0 = time.perf_counter()
        tri = drive.world.triangles
        n = tri.n_terrain
        self._mesh("world/terrain", tri.vertices, tri.faces[:n], tri.surface[:n])
        self._mesh("world/objects", tri.vertices, tri.faces[n:], tri.surface[n:])
        T_box, half = drive.sim.body_box()
        T = np.linalg.inv(drive.sim.chassis_pose()) @ T_box
        self.rec.log("world/vehicle/body", self.rr.Boxes3D(half_sizes=[half], centers=[T[:3, 3]],
                                                           colors=[SURFACE_RGB[Surface.VEHICLE]]), static=True)
        self.wall_s += time.perf_counter() - t0

    def _mesh(self, entity: str, vertices: np.ndarray, faces: np.ndarray, surface: np.ndarray) -> None:
        """Triangles of ``faces`` (their vertices only), each vertex coloured by a face's surface class."""
        if len(faces) == 0:
            return
        used, inverse = np.unique(faces.reshape(-1), return_inverse=True)
        palette = np.zeros((max(SURFACE_RGB) + 1, 3), np.uint8)
        palette[list(SURFACE_RGB)] = list(SURFACE_RGB.values())
        colours = np.zeros((len(used), 3), np.uint8)
        colours[inverse] = palette[np.repeat(surface, 3)]
        self.rec.log(entity, self.rr.Mesh3D(vertex_positions=vertices[used], triangle_indices=inverse.reshape(-1, 3),
                                            vertex_colors=colours), static=True)

    def measured(self, t: float, m, pipe=None) -> None:
        """One measurement as the drive delivered it (odometry, a sweep, a camera frame with its truth); with
        the run's pipeline, the voxel map's cost every ``VOXEL_EVERY_S``."""
        t0 = time.perf_counter()
        self.now = float(t)
        self._at(t)
        rr = self.rr
        if m.sensor == "odometry":
            T = m.pose_base_in_world
            self.rec.log("world/vehicle", rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]))
        elif m.sensor == "lidar":
            ring = np.minimum(m.ring.astype(np.int64), len(self.rings) - 1)
            self.rec.log("world/lidar", rr.Points3D(world_points(m), colors=self.rings[ring], radii=0.03))
            if pipe is not None and t >= self._next_voxels:
                self._voxels(pipe)
                self._next_voxels = t + VOXEL_EVERY_S
        else:
            self._camera(m)
        self.wall_s += time.perf_counter() - t0

    def _camera(self, m) -> None:
        rr, f = self.rr, m.frame
        T = f.pose_camera_in_world
        self.rec.log("world/camera", rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]))
        h, w = f.image.shape[:2]
        pinhole = (w, h, tuple(f.K.ravel()))
        if pinhole != self._pinhole:
            self._pinhole = pinhole
            self.rec.log("world/camera", rr.Pinhole(image_from_camera=f.K, resolution=[w, h],
                                                    camera_xyz=rr.ViewCoordinates.RDF))
        self.rec.log("world/camera/image", rr.Image(f.image).compress(jpeg_quality=85))
        if m.truth is not None:
            self.rec.log("world/camera/truth", rr.SegmentationImage(m.truth.traversability))

    def _voxels(self, pipe) -> None:
        """The labeler's voxels coloured by cost (top voxel of each pillar drawn last), when it runs in this
        process."""
        costs = getattr(pipe.labeler, "costs", None)
        if costs is None:
            return
        from matplotlib import colormaps

        mc = costs()
        ok = np.isfinite(mc.cost)
        centres = mc.snap.centres()[ok]
        rgb = (colormaps["RdYlGn_r"](np.clip(mc.cost[ok] / 10.0, 0, 1))[:, :3] * 255).astype(np.uint8)
        self.rec.log("world/voxel_cost", self.rr.Points3D(centres, colors=rgb, radii=mc.snap.voxel_m / 2))

    # --- what a run adds ------------------------------------------------------------------------------------

    def frame(self, record, miou: dict[str, float | None], faults: dict[str, bool]) -> None:
        """Each method's prediction (class image, padded below the model's rows) and source, its frame mIoU-H,
        and which fault windows are open."""
        t0 = time.perf_counter()
        rr = self.rr
        self._at(record.image.t)
        h = record.image.image.shape[0]
        for name, p in record.predictions.items():
            self.rec.log(f"world/camera/prediction/{name}", rr.SegmentationImage(cost_classes(p.cost, h)))
            self.rec.log(f"predictions/{name}/source", rr.TextLog(p.source))
        for name, v in miou.items():
            if v is not None:
                self.rec.log(f"metrics/miou_h/{name}", rr.Scalars([v]))
        for name, active in faults.items():
            self.rec.log(f"faults/{name}", rr.Scalars([1.0 if active else 0.0]))
        self.wall_s += time.perf_counter() - t0

    def labels(self, labels) -> None:
        """Near-to-far labels, at the last measurement's time (when they were handed on), with the time of the
        image they label."""
        t0 = time.perf_counter()
        self._at(self.now)
        for image, label in labels:
            self.rec.log("labels/image", self.rr.SegmentationImage(cost_classes(label.cost)))
            self.rec.log("labels/info", self.rr.TextLog(f"label of the image at {image.t:.2f} s"))
        self.wall_s += time.perf_counter() - t0

    def close(self) -> Path:
        """Finish the file and move it into place; returns its path."""
        t0 = time.perf_counter()
        self.rec.flush()
        self.rec.disconnect()
        os.replace(self.tmp, self.path)
        self.wall_s += time.perf_counter() - t0
        return self.path

    def abort(self) -> None:
        self.rec.disconnect()
        self.tmp.unlink(missing_ok=True)

    def cost_line(self, sim_s: float) -> str:
        """What the recording cost: its size and the logging time per simulated second."""
        mb = self.path.stat().st_size / 1e6
        return (f"rerun: wrote {self.path} ({mb:.0f} MB; logging took {1e3 * self.wall_s / max(sim_s, 1e-9):.0f} ms "
                f"per simulated second; open it with 'rerun {self.path}')")
