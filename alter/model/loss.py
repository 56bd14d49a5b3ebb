"""The training loss: MSE over labelled pixels only, weighted by median frequency balancing over the cost
ranges low [0, 2.5), medium [2.5, 7.5) and high [7.5, 10] (SegNet's definition, on labelled pixels)."""

from __future__ import annotations

import torch

EDGES = (2.5, 7.5)


def cost_bins(target: torch.Tensor) -> torch.Tensor:
    """0 / 1 / 2 for low / medium / high (NaN targets give 0 and must be masked)."""
    return torch.bucketize(torch.nan_to_num(target), torch.tensor(EDGES, device=target.device), right=True)


def mfb_weights(target: torch.Tensor) -> torch.Tensor:
    """(3,) weights: freq_c = pixels of c / labelled pixels of the frames containing c; w_c = median / freq_c.
    Absent classes get weight 0. ``target`` is (B,H,W) with NaN where unlabelled."""
    mask = torch.isfinite(target)
    bins = cost_bins(target)
    freq = torch.zeros(3, dtype=torch.float64)
    for c in range(3):
        per_frame = ((bins == c) & mask).flatten(1).sum(1)
        present = per_frame > 0
        if present.any():
            freq[c] = per_frame.sum() / mask.flatten(1).sum(1)[present].sum()
    seen = freq > 0
    w = torch.zeros(3, dtype=torch.float64)
    if seen.any():
        w[seen] = freq[seen].median() / freq[seen]
    return w.float()


def pixel_weights(target: torch.Tensor, weights: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """Each pixel's weight (its class's MFB weight, 0 where unlabelled) and the target with holes as 0: what
    the loss needs of a target, computed once for every step that trains on it."""
    mask = torch.isfinite(target)
    w = (mfb_weights(target) if weights is None else weights).to(target.device)[cost_bins(target)] * mask
    return w, torch.nan_to_num(target)


def weighted_mse(pred: torch.Tensor, w: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """sum(w (pred - y)^2) / sum(w), with ``pixel_weights``' w and y."""
    return (w * (pred - y) ** 2).sum() / w.sum().clamp_min(1e-12)


def masked_mfb_mse(pred: torch.Tensor, target: torch.Tensor, weights: torch.Tensor | None = None) -> torch.Tensor:
    """sum(m w (pred - y)^2) / sum(m w) over labelled pixels; ``pred`` (B,H,W), ``target`` with NaN holes."""
    return weighted_mse(pred, *pixel_weights(target, weights))
