"""Training buffers: every 10 s the newly labelled frames are split at random into 10 training and 4
validation frames; the validation set used for model selection mixes the new 4 with the previous 4."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from alter.model.encoded import EncodedFrame


@dataclass(frozen=True)
class BufferConfig:
    """Sizes and period (s) from the paper."""

    period_s: float = 10.0
    train_frames: int = 10
    val_frames: int = 4


@dataclass
class Buffer:
    """One cycle's frames: train, val (the new ones) and the validation mix used for selection."""

    t_ready: float
    train: list[EncodedFrame]
    val: list[EncodedFrame]
    selection_val: list[EncodedFrame]


@dataclass
class BufferBuilder:
    """Collects labelled frames and cuts a buffer when it holds 10 + 4 frames or spans ``period_s`` of
    image time, whichever comes first."""

    config: BufferConfig = field(default_factory=BufferConfig)
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    _frames: list[EncodedFrame] = field(default_factory=list)
    _prev_val: list[EncodedFrame] = field(default_factory=list)
    _start: float | None = None

    def add(self, frame: EncodedFrame, now: float) -> Buffer | None:
        """Add a labelled frame (its label became ready at ``now``); returns a buffer when one is complete."""
        if frame.label is None:
            raise ValueError("only labelled frames go into training buffers")
        if self._start is None:
            self._start = frame.t
        self._frames.append(frame)
        full = len(self._frames) >= self.config.train_frames + self.config.val_frames
        if not full and frame.t - self._start < self.config.period_s:
            return None
        return self._cut(now)

    def reset(self) -> None:
        """Forget the frames not yet cut and the previous validation frames: the next frame starts a drive of
        its own (pretraining's sequences), so no buffer or selection set spans two drives."""
        self._frames, self._prev_val, self._start = [], [], None

    def _cut(self, now: float) -> Buffer:
        c = self.config
        frames, self._frames, self._start = self._frames, [], None
        order = self.rng.permutation(len(frames))
        n_val = min(c.val_frames, max(len(frames) - 1, 0))
        val = [frames[i] for i in sorted(order[:n_val])]
        train = [frames[i] for i in sorted(order[n_val:n_val + c.train_frames])]
        selection = val + self._prev_val
        self._prev_val = val
        return Buffer(now, train, val, selection)
