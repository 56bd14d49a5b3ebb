"""Checkpoints round-trip exactly, and a corrupt, foreign, stale or mismatched file fails with a clear error."""

from __future__ import annotations

import pytest
import torch

from alter.model.checkpoint import VERSION, CheckpointError, load_heads, save_heads
from alter.model.decoder import UNetDecoder
from alter.model.ensemble import Ensemble

WIDTHS = (24, 16, 16, 8)


def _heads():
    torch.manual_seed(0)
    ens = Ensemble()
    a = ens.add(UNetDecoder(WIDTHS), bank=torch.rand(3, 1280), usable=True)
    b = ens.add(UNetDecoder(WIDTHS), bank=torch.rand(5, 1280), usable=False)
    return [a, b]


def test_round_trip_restores_weights_banks_and_flags(tmp_path):
    heads = _heads()
    path = tmp_path / "heads.pt"
    save_heads(path, heads, WIDTHS, (256, 192), {"trained_on": ["forest_seq1"]})
    loaded, meta = load_heads(path, WIDTHS, (256, 192))
    assert meta == {"trained_on": ["forest_seq1"]}
    assert [h.id for h in loaded] == [0, 1] and [h.usable for h in loaded] == [True, False]
    for h, g in zip(heads, loaded, strict=True):
        torch.testing.assert_close(h.bank, g.bank, rtol=0, atol=0)
        for (k, v), (k2, v2) in zip(h.decoder.state_dict().items(), g.decoder.state_dict().items(), strict=True):
            assert k == k2 and torch.equal(v, v2)
    assert not list(tmp_path.glob("*.tmp*")), "the atomic write leaves no temporary file"


def test_corrupt_and_foreign_files_are_refused(tmp_path):
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"\x00\x01not a checkpoint" * 10)
    with pytest.raises(CheckpointError, match="corrupt"):
        load_heads(junk, WIDTHS, (256, 192))
    truncated = tmp_path / "cut.pt"
    save_heads(truncated, _heads(), WIDTHS, (256, 192))
    truncated.write_bytes(truncated.read_bytes()[:2000])
    with pytest.raises(CheckpointError, match="corrupt"):
        load_heads(truncated, WIDTHS, (256, 192))
    foreign = tmp_path / "foreign.pt"
    torch.save({"model": 1}, foreign)
    with pytest.raises(CheckpointError, match="not an alter-sim heads file"):
        load_heads(foreign, WIDTHS, (256, 192))
    with pytest.raises(CheckpointError, match="does not exist"):
        load_heads(tmp_path / "missing.pt", WIDTHS, (256, 192))


def test_stale_version_and_other_shapes_are_refused(tmp_path):
    path = tmp_path / "heads.pt"
    save_heads(path, _heads(), WIDTHS, (256, 192))
    with pytest.raises(CheckpointError, match="decoder_widths"):
        load_heads(path, (96, 64, 32, 16), (256, 192))
    with pytest.raises(CheckpointError, match="input_size"):
        load_heads(path, WIDTHS, (512, 384))
    payload = torch.load(path, weights_only=True)
    payload["version"] = VERSION + 1
    torch.save(payload, path)
    with pytest.raises(CheckpointError, match="schema version"):
        load_heads(path, WIDTHS, (256, 192))
