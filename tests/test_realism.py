"""``alter-sim realism``: the colour-only ceiling reads what colour gives away and nothing else; the command
drives both sequences of a biome and writes its figures and sheets; bad flags are refused before any work."""

from __future__ import annotations

import json
import subprocess
import sys

import cv2
import numpy as np

from scenarios.cli import main
from scenarios.colour_ceiling import Sample, colour_ceiling


def _frames(rng: np.random.Generator, colours: np.ndarray, n: int = 4) -> list[Sample]:
    """Frames of three horizontal bands (classes 0, 1, 2, then a sky band), each band's pixels drawn around
    its class's colour."""
    out = []
    for _ in range(n):
        cls = np.repeat(np.array([0, 1, 2, 255], np.uint8), 16)[:, None].repeat(64, 1)
        cls[: 8] = rng.permutation(3)[0]  # the top rows of a frame take a class drawn per frame
        base = colours[np.minimum(cls, 2)]
        img = np.clip(base + rng.normal(0, 12, base.shape), 0, 255).astype(np.uint8)
        out.append(Sample(img, np.vstack([cls[:32], np.full((32, 64), 255, np.uint8)])))
    return out


def test_distinct_colours_are_read_and_shared_colours_are_not():
    rng = np.random.default_rng(0)
    distinct = np.array([[150, 110, 70], [70, 160, 60], [30, 70, 30]], float)
    high = colour_ceiling(_frames(rng, distinct), _frames(rng, distinct))
    assert high.miou > 0.95
    shared = np.array([[100, 120, 70]] * 3, float)
    low = colour_ceiling(_frames(rng, shared), _frames(rng, shared))
    assert low.miou < 0.5
    assert low.test_frames == 4 and low.test_pixels == 4 * 32 * 64  # the top half, no sky in it


def test_realism_writes_its_figures_and_sheets(tmp_path):
    out = tmp_path / "r"
    assert main(["realism", "--biome", "forest", "--seconds", "3", "--width", "256", "--height", "192",
                 "--out", str(out)]) == 0
    doc = json.loads((out / "realism.json").read_text())
    (row,) = doc["rows"]
    assert row["biome"] == "forest" and row["frames"] == [6, 6]
    assert 0.0 <= row["colour_ceiling"]["miou"] <= 1.0 and 0.0 <= row["trail_in_shade"] <= 1.0
    assert 0.0 <= row["seq2_to_seq1_distance"] <= 1.0 and row["render_ms"] > 0
    assert "| forest | own sky |" in (out / "realism.md").read_text()
    sheet = cv2.imread(str(out / "samples_forest.jpg"))
    assert sheet is not None and sheet.std() > 10


def test_a_size_the_model_cannot_take_is_refused_before_any_work(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "scenarios.cli", "realism", "--biome", "forest", "--width", "300",
                           "--out", str(tmp_path / "x")], capture_output=True, text=True)
    assert proc.returncode == 2 and "--width 300" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()
