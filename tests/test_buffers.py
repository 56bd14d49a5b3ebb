"""Buffers of 10 s: 10 train + 4 val frames, the selection set mixing new and previous validation frames."""

from __future__ import annotations

import numpy as np
import torch

from alter.model.buffers import BufferBuilder
from alter.model.encoded import EncodedFrame


def _frame(t: float) -> EncodedFrame:
    return EncodedFrame(t, [torch.zeros(1)], torch.zeros(1280), torch.zeros(2, 2))


def test_buffers_split_and_mix():
    b = BufferBuilder(rng=np.random.default_rng(0))
    buffers = []
    for k in range(60):  # 1.4 labelled frames per second for 43 s
        t = k / 1.4
        out = b.add(_frame(t), now=t + 5.0)
        if out is not None:
            buffers.append(out)
    assert len(buffers) >= 3
    first, second = buffers[0], buffers[1]
    assert len(first.train) == 10 and len(first.val) == 4
    assert not {f.t for f in first.train} & {f.t for f in first.val}
    assert first.selection_val == first.val
    assert second.selection_val == second.val + first.val
    assert all(f.t > max(g.t for g in first.train) for f in second.train)


def test_split_is_seeded():
    def run(seed):
        b = BufferBuilder(rng=np.random.default_rng(seed))
        for k in range(16):
            out = b.add(_frame(k / 1.4), now=0.0)
            if out is not None:
                return [f.t for f in out.val]
    assert run(1) == run(1) and run(1) != run(2)


def test_reset_starts_a_drive_of_its_own():
    """After ``reset`` (pretraining's next sequence) no buffer holds the previous drive's leftover frames and
    the selection set holds no validation frame of it."""
    b = BufferBuilder(rng=np.random.default_rng(0))
    cut = [b.add(_frame(k / 1.4), now=0.0) for k in range(20)]  # one buffer of 14, six frames left over
    first = next(x for x in cut if x is not None)
    b.reset()
    later = [b.add(_frame(100.0 + k / 1.4), now=0.0) for k in range(14)]
    second = next(x for x in later if x is not None)
    assert all(f.t >= 100.0 for f in second.train + second.val) and second.selection_val == second.val
    assert len(second.train) == 10 and first.val[0] not in second.selection_val
