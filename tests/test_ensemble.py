"""Model selection on embeddings: new heads for new scenes, re-selection on return, LRU, LiDAR fallback."""

from __future__ import annotations

import torch

from alter.model.decoder import UNetDecoder
from alter.model.ensemble import Ensemble, EnsembleConfig, cosine_distance


def _scene(seed: int, n: int = 4) -> torch.Tensor:
    """Embeddings of one 'scene': a shared non-negative direction plus small per-frame noise."""
    g = torch.Generator().manual_seed(seed)
    base = torch.rand(1280, generator=g) ** 4
    e = (base + 0.02 * torch.rand(n, 1280, generator=g)).clamp_min(0)
    return e / e.norm(dim=1, keepdim=True)


def test_distance_is_zero_to_itself_and_large_to_another_scene():
    a, b = _scene(1), _scene(2)
    assert cosine_distance(a, a) < 1e-6
    assert cosine_distance(a, b) > 0.45


def test_new_scene_gets_a_new_head_and_the_old_one_is_reselected():
    ens = Ensemble(EnsembleConfig())
    forest, hill = _scene(1), _scene(2)
    first = ens.add(UNetDecoder(), bank=forest, usable=True)
    head, new = ens.for_training(_scene(1), now=1.0)
    assert head is first and not new
    head, new = ens.for_training(hill, now=2.0)
    assert new and head is not first and not head.usable and len(head.bank) == 0
    head.remember(hill, 100)
    back, new = ens.for_training(forest, now=3.0)
    assert back is first and not new


def test_inference_falls_back_to_lidar_when_far_or_unusable():
    ens = Ensemble(EnsembleConfig())
    forest = _scene(1)
    head = ens.add(UNetDecoder(), bank=forest, usable=True, publish=True)
    assert ens.for_inference(forest, 1.0) is head
    black = torch.zeros(3, 1280)
    black[:, 0] = 1.0  # one dead-channel direction, as a black frame gives
    assert ens.for_inference(black, 2.0) is None
    head.usable = False
    assert ens.for_inference(forest, 3.0) is head, "inference sees the published head until republished"
    head.published = head.snapshot()
    assert ens.for_inference(forest, 4.0) is None
    assert ens.for_inference(black, 5.0, fallback=False) is head, "without the fallback the head serves anyway"


def test_capacity_drops_the_least_recently_used():
    ens = Ensemble(EnsembleConfig(capacity=2))
    a = ens.add(UNetDecoder(), bank=_scene(1), now=0.0)
    b = ens.add(UNetDecoder(), bank=_scene(2), now=1.0)
    a.last_used = 5.0
    ens.add(UNetDecoder(), bank=_scene(3), now=6.0)
    assert a in ens.heads and b not in ens.heads and len(ens.heads) == 2


def test_serving_the_latest_head_ignores_which_head_lies_nearest():
    """The ablation ``serve="latest"``: the head published last serves, however near another head lies, until
    another head is published; it still falls back to LiDAR where that head lies beyond CD_LiDAR."""
    ens = Ensemble(EnsembleConfig(cd_lidar=0.9))
    forest, hill = _scene(1), _scene(2)
    a = ens.add(UNetDecoder(), bank=forest, usable=True, publish=True)
    b = ens.add(UNetDecoder(), bank=hill, usable=True, publish=True)
    assert ens.for_inference(forest, 1.0) is a and ens.for_inference(hill, 1.0) is b
    assert ens.for_inference(forest, 2.0, serve="latest") is b
    ens.publish(a, a.snapshot())
    assert ens.latest is a and ens.for_inference(hill, 3.0, serve="latest") is a
    black = torch.zeros(3, 1280)
    black[:, 0] = 1.0
    assert ens.for_inference(black, 4.0, serve="latest") is None


def test_lidar_beyond_cd_new_leaves_an_environment_no_head_knows_to_lidar():
    """Past CD_new from every head (training would make a new head there) the variant serves LiDAR; between
    CD_new and CD_LiDAR the paper's rule serves the nearest head."""
    forest = _scene(1)
    ens = Ensemble(EnsembleConfig(cd_new=0.05, cd_lidar=0.9))
    head = ens.add(UNetDecoder(), bank=forest, usable=True, publish=True)
    mixed = torch.cat([forest[:2], _scene(2)[:2]])
    d = cosine_distance(mixed, forest)
    assert 0.05 < d < 0.9, d
    assert ens.for_inference(mixed, 1.0) is head
    assert ens.for_inference(mixed, 2.0, lidar_beyond="cd_new") is None
    assert ens.for_inference(forest, 3.0, lidar_beyond="cd_new") is head
