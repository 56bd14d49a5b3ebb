"""ALTER's online learning and inference selection, in simulated (log) time.

Labelled frames fill 10 s buffers; each buffer trains the head chosen by embedding similarity (or a new
copy of the closest one); the trained head is published to inference only ``publish_latency_s`` later
(the real system trains for 10 s). Per frame, the head closest to the mean embedding of the last 10 frames
serves if it is near enough and usable, else the LiDAR-only view does. The variants of the paper's ablation
are flags: no adaptation (pretrained heads, never trained) and no model selection (one head, always
trained, always used).
"""

from __future__ import annotations

import contextlib
import weakref
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import torch

from alter.frames import LIDAR, CameraImage, Prediction
from alter.model.buffers import Buffer, BufferBuilder, BufferConfig
from alter.model.decoder import DEFAULT_WIDTHS, UNetDecoder
from alter.model.device import autocast
from alter.model.encoded import EncodedFrame
from alter.model.ensemble import Ensemble, EnsembleConfig, Head, Published, cosine_distance
from alter.model.frame_cache import FrameCache
from alter.model.trainer import TrainConfig, train_cycle, update_usable


@dataclass(frozen=True)
class LearnerConfig:
    """Everything that shapes ALTER's learning; the paper's values by default."""

    train: TrainConfig = field(default_factory=TrainConfig)
    ensemble: EnsembleConfig = field(default_factory=EnsembleConfig)
    buffers: BufferConfig = field(default_factory=BufferConfig)
    decoder_widths: tuple[int, ...] = DEFAULT_WIDTHS
    """The decoder's stage channels (``UNetDecoder``): four stages predict at stride 2, three at stride 4."""
    publish_latency_s: float = 10.0
    """A head trained on a buffer serves only this long (simulated s) after the buffer was ready."""
    inference_frames: int = 10
    """Inference compares the embeddings of the last this many frames with each head's bank (the paper's)."""
    inference_window_s: float | None = field(default=None, repr=False)
    """When set, the frames of the last this many simulated seconds instead (the newest always): the paper's
    10 frames were about 1 s of its video-rate camera but are 7 s of a 1.4 Hz one. (Out of the repr that keys
    cached heads: pretraining infers nothing.)"""
    camera_guard: bool = True
    """The newest frame alone must also lie within CD_LiDAR of the serving head, so a failed camera falls back
    to LiDAR at once rather than when it fills half of the 10-frame window (ours; False: the paper's rule)."""
    usable_window_s: float = 20.0
    usable_frames: Literal["recent", "own"] = "recent"
    """Which labelled frames of the last ``usable_window_s`` judge a head usable after its cycle: all of them
    (the paper's "loss on the last 20 s of data") or only those of buffers that trained this head ("own", a
    variant: after an environment change the old head is not judged on the new environment's frames)."""
    serve: Literal["nearest", "latest"] = field(default="nearest", repr=False)
    """Which head inference considers: the one whose bank lies nearest the window (the paper's) or, as an
    ablation (a model selection that ignores the distances), the head published last."""
    lidar_beyond: Literal["cd_lidar", "cd_new"] = field(default="cd_lidar", repr=False)
    """The distance from the window to the nearest head beyond which inference falls back to LiDAR: CD_LiDAR
    (the paper's) or CD_new (ours, a variant: an environment no head was trained on, where training makes a
    new head, is served by LiDAR until that head is published)."""
    straddle: Literal["mixed", "new", "neither"] = "mixed"
    """Which frames choose the head a buffer trains: its validation frames with the previous buffer's (the
    paper's "mixed": across an environment change, usually the old head), its own only ("new"), or, when
    those two sets lie more than CD_new apart (a buffer straddling a change), no head at all ("neither")."""
    adapt: bool = True
    model_selection: bool = True
    lidar_fallback: bool = True
    """False (an ablation): once a head is published, the nearest head serves every frame, however far the
    camera's embeddings lie from it and whether or not it is usable; LiDAR serves only before the first head."""
    min_labelled_fraction: float = 0.01
    """Labels covering less of the image than this carry no lesson (a LiDAR dropout): not buffered."""
    min_image_std: float = 1.0
    """[ours] Images whose pixels vary less than this (grey levels, std over the model's input rows) show
    nothing (a dead or covered camera): not buffered, so a dropout's LiDAR labels never train a head to map a
    black image to costs, nor spawn one for it, nor enter the usability check (0: the paper's rule)."""
    background_training: bool = field(default=True, repr=False)
    """Train on a worker thread while the stream goes on, as the real system trains beside the drive; the
    result is awaited when it is due (publication, or the next cycle), so outcomes are the same either way
    (and it is left out of the repr that keys cached heads)."""
    seed: int = 0


@dataclass
class CycleRecord:
    """What one training cycle did (for reports and tests)."""

    t_ready: float
    head_id: int
    new_head: bool
    distances: list[float]
    """Cosine distance of the validation frames to each head's bank, before selection."""
    losses: list[float]
    usable_loss: float
    publish_at: float
    """The losses and usable loss are filled in when the cycle's training ends (see ``AlterLearner.wait``)."""


