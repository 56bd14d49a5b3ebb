"""The closed loop at its simplest: drive a world in simulated time and hand every measurement to ALTER's
pipeline (one labeler, several learners), keeping each frame's truth and predictions for scoring. Only what a
vehicle log holds crosses into ``alter`` (see ``adapters``)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from alter.config import AlterLabelConfig
from alter.frames import CameraImage, Prediction
from alter.label_worker import LabelWorker
from alter.labels import ImageLabel, NearToFarLabeler
from alter.pipeline import AlterPipeline, Learner
from scenarios.adapters import lidar_extrinsic, to_frame
from scenarios.blas_threads import single_threaded_blas
from scenarios.label_process import label_process_threads
from scenarios.read_ahead import read_ahead
from sim.drive import Drive, DriveSpec, DriveTap
from sim.faults.schedule import FaultSchedule
from sim.truth import FrameTruth
from sim.world.world import World

READ_AHEAD_S = 5.0
"""How far (simulated s) the drive may run ahead of the loop: about 90 MB of frames and sweeps at 512x384."""


@dataclass(frozen=True)
class FrameRecord:
    """One camera frame of a drive: the image, its truth, every learner's prediction, and where it was
    taken (route position, metres; segment index)."""

    image: CameraImage
    truth: FrameTruth | None
    predictions: dict[str, Prediction]
    route_m: float
    segment: int


@dataclass
class DriveResult:
    frames: list[FrameRecord]
    """Every frame of the drive (empty unless kept)."""
    labels: list[tuple[CameraImage, ImageLabel]]
    """Every near-to-far label produced, with its image (empty unless kept)."""
    pipeline: AlterPipeline
    sim_s: float
    """Simulated time of the last camera frame (s)."""


def run_drive(world: World, seconds: float, learners: dict[str, Learner], spec: DriveSpec = DriveSpec(),
              on_frame: Callable[[FrameRecord], None] | None = None,
              faults: FaultSchedule | None = None, keep: bool = True,
              on_labels: Callable[[list], None] | None = None, label_process: bool = False,
              label_config: AlterLabelConfig = AlterLabelConfig(), read_ahead_s: float = READ_AHEAD_S,
              tap: DriveTap | None = None) -> DriveResult:
    """Drive ``seconds`` of simulated time (or to the route's end) with every learner on the same stream;
    faults change what ALTER gets, never the truth. Labels go to ``on_labels`` as they are handed to the
    learners (``on_labels=my_list.extend`` collects them). ``keep=False`` holds no frame or label in the
    result, so memory stays flat however long the drive (each frame's image and truth take ~4 MB at
    512x384). ``label_process`` labels in a process of its own, beside the drive (same results);
    ``label_config`` sets the labelling (delay, cost). The drive simulates on a thread of its own up to
    ``read_ahead_s`` simulated seconds ahead of the loop (0: on the loop's thread; the same results). ``tap``
    sees the drive once built and every measurement after the pipeline took it (a recording; it must only read)."""
    single_threaded_blas()  # again: the world, the drive and the learners have loaded more BLAS copies by now
    drive = Drive(world, spec, faults)
    extrinsic = lidar_extrinsic(drive.sim)
    labeler = (LabelWorker(extrinsic, label_config, init=label_process_threads) if label_process
               else NearToFarLabeler(extrinsic, label_config))
    pipe = AlterPipeline(labeler, learners)
    if tap is not None:
        tap.started(drive)
    frames, labels = [], []
    sim_s = 0.0

    def take_labels() -> None:
        fresh = pipe.take_labels()
        if fresh and on_labels is not None:
            on_labels(fresh)
        if keep:
            labels.extend(fresh)

    def measured():  # each measurement with the simulated time and route position it was made at
        for m in drive.run(seconds):
            yield drive.sim.time, m, drive.route_position_m

    stream = read_ahead(measured(), read_ahead_s, stamp=lambda item: item[0])
    try:
        for t, m, s in stream:
            frame = to_frame(m)
            predictions = pipe.feed(frame)
            if tap is not None:
                tap.measured(t, m, pipe)
            if m.sensor != "camera":
                continue
            record = FrameRecord(frame, m.truth, predictions, s, world.spec.route.segment_index_at(s))
            sim_s = frame.t
            if keep:
                frames.append(record)
            if on_frame is not None:
                on_frame(record)
            take_labels()
        pipe.wait()
        take_labels()
    finally:
        stream.close()  # the drive's thread stops before the drive (and the renderer it may be using) closes
        pipe.close()
        drive.close()
    return DriveResult(frames, labels, pipe, sim_s)
