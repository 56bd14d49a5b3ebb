"""The command line as a user runs it: preview sheets, the sim benchmark, and clean errors."""

from __future__ import annotations

import json
import subprocess
import sys

import cv2
import pytest

from scenarios.cli import main


def test_preview_writes_a_contact_sheet(tmp_path):
    assert main(["preview", "--biome", "hill", "--seconds", "3", "--out", str(tmp_path)]) == 0
    img = cv2.imread(str(tmp_path / "preview_hill.png"))
    assert img is not None and img.shape[0] > 500 and img.shape[1] > 1000
    assert img.std() > 20


def test_unknown_biome_is_a_clean_error(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "scenarios.cli", "preview", "--biome", "moonscape", "--seconds", "2",
                           "--out", str(tmp_path / "x")], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "moonscape" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "x").exists()


def test_bench_sim_prints_every_figure(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert main(["bench", "sim", "--quick", "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    for key in ("lidar_ms_per_scan", "lidar_mrays_per_s", "mujoco_lidar_ms_per_scan", "mujoco_over_open3d_ratio",
                "render_ms_512x384", "truth_ms_per_frame", "physics_realtime_factor", "world_build_s",
                "peak_rss_mb"):
        assert isinstance(figures[key], int | float) and figures[key] > 0, key
    assert figures.pop("written_by") == "alter-sim"  # the file says who wrote it: --overwrite may replace it
    assert json.loads(capsys.readouterr().out) == figures


@pytest.mark.slow
def test_bench_learn_prints_every_figure(tmp_path):
    out = tmp_path / "learn.json"
    assert main(["bench", "learn", "--quick", "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    for key in ("encoder_ms_per_frame", "train_step_ms_batch10", "infer_ms_per_frame", "cycle_wall_s",
                "peak_rss_mb", "held_out_loss_bf16_training"):
        assert isinstance(figures[key], int | float) and figures[key] > 0, key


@pytest.mark.slow
def test_default_route_is_driven_end_to_end_on_the_trail():
    from sim.drive import Drive, DriveSpec
    from sim.world.world import World, WorldSpec

    world = World(WorldSpec())
    drive = Drive(world, DriveSpec(camera=None, lidar=None, truth=False))
    for _ in drive.run(400.0):
        pass
    assert drive.finished() and not drive.sim.is_rolled()
    assert drive.max_cross_track_m < 1.5
    assert world.spec.route.length_m / drive.sim.time >= 10.0
