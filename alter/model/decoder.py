"""The trainable part of each ensemble member: a lean U-Net decoder on the frozen encoder's skip features,
regressing the traversability cost (0-10) per pixel.

Each stage upsamples by 2, concatenates the skip of that stride and applies one 3x3 conv-BN-ReLU; the cost
is predicted at the last stage's stride (2 with four stages, 4 with three) and upsampled bilinearly to the
input (the full-resolution stage dominates CPU time and adds little to a cost map). Output is linear,
clamped to [0, 10] only at inference.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from alter.model.encoder import SKIP_CHANNELS
from alter.model.shape import DEFAULT_WIDTHS

__all__ = ["DEFAULT_WIDTHS", "SkipStage", "UNetDecoder", "check_widths"]


class SkipStage(nn.Sequential):
    """3x3 conv of (upsampled x, skip) -> BN -> ReLU. The convolution is one weight over both inputs (the
    concatenation's), applied as the sum of its two slices: the same function and weight gradient, without
    the input gradient of the frozen skip that a convolution of the concatenation would compute."""

    def __init__(self, cin: int, cskip: int, cout: int) -> None:
        super().__init__(nn.Conv2d(cin + cskip, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout),
                         nn.ReLU(inplace=True))
        self.cin = cin

    def forward(self, x: torch.Tensor, skip: torch.Tensor) -> torch.Tensor:  # type: ignore[override]
        conv, bn, relu = self
        w = conv.weight
        y = F.conv2d(x, w[:, : self.cin], padding=1) + F.conv2d(skip, w[:, self.cin:], padding=1)
        return relu(bn(y))


def check_widths(widths: tuple[int, ...]) -> None:
    """One to four positive channel counts (the stride-16 stage first)."""
    if not 1 <= len(widths) <= 4 or any(int(w) != w or w < 1 for w in widths):
        raise ValueError(f"decoder widths must be 1 to 4 positive integers (stride 16 first), got {list(widths)}")


class UNetDecoder(nn.Module):
    """Skip features [s2, s4, s8, s16, s32] -> cost (B,1,H,W) at the input resolution (2x the s2 map)."""

    def __init__(self, widths: tuple[int, ...] = DEFAULT_WIDTHS) -> None:
        super().__init__()
        check_widths(widths)
        s2, s4, s8, s16, s32 = SKIP_CHANNELS
        self.bottleneck = nn.Sequential(nn.Conv2d(s32, widths[0], 1, bias=False), nn.BatchNorm2d(widths[0]),
                                        nn.ReLU(inplace=True))
        skips = (s16, s8, s4, s2)[: len(widths)]
        cins = (widths[0],) + tuple(widths[:-1])
        self.stages = nn.ModuleList(SkipStage(ci, sk, co) for ci, sk, co in zip(cins, skips, widths, strict=True))
        self.head = nn.Conv2d(widths[-1], 1, 3, padding=1)
        self.out_stride = 2 ** (5 - len(widths))
        """The stride of the predicted map, upsampled to the input."""

    def forward(self, feats: list[torch.Tensor]) -> torch.Tensor:
        if not torch.is_autocast_enabled(feats[0].device.type):
            feats = [f.to(self.head.weight.dtype) for f in feats]  # bf16 cached features, fp32 weights
        x = self.bottleneck(feats[4])
        for stage, skip in zip(self.stages, (feats[3], feats[2], feats[1], feats[0]), strict=False):
            x = stage(F.interpolate(x, size=skip.shape[-2:], mode="nearest"), skip)
        out = self.head(x)
        return F.interpolate(out, scale_factor=float(self.out_stride), mode="bilinear", align_corners=False)

    @torch.no_grad()
    def predict(self, feats: list[torch.Tensor]) -> torch.Tensor:
        """Cost in [0, 10] (B,H,W), in eval mode."""
        was = self.training
        self.eval()
        out = self.forward(feats).clamp(0.0, 10.0)[:, 0]
        self.train(was)
        return out
