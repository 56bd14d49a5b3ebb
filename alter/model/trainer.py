"""Training cycles: a cycle trains one head's decoder on a buffer's encoded frames (``encoded.py``) for a
budget of optimizer steps (deterministic) or, in real-time mode, of wall seconds; afterwards a head is usable
when its loss on the last 20 s of labelled frames is under L_usable."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import torch

from alter.model.device import autocast, resolve_precision
from alter.model.encoded import EncodedFrame
from alter.model.ensemble import Head
from alter.model.loss import masked_mfb_mse, pixel_weights, weighted_mse


@dataclass(frozen=True)
class TrainConfig:
    """Budget and thresholds (the paper's L_usable = 6; steps chosen so a cycle fits 10 s here [R])."""

    steps_per_cycle: int = 30
    train_seconds: float | None = None
    """Real-time mode: train for this many wall seconds instead of a step count."""
    l_usable: float = 6.0
    precision: str = "auto"
    """'auto' (bf16 autocast where the hardware is native at it), 'fp32' or 'bf16'."""
    batch_frames: int | None = None
    """Frames each step trains on, drawn at random from the cycle's training frames without replacement
    (None: all of them, the paper's batch of 10; ALTER-NOTES allows 2-5). Fewer cost proportionally less."""

    def __post_init__(self) -> None:
        if self.batch_frames is not None and self.batch_frames < 1:
            raise ValueError(f"batch_frames must be >= 1 or None, got {self.batch_frames}")
        if self.steps_per_cycle < 0:
            raise ValueError(f"steps_per_cycle must be >= 0, got {self.steps_per_cycle}")
        if self.train_seconds is not None and self.train_seconds < 0:
            raise ValueError(f"train_seconds must be >= 0 or None, got {self.train_seconds}")
        resolve_precision(self.precision, torch.device("cpu"))


def _stack(frames: list[EncodedFrame]) -> tuple[list[torch.Tensor], torch.Tensor]:
    """Batched features in channels-last layout (oneDNN's fast path for these convolutions) and the labels."""
    feats = [torch.stack([f.feats[i] for f in frames]).contiguous(memory_format=torch.channels_last)
             for i in range(len(frames[0].feats))]
    return feats, torch.stack([f.label for f in frames])


def _batches(frames: list[EncodedFrame], head: Head, cfg: TrainConfig):
    """Each step's (features, weights, targets): all frames, or ``cfg.batch_frames`` of them drawn from a
    generator seeded by the head and the frames' times (the same draws in the foreground or the background)."""
    feats, target = _stack(frames)
    w, y = pixel_weights(target)
    if cfg.batch_frames is None or cfg.batch_frames >= len(frames):
        while True:
            yield feats, w, y
    rng = np.random.default_rng([head.id, len(frames), *(int(round(f.t * 1e3)) for f in frames)])
    while True:
        pick = torch.from_numpy(np.sort(rng.choice(len(frames), cfg.batch_frames, replace=False)))
        yield ([f[pick].contiguous(memory_format=torch.channels_last) for f in feats], w[pick], y[pick])


def train_cycle(head: Head, frames: list[EncodedFrame], cfg: TrainConfig) -> list[float]:
    """Train ``head`` on labelled frames for the cycle's budget; returns the loss of every step."""
    batches = _batches(frames, head, cfg)
    device = frames[0].label.device
    head.decoder.to(memory_format=torch.channels_last)
    head.decoder.train()
    losses: list[float] = []
    start = time.perf_counter()
    while True:
        if cfg.train_seconds is None and len(losses) >= cfg.steps_per_cycle:
            break
        if cfg.train_seconds is not None and time.perf_counter() - start >= cfg.train_seconds:
            break
        feats, w, y = next(batches)
        head.optimizer.zero_grad()
        with autocast(cfg.precision, device):
            pred = head.decoder(feats)[:, 0]
        loss = weighted_mse(pred.float(), w, y)
        loss.backward()
        head.optimizer.step()
        losses.append(loss.item())
    return losses


@torch.no_grad()
def evaluate(head: Head, frames: list[EncodedFrame], precision: str = "fp32") -> float:
    """The training loss of ``head`` (eval mode) on labelled frames."""
    feats, target = _stack(frames)
    head.decoder.eval()
    with autocast(precision, target.device):
        pred = head.decoder(feats)[:, 0]
    return float(masked_mfb_mse(pred.float(), target))


def update_usable(head: Head, recent: list[EncodedFrame], cfg: TrainConfig) -> float:
    """Mark the head usable when its loss on the recent labelled frames is under L_usable; returns the loss."""
    loss = evaluate(head, recent, cfg.precision)
    head.usable = loss < cfg.l_usable
    return loss
