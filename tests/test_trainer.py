"""A training cycle on cached encoder features: learns, marks usability, and is deterministic."""

from __future__ import annotations

import numpy as np
import torch

from alter.model.decoder import UNetDecoder
from alter.model.encoded import EncodedFrame, encode
from alter.model.encoder import FrozenEncoder
from alter.model.ensemble import Ensemble
from alter.model.trainer import TrainConfig, train_cycle, update_usable


def _frames(encoder: FrozenEncoder, n: int, seed: int) -> list[EncodedFrame]:
    rng = np.random.default_rng(seed)
    imgs = rng.integers(0, 255, (n, 64, 128, 3), dtype=np.uint8)
    imgs[:, 32:] = (imgs[:, 32:] // 4 + 40)  # darker, smoother lower half: 'trail'
    feats, emb = encode(encoder, imgs)
    out = []
    for i in range(n):
        y = torch.full((64, 128), float("nan"))
        y[36:] = 0.5
        y[:28] = 9.5
        out.append(EncodedFrame(float(i), [f[i] for f in feats], emb[i], y))
    return out


def _run(encoder, frames, steps, batch_frames=None):
    torch.manual_seed(0)
    ens = Ensemble()
    head = ens.add(UNetDecoder())
    losses = train_cycle(head, frames, TrainConfig(steps_per_cycle=steps, batch_frames=batch_frames))
    return head, losses


def test_cycle_learns_and_marks_the_head_usable():
    encoder = FrozenEncoder()
    frames = _frames(encoder, 6, 0)
    head, losses = _run(encoder, frames, 25)
    assert len(losses) == 25 and losses[-1] < 0.3 * losses[0]
    loss = update_usable(head, _frames(encoder, 3, 1), TrainConfig())
    assert head.usable and loss < 6.0


def test_an_untrained_head_is_not_usable_and_runs_repeat_exactly():
    encoder = FrozenEncoder()
    frames = _frames(encoder, 4, 2)
    torch.manual_seed(0)
    head = Ensemble().add(UNetDecoder())
    assert update_usable(head, frames, TrainConfig()) >= 6.0 and not head.usable
    _, a = _run(encoder, frames, 5)
    _, b = _run(encoder, frames, 5)
    assert a == b


def test_steps_on_a_random_part_of_the_buffer_learn_and_repeat_exactly():
    """batch_frames draws a different subset each step (so the losses differ from full batches), from a
    generator seeded by the head and the frames, so a run repeats exactly."""
    encoder = FrozenEncoder()
    frames = _frames(encoder, 6, 0)
    _, full = _run(encoder, frames, 25)
    _, a = _run(encoder, frames, 25, batch_frames=3)
    _, b = _run(encoder, frames, 25, batch_frames=3)
    assert a == b and a != full and a[-1] < 0.3 * a[0]
    _, every = _run(encoder, frames, 5, batch_frames=6)
    assert every == full[:5], "a batch of every frame is the full batch"