def shows_anything(pixels: np.ndarray, min_std: float) -> bool:
    """Whether an image (uint8, any shape) varies by at least ``min_std`` grey levels (std over every value):
    a black, white or uniformly covered frame does not."""
    return float(pixels.std()) >= min_std


def training_threads() -> int:
    """Torch threads a training cycle runs on: all of the caller's but one, at least one, so the loop keeps a
    core while a cycle trains (what the other choice cost: docs/loop-bench.md)."""
    return max(1, torch.get_num_threads() - 1)


def _training_worker(learner: object) -> ThreadPoolExecutor:
    """A training thread of the learner's own, on ``training_threads()`` torch threads: two learners' cycles
    run side by side on two cores while the loop waits for their heads, each on the same thread count as
    alone (so with the same sums). It ends with the learner."""
    n = training_threads()
    held = learner.__dict__.get("_training_pool")
    if held is None or held[0] != n:
        pool = ThreadPoolExecutor(1, thread_name_prefix="alter-train", initializer=_pin_threads, initargs=(n,))
        weakref.finalize(learner, pool.shutdown, wait=False)
        held = learner.__dict__["_training_pool"] = (n, pool)
    return held[1]


def _pin_threads(n: int) -> None:
    """Put this thread's torch ops on ``n`` threads for good. Torch sizes a new thread lazily, at its first
    op, from the count last set by any thread; asking for the count first makes that happen now, so the set
    below sticks (without it the trainer ran on whatever count the caller held at that moment)."""
    torch.get_num_threads()
    torch.set_num_threads(n)


def inference_threads() -> int:
    """Torch threads the caller's own work (encoding and decoding frames) keeps while a cycle trains beside it:
    the ones the training thread leaves (more would wait on the core the trainer holds: docs/loop-bench.md)."""
    return max(1, torch.get_num_threads() - training_threads())


@contextlib.contextmanager
def torch_threads(n: int) -> Iterator[None]:
    """Torch on ``n`` threads inside the block. The numbers may differ in the last digits with ``n`` (fp32 sums
    split across threads on some kernels, seen on AVX2), so a learner computes each kind of work on the same
    count whether it trains in the foreground or the background."""
    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)


