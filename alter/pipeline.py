"""ALTER end to end on a sensor log: one near-to-far labeler feeding any number of learners (ALTER, its
ablations, the Adaptive SVM), all handed the same frames. The LiDAR-only view of a frame is ray cast at
most once, and only when some learner falls back to it.

With a labeler in its own process (``LabelWorker``) a sweep's labels are handed to the learners at the first
image at least ``label_lag_s`` after that sweep (or when asked for), stamped with the time they became ready,
so the drive never waits for the labeler unless it falls that far behind. The learners see the same labels
with the same times as with a direct labeler, only later; as nothing a learner predicts with depends on a
label before its ``publication_delay_s`` (ALTER: the head it trains serves 10 s later), every prediction is
the same while the lag stays under the shortest such delay. By default the lag is 3 s, or half the shortest
delay where that is less: 0 with the Adaptive SVM, which predicts with each label at once (the loop then
waits at every image for the labels of the sweeps before it). What each lag costs: docs/loop-bench.md."""

from __future__ import annotations

from collections import deque
from typing import Protocol

import numpy as np

from alter.frames import CameraImage, LidarSweep, Message, PoseStamped, Prediction, feed
from alter.labels import ImageLabel

DEFAULT_LAG_S = 3.0
"""How long labels from a label process may wait before they are handed on (s), where the learners allow."""


class Learner(Protocol):
    """What the pipeline needs of a learning method."""

    def add_label(self, image: CameraImage, cost: np.ndarray, now: float) -> object: ...

    # Optional: ``publication_delay_s``, simulated seconds after a label is ready before it can change a
    # prediction (0, at once, where a learner does not say).

    def predict(self, image: CameraImage, now: float, lidar_view) -> Prediction: ...


class Labeler(Protocol):
    """What the pipeline needs of a labeler: ``alter.labels.NearToFarLabeler`` in this process, or
    ``alter.label_worker.LabelWorker`` beside it (``deferred``: its answers come later)."""

    deferred: bool

    def add_pose(self, sample: PoseStamped) -> None: ...

    def submit(self, sweep: LidarSweep) -> object: ...

    def result(self, answer: object) -> list[tuple[CameraImage, ImageLabel]]: ...

    def add_image(self, image: CameraImage) -> None: ...

    def lidar_only(self, image: CameraImage) -> ImageLabel: ...

    def close(self) -> None: ...


class AlterPipeline:
    """Feed odometry, sweeps and images in time order; ``add_image`` returns every learner's prediction."""

    def __init__(self, labeler: Labeler, learners: dict[str, Learner],
                 label_lag_s: float | None = None) -> None:
        limit = min((float(getattr(m, "publication_delay_s", 0.0)) for m in learners.values()), default=np.inf)
        if label_lag_s is None:
            label_lag_s = min(DEFAULT_LAG_S, limit / 2)
        if not (label_lag_s == 0.0 or 0.0 < label_lag_s < limit):
            raise ValueError(f"label_lag_s must be 0 or lie in (0, {limit:g}) s (under the learners' shortest "
                             f"publication delay), got {label_lag_s}")
        self.labeler, self.learners, self.label_lag_s = labeler, learners, label_lag_s
        self.now = -np.inf
        self._last: dict[str, float] = {}
        self._due: deque[tuple[float, object]] = deque()
        """(time they became ready, the labeler's answer for them) of each sweep, not yet handed on."""
        self.labels: list[tuple[CameraImage, ImageLabel]] = []
        """Labels that became ready since the last ``take_labels`` (for scoring the labels themselves)."""

    def _clock(self, stream: str, t: float) -> None:
        """Each stream's stamps must not go backwards; streams may lag each other (a late LiDAR)."""
        last = self._last.get(stream, -np.inf)
        if t < last - 1e-9:
            raise ValueError(f"time went backwards in the {stream} stream: {t:.3f} s after {last:.3f} s")
        self._last[stream] = t
        self.now = max(self.now, t)

    def add_pose(self, pose: PoseStamped) -> None:
        self._clock("odometry", pose.t)
        self.labeler.add_pose(pose)

    def add_sweep(self, sweep: LidarSweep) -> None:
        """Insert a sweep, then hand every label that became ready to every learner."""
        self._clock("lidar", sweep.t_end)
        self._due.append((self.now, self.labeler.submit(sweep)))
        if not self.labeler.deferred:
            self._deliver()

    def _deliver(self, until: float = np.inf) -> None:
        """Hand every label made ready by ``until`` (s) to every learner, in order, with the time it became
        ready."""
        while self._due and self._due[0][0] <= until:
            now, ready = self._due.popleft()
            for image, label in self.labeler.result(ready):
                self.labels.append((image, label))
                for learner in self.learners.values():
                    learner.add_label(image, label.cost, now)

    def add_image(self, image: CameraImage) -> dict[str, Prediction]:
        """Queue the image for labelling and return each learner's prediction for it."""
        self._clock("camera", image.t)
        self._deliver(image.t - self.label_lag_s if self.labeler.deferred else np.inf)
        self.labeler.add_image(image)
        view: list[np.ndarray] = []

        def lidar_view() -> np.ndarray:
            if not view:
                view.append(self.labeler.lidar_only(image).cost)
            return view[0]

        return {name: learner.predict(image, self.now, lidar_view) for name, learner in self.learners.items()}

    def wait(self) -> None:
        """Block until every label is handed on and every learner's training started so far has ended (call at
        the end of a log)."""
        self._deliver()
        for learner in self.learners.values():
            if hasattr(learner, "wait"):
                learner.wait()

    def feed(self, message: Message) -> dict[str, Prediction]:
        """Hand one message to the pipeline; an image returns every learner's prediction, else {}."""
        return feed(self, message) or {}

    def take_labels(self) -> list[tuple[CameraImage, ImageLabel]]:
        """The labels handed on since the last call (with a deferred labeler, only those already handed on:
        call ``wait`` first to have them all)."""
        out, self.labels = self.labels, []
        return out

    def close(self) -> None:
        """Stop the labeler's process, if it has one."""
        self.labeler.close()
