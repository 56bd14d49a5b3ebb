"""The near-to-far labeler on a thread of its own, as the real system labels beside the drive: every call is
queued in order and run there, so the caller drives on while sweeps are inserted and labels cast. The
labeler sees the same calls in the same order as when called directly, so its labels are the same, bit for
bit; only when the caller gets them changes (``AlterPipeline`` hands them on before the next image)."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor

from alter.frames import CameraImage, LidarSweep, PoseStamped
from alter.labels import ImageLabel, NearToFarLabeler


class LabelWorker:
    """Wraps a ``NearToFarLabeler``; ``add_sweep`` returns a future of the labels that sweep makes ready."""

    deferred = True

    def __init__(self, labeler: NearToFarLabeler) -> None:
        self.labeler = labeler
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="alter-label")
        self._poses: list[PoseStamped] = []
        self._unchecked: deque[Future] = deque()
        """Futures nobody waits for (poses, images): their errors surface at the next wait."""

    def _submit(self, fn: Callable, *args) -> Future:
        if self._poses:
            poses, self._poses = self._poses, []
            self._unchecked.append(self._pool.submit(_add_poses, self.labeler, poses))
        return self._pool.submit(fn, *args)

    def add_pose(self, sample: PoseStamped) -> None:
        """Odometry goes over with the next sweep or image (the labeler only reads it then)."""
        self._poses.append(sample)

    def add_sweep(self, sweep: LidarSweep) -> Future[list[tuple[CameraImage, ImageLabel]]]:
        return self._submit(_sweep_then_ready, self.labeler, sweep)

    def add_image(self, image: CameraImage) -> None:
        self._unchecked.append(self._submit(self.labeler.add_image, image))

    def lidar_only(self, image: CameraImage) -> ImageLabel:
        """The LiDAR-only view of an image, once everything queued before it has run."""
        return self.result(self._submit(self.labeler.lidar_only, image))

    def result(self, future: Future):
        """``future``'s result, raising first the error of any earlier call that failed."""
        out = future.result()
        self.check()
        return out

    def check(self) -> None:
        """Raise the error of any finished call nobody waits for."""
        while self._unchecked and self._unchecked[0].done():
            self._unchecked.popleft().result()

    def close(self) -> None:
        """Finish what is queued and stop the thread."""
        self._pool.shutdown(wait=True)
        self.check()


def _add_poses(labeler: NearToFarLabeler, poses: list[PoseStamped]) -> None:
    for p in poses:
        labeler.add_pose(p)


def _sweep_then_ready(labeler: NearToFarLabeler, sweep: LidarSweep) -> list[tuple[CameraImage, ImageLabel]]:
    labeler.add_sweep(sweep)
    return labeler.ready()
