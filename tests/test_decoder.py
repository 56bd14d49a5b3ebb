"""The decoder learns from labelled pixels only, with median-frequency-balanced weights."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from alter.model.decoder import SkipStage, UNetDecoder
from alter.model.encoder import SKIP_CHANNELS, FrozenEncoder, normalise
from alter.model.loss import masked_mfb_mse, mfb_weights


def test_mfb_weights_follow_segnet():
    y = torch.full((2, 4, 4), float("nan"))
    y[0, :2] = 1.0  # 8 low pixels
    y[0, 2, :2] = 5.0  # 2 medium
    y[1, :1] = 9.0  # 4 high, frame 1 only
    w = mfb_weights(y)
    freq = torch.tensor([8 / 10, 2 / 10, 4 / 4])
    assert torch.allclose(w, freq.median() / freq)


def test_unlabelled_pixels_do_not_count():
    pred = torch.zeros(1, 2, 2)
    y = torch.tensor([[[1.0, float("nan")], [float("nan"), float("nan")]]])
    assert float(masked_mfb_mse(pred, y)) == 1.0


def test_decoder_fits_a_labelled_image():
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    img = rng.integers(0, 255, (2, 3, 64, 128), dtype=np.uint8)
    img[:, :, 32:] = 60  # a dark lower half, labelled low; the textured top half high
    feats = FrozenEncoder()(normalise(torch.from_numpy(img)))
    y = torch.full((2, 64, 128), float("nan"))
    y[:, 36:] = 1.0
    y[:, :28] = 9.0
    dec = UNetDecoder()
    opt = torch.optim.Adam(dec.parameters(), lr=3e-3)
    losses = []
    for _ in range(40):
        opt.zero_grad()
        loss = masked_mfb_mse(dec(feats)[:, 0], y)
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert losses[-1] < 0.2 * losses[0]
    pred = dec.predict(feats)
    assert pred.shape == (2, 64, 128) and float(pred.min()) >= 0 and float(pred.max()) <= 10
    assert float(pred[:, 40:].mean()) < 3.0 < 7.0 < float(pred[:, :20].mean())


def test_skip_stage_is_the_convolution_of_the_concatenation():
    """The split convolution computes the concatenation's function and weight gradient, and no gradient
    reaches the frozen skip."""
    torch.manual_seed(0)
    stage = SkipStage(6, 4, 5).double()
    x = torch.randn(2, 6, 8, 12, dtype=torch.float64, requires_grad=True)
    skip = torch.randn(2, 4, 8, 12, dtype=torch.float64)
    conv, bn, _ = stage
    ref = torch.relu(bn(F.conv2d(torch.cat([x, skip], 1), conv.weight, padding=1)))
    (gw_ref, gx_ref) = torch.autograd.grad(ref.square().sum(), (conv.weight, x))
    out = stage(x, skip)
    gw, gx = torch.autograd.grad(out.square().sum(), (conv.weight, x))
    assert torch.allclose(out, ref) and torch.allclose(gw, gw_ref) and torch.allclose(gx, gx_ref)
    assert not skip.requires_grad and skip.grad is None


@pytest.mark.parametrize(("widths", "stride"), [((96, 64, 32, 16), 2), ((96, 64, 32), 4)])
def test_fewer_stages_predict_at_a_coarser_stride(widths, stride):
    feats = [torch.randn(1, c, 64 // s, 128 // s) for c, s in zip(SKIP_CHANNELS, (2, 4, 8, 16, 32), strict=True)]
    dec = UNetDecoder(widths)
    assert dec.out_stride == stride and dec(feats).shape == (1, 1, 64, 128)


@pytest.mark.parametrize("widths", [(), (96, 64, 32, 16, 8), (96, 0), (96, 2.5)])
def test_bad_widths_are_refused(widths):
    with pytest.raises(ValueError, match="decoder widths"):
        UNetDecoder(widths)
