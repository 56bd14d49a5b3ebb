"""A frame as the model sees it: the frozen encoder's features and embedding, computed once per frame and
cached (``frame_cache.py``), and its label once it has one; shared by inference and training."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from alter.model.encoder import FrozenEncoder, normalise


@dataclass
class EncodedFrame:
    """One frame's cached encoder features (list of (C,h,w)), embedding (1280,) and label (H,W, NaN holes)."""

    t: float
    feats: list[torch.Tensor]
    embedding: torch.Tensor
    label: torch.Tensor | None = None


@torch.no_grad()
def encode(encoder: FrozenEncoder, images: np.ndarray) -> tuple[list[torch.Tensor], torch.Tensor]:
    """(B,H,W,3) uint8 top-half crops -> batched features and (B,1280) embeddings."""
    device = next(encoder.parameters()).device
    x = torch.from_numpy(np.ascontiguousarray(images)).permute(0, 3, 1, 2).to(device)
    feats = encoder(normalise(x))
    return feats, FrozenEncoder.embedding(feats[-1])
