"""The trainable part of each ensemble member: a lean U-Net decoder on the frozen encoder's skip features,
regressing the traversability cost (0-10) per pixel.

Each stage upsamples by 2, concatenates the skip of that stride and applies one 3x3 conv-BN-ReLU; the cost
is predicted at stride 2 and upsampled bilinearly (the full-resolution stage dominates CPU time and adds
little to a cost map). Output is linear, clamped to [0, 10] only at inference.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from alter.model.encoder import SKIP_CHANNELS

DEFAULT_WIDTHS = (96, 64, 32, 16)
"""Channels after the stride-16, 8, 4 and 2 stages."""


def _conv(cin: int, cout: int) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class UNetDecoder(nn.Module):
    """Skip features [s2, s4, s8, s16, s32] -> cost (B,1,H,W) at the input resolution (2x the s2 map)."""

    def __init__(self, widths: tuple[int, int, int, int] = DEFAULT_WIDTHS) -> None:
        super().__init__()
        s2, s4, s8, s16, s32 = SKIP_CHANNELS
        self.bottleneck = nn.Sequential(nn.Conv2d(s32, widths[0], 1, bias=False), nn.BatchNorm2d(widths[0]),
                                        nn.ReLU(inplace=True))
        skips = (s16, s8, s4, s2)
        cins = (widths[0],) + widths[:-1]
        self.stages = nn.ModuleList(_conv(ci + sk, co) for ci, sk, co in zip(cins, skips, widths, strict=True))
        self.head = nn.Conv2d(widths[-1], 1, 3, padding=1)

    def forward(self, feats: list[torch.Tensor]) -> torch.Tensor:
        if not torch.is_autocast_enabled(feats[0].device.type):
            feats = [f.to(self.head.weight.dtype) for f in feats]  # bf16 cached features, fp32 weights
        x = self.bottleneck(feats[4])
        for stage, skip in zip(self.stages, (feats[3], feats[2], feats[1], feats[0]), strict=True):
            x = F.interpolate(x, size=skip.shape[-2:], mode="nearest")
            x = stage(torch.cat([x, skip], dim=1))
        out = self.head(x)
        return F.interpolate(out, scale_factor=2.0, mode="bilinear", align_corners=False)

    @torch.no_grad()
    def predict(self, feats: list[torch.Tensor]) -> torch.Tensor:
        """Cost in [0, 10] (B,H,W), in eval mode."""
        was = self.training
        self.eval()
        out = self.forward(feats).clamp(0.0, 10.0)[:, 0]
        self.train(was)
        return out
