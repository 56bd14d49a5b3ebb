"""Returns to a biome: the head that served there before, and how soon it serves again."""

from __future__ import annotations

from scenarios.returns import dominant_head, returns


def test_the_earlier_segments_head_is_found_again_and_timed_from_entry():
    # forest (head 0 mostly), hill (head 1), forest again: head 1 lingers two frames, then head 0
    sources = ["lidar", "head 0", "head 0", "head 1", "head 1", "head 1", "head 1", "head 1", "head 0", "head 0"]
    segment = [0, 0, 0, 1, 1, 1, 2, 2, 2, 2]
    t = [0.7 * k for k in range(10)]
    (back,) = returns(t, segment, sources, ["forest", "hill", "forest"])
    assert back["segment"] == 2 and back["biome"] == "forest" and back["head"] == "head 0"
    assert back["served_at_frame"] == 3 and abs(back["served_after_s"] - 1.4) < 1e-9


def test_no_return_without_a_repeated_biome_and_none_when_the_head_never_serves():
    assert returns([0.0, 1.0], [0, 1], ["head 0", "head 1"], ["forest", "hill"]) == []
    (back,) = returns([0.0, 1.0, 2.0], [0, 1, 2], ["head 0", "head 1", "lidar"], ["forest", "hill", "forest"])
    assert back["served_at_frame"] is None and back["served_after_s"] is None
    assert dominant_head(["lidar", "lidar"]) is None