class AlterLearner:
    """The ensemble, its buffers and its clock. Feed ``add_label`` with labels as they become ready and
    call ``predict`` for every incoming frame; both take the current simulated time."""

    def __init__(self, cache: FrameCache, config: LearnerConfig = LearnerConfig(),
                 pretrained: list[Head] | None = None) -> None:
        self.cache, self.config = cache, config
        self.ensemble = Ensemble(config.ensemble)
        for h in pretrained or []:
            decoder = UNetDecoder(config.decoder_widths).to(cache.device)
            decoder.load_state_dict(h.decoder.state_dict())
            self.ensemble.add(decoder, h.bank.clone(), usable=h.usable, publish=True)
        self.buffers = BufferBuilder(config.buffers, np.random.default_rng([config.seed, 11]))
        self.recent: deque[EncodedFrame] = deque()
        self.trained_by: dict[float, int] = {}
        """Image time -> the head its buffer trained, for the frames in ``recent``."""
        self.window: deque[tuple[float, torch.Tensor]] = deque(
            maxlen=config.inference_frames if config.inference_window_s is None else None)
        self.pending: list[tuple[float, Head, Future[Published]]] = []
        self.cycles: list[CycleRecord] = []
        self.straddled: list[float] = []
        """When (simulated s) a buffer was left untrained as straddling two environments (``straddle``)."""

    @property
    def publication_delay_s(self) -> float:
        """Simulated seconds after a label is ready before anything learnt from it can change a prediction:
        the head it trains serves only then (never, without adaptation)."""
        return self.config.publish_latency_s if self.config.adapt else float("inf")

    # --- learning -------------------------------------------------------------------------------------

    def add_label(self, image: CameraImage, cost: np.ndarray, now: float) -> CycleRecord | None:
        """A label for an earlier image became ready at ``now``; trains when it completes a buffer."""
        if not self.config.adapt or np.isfinite(cost).mean() < self.config.min_labelled_fraction:
            return None
        if not shows_anything(self.cache.input.crop(image.image), self.config.min_image_std):
            return None
        with torch_threads(inference_threads()):
            frame = self.cache.labelled(image, cost)
        self.recent.append(frame)
        while self.recent and self.recent[0].t < frame.t - self.config.usable_window_s:
            self.trained_by.pop(self.recent.popleft().t, None)
        buffer = self.buffers.add(frame, now)
        if buffer is None or not buffer.train:
            return None
        self.wait()  # the previous cycle's head may be trained again or copied now
        val = self._selection_frames(buffer)
        if val is None:
            self.straddled.append(now)
            return None
        distances = self.ensemble.distances(val)
        head, new = self._head_for(val, now)
        head.remember(torch.stack([f.embedding for f in buffer.train]), self.config.ensemble.bank_size)
        record = CycleRecord(now, head.id, new, distances, [], float("nan"), now + self.config.publish_latency_s)
        self.trained_by |= dict.fromkeys((f.t for f in buffer.train + buffer.val), head.id)
        job = (head, buffer.train, self._judging(head), record)
        if self.config.background_training:
            result = _training_worker(self).submit(self._train, *job)
        else:
            result = Future()
            with torch_threads(training_threads()):
                result.set_result(self._train(*job))
        self.pending.append((record.publish_at, head, result))
        self.cycles.append(record)
        return record

    def _judging(self, head: Head) -> list[EncodedFrame]:
        """The recent labelled frames that judge ``head`` usable (``usable_frames``)."""
        if self.config.usable_frames == "recent":
            return list(self.recent)
        return [f for f in self.recent if self.trained_by.get(f.t) == head.id]

    def _selection_frames(self, buffer: Buffer) -> torch.Tensor | None:
        """The embeddings that choose the buffer's head, by ``straddle``; None: the buffer trains nothing."""
        own = torch.stack([f.embedding for f in buffer.val]).cpu()
        if self.config.straddle == "mixed" or not self.config.model_selection:  # one head trains on every buffer
            return torch.stack([f.embedding for f in buffer.selection_val]).cpu()
        previous = buffer.selection_val[len(buffer.val):]
        if self.config.straddle == "neither" and previous:
            apart = cosine_distance(own, torch.stack([f.embedding for f in previous]).cpu())
            if apart > self.config.ensemble.cd_new:
                return None
        return own

    def _train(self, head: Head, frames: list[EncodedFrame], recent: list[EncodedFrame],
               record: CycleRecord) -> Published:
        """One cycle's training and usability check; returns the head as it will be published."""
        record.losses = train_cycle(head, frames, self.config.train)
        record.usable_loss = update_usable(head, recent, self.config.train)
        return head.snapshot()

    def wait(self) -> None:
        """Block until every cycle started so far has finished training (re-raising its error, if any)."""
        for _, _, result in self.pending:
            result.result()

    def _head_for(self, val: torch.Tensor, now: float) -> tuple[Head, bool]:
        if not self.ensemble.heads:
            with torch.random.fork_rng(devices=[]):
                torch.manual_seed(self.config.seed)
                decoder = UNetDecoder(self.config.decoder_widths).to(self.cache.device)
            return self.ensemble.add(decoder, now=now), True
        if not self.config.model_selection:
            self.ensemble.heads[0].last_used = now
            return self.ensemble.heads[0], False
        return self.ensemble.for_training(val, now)

    def _publish_due(self, now: float) -> None:
        due = [p for p in self.pending if p[0] <= now]
        self.pending = [p for p in self.pending if p[0] > now]
        for _, head, result in due:
            self.ensemble.publish(head, result.result())

    # --- inference ------------------------------------------------------------------------------------

    def select(self, image: CameraImage, now: float) -> Head | None:
        """The head that serves this frame (None: LiDAR), updating the window of recent embeddings."""
        with torch_threads(inference_threads()):
            frame = self.cache.encode(image)
        return self._select(frame, now)

    def _select(self, frame: EncodedFrame, now: float) -> Head | None:
        self._publish_due(now)
        self._remember(frame)
        if not self.config.model_selection:
            head = self.ensemble.heads[0] if self.ensemble.heads else None
            return head if head is not None and head.published is not None else None
        head = self.ensemble.for_inference(torch.stack([e for _, e in self.window]), now, self.config.lidar_fallback,
                                           self.config.serve, self.config.lidar_beyond)
        if head is not None and self.config.camera_guard and self.config.lidar_fallback:
            newest = cosine_distance(frame.embedding.cpu()[None], head.published.bank)
            if newest >= self.ensemble.config.cd_lidar:
                return None
        return head

    def _remember(self, frame: EncodedFrame) -> None:
        """Add the frame to the inference window, dropping those older than the window's duration."""
        self.window.append((frame.t, frame.embedding.cpu()))
        span = self.config.inference_window_s
        while span is not None and self.window[0][0] <= frame.t - span:
            self.window.popleft()

    @torch.no_grad()
    def predict(self, image: CameraImage, now: float, lidar_view: Callable[[], np.ndarray]) -> Prediction:
        """Cost of the image's top part from the selected head, or ``lidar_view()`` on fallback. Encoded and
        decoded on ``inference_threads()`` whether or not a cycle trains beside it, so that training in the
        background changes nothing but when it runs."""
        with torch_threads(inference_threads()):
            frame = self.cache.encode(image)
            head = self._select(frame, now)
            if head is None:
                return Prediction(image.t, lidar_view(), LIDAR)
            with autocast(self.config.train.precision, self.cache.device):
                out = head.published.decoder.predict([f[None] for f in frame.feats])[0]
        w, h = image.size
        rows = int(round(h * self.cache.input.top_fraction))
        cost = self.cache.input.to_image(out.float().cpu().numpy(), rows, w)
        return Prediction(image.t, np.clip(cost, 0.0, 10.0).astype(np.float32), f"head {head.id}")
