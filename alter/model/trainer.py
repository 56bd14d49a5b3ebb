"""Training cycles: a cycle trains one head's decoder on a buffer's encoded frames (``encoded.py``) for a
budget of optimizer steps (deterministic) or, in real-time mode, of wall seconds; afterwards a head is usable
when its loss on the last 20 s of labelled frames is under L_usable."""

from __future__ import annotations

import time
from dataclasses import dataclass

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

    def __post_init__(self) -> None:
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


def train_cycle(head: Head, frames: list[EncodedFrame], cfg: TrainConfig) -> list[float]:
    """Train ``head`` on labelled frames for the cycle's budget; returns the loss of every step."""
    feats, target = _stack(frames)
    w, y = pixel_weights(target)
    device = target.device
    head.decoder.to(memory_format=torch.channels_last)
    head.decoder.train()
    losses: list[float] = []
    start = time.perf_counter()
    while True:
        if cfg.train_seconds is None and len(losses) >= cfg.steps_per_cycle:
            break
        if cfg.train_seconds is not None and time.perf_counter() - start >= cfg.train_seconds:
            break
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
