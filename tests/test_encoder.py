"""The pretrained encoder is the real one: its tensors equal the weight file's, and it sees images."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from alter.model.encoder import SKIP_CHANNELS, EncoderWeightsError, FrozenEncoder, normalise, weights_file


@pytest.fixture(scope="module")
def encoder():
    return FrozenEncoder()


def test_loaded_tensors_equal_the_files(encoder):
    state = torch.load(weights_file(), map_location="cpu", weights_only=True)
    mine = {"stem": "_conv_stem", "bn0": "_bn0", "blocks": "_blocks", "head": "_conv_head", "bn1": "_bn1"}
    checked = 0
    for name, tensor in encoder.state_dict().items():
        first, rest = name.split(".", 1)
        key = f"{mine[first]}.{rest}"
        assert torch.equal(tensor, state[key]), key
        checked += 1
    assert checked == len([k for k in state if not k.startswith("_fc")])
    assert not any(p.requires_grad for p in encoder.parameters())
    encoder.train()
    assert not encoder.training


def test_features_shapes_and_embedding(encoder):
    rng = np.random.default_rng(0)
    img = torch.from_numpy(rng.integers(0, 255, (2, 3, 192, 512), dtype=np.uint8))
    feats = encoder(normalise(img))
    assert [f.shape[1] for f in feats] == list(SKIP_CHANNELS)
    assert [f.shape[-1] for f in feats] == [256, 128, 64, 32, 16]
    e = FrozenEncoder.embedding(feats[-1])
    assert torch.allclose(e.norm(dim=1), torch.ones(2), atol=1e-5) and (e >= 0).all()
    black = FrozenEncoder.embedding(encoder(normalise(torch.zeros(1, 3, 192, 512, dtype=torch.uint8)))[-1])
    assert 1 - float((e[:1] * black).sum()) > 0.3  # a black frame is far from a textured one


def test_a_bad_weight_file_fails_clearly(tmp_path):
    bad = tmp_path / "w.pth"
    torch.save({"nonsense": torch.zeros(1)}, bad)
    with pytest.raises(EncoderWeightsError, match="not an EfficientNet-Lite0"):
        FrozenEncoder(bad)
