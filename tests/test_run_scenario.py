"""``alter-sim run`` on a tiny scenario: every method scored, every file of the run directory written, and
the same scenario and seed twice give the same metrics.json (wall times aside)."""

from __future__ import annotations

import json
from types import SimpleNamespace

import cv2
import yaml

from scenarios.cli import main
from scenarios.runner import RunScoring, Timeline
from tests.rrd_reading import entities

TINY = {"name": "tiny", "seed": 2, "route": [{"biome": "forest", "length_m": 120}, {"biome": "hill", "length_m": 80}],
        "speed_mps": 8, "duration_s": 20, "camera": {"width": 256, "height": 192, "hz": 1.4},
        "faults": [{"type": "camera_dropout", "start_s": 12, "end_s": 15}, {"type": "dust", "start_s": 8, "end_s": 11},
                   {"type": "scan_delay", "start_s": 15, "end_s": 17, "delay_s": 0.4}],
        "evaluation": [{"start_s": 6, "end_s": 20}], "training": {"steps_per_cycle": 5}}


def _without_wall_times(metrics: dict) -> str:
    return json.dumps({k: v for k, v in metrics.items() if k not in ("wall_s", "realtime_factor")}, sort_keys=True)


def test_tiny_scenario_writes_a_complete_report_and_repeats_exactly(tmp_path, capsys):
    """Run twice, the second time also written as a Rerun recording: the same metrics (logging only reads), and
    the recording holds every stream of the run."""
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(TINY))
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    assert main(["run", str(path), "--out", str(tmp_path / "again"), "--quiet", "--rerun",
                 str(tmp_path / "run.rrd")]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    again = json.loads((tmp_path / "again" / "metrics.json").read_text())
    assert _without_wall_times(metrics) == _without_wall_times(again), "one scenario and seed, one result"
    _check_recording(tmp_path / "run.rrd", metrics)
    assert metrics["seed"] == 2 and metrics["scenario"]["name"] == "tiny" and metrics["sim_s"] > 19
    assert metrics["realtime_factor"] > 0 and metrics["wall_s"] > 0
    for name in ("alter", "alter_no_ms", "alter_no_adapt", "lidar_only", "adaptive_svm", "ssl_labels"):
        m = metrics["methods"][name]
        for key in ("miou_10", "miou_h", "miou_10_f15", "miou_h_f15", "miou_h_after_f15", "iou_per_class",
                    "miou_by_range", "lidar_fallback_fraction"):
            assert key in m, (name, key)
        assert 0.0 <= m["miou_h"] <= 1.0 and m["frames"] > 5
    assert metrics["methods"]["lidar_only"]["lidar_fallback_fraction"] == 1.0
    assert "time_to_first_usable_head_s" in metrics["methods"]["alter"]
    windows = metrics["faults"]["windows"]
    assert [w["type"] for w in windows] == ["camera_dropout", "dust", "scan_delay"]
    during = windows[0]["during"]["alter"]
    assert during["frames"] >= 3 and during["lidar_fallback_fraction"] is not None
    assert set(windows[0]["switches"]) == {"alter", "alter_no_ms", "alter_no_adapt"}
    assert "rest" in metrics["faults"]
    report = (out / "report.md").read_text()
    assert "Per fault window" in report and "Switches:" in report
    assert "| ALTER |" in report and "LiDAR-only" in report
    for png in ("miou_over_time.png", "source_over_time.png", "samples.png"):
        img = cv2.imread(str(out / png))
        assert img is not None and img.std() > 5, png
    assert "real-time factor" in capsys.readouterr().out


def _check_recording(path, metrics: dict) -> None:
    e = entities(path)
    frames = e["/world/camera/image"]["rows"]
    assert frames == e["/world/camera/truth"]["rows"] and abs(frames - TINY["duration_s"] * 1.4) <= 1
    online = [m for m in metrics["methods"] if m != "ssl_labels"]
    for m in online:
        for entity in (f"/world/camera/prediction/{m}", f"/predictions/{m}/source", f"/metrics/miou_h/{m}"):
            assert e[entity]["rows"] == frames, entity
    for i, f in enumerate(TINY["faults"]):
        assert e[f"/faults/{i}_{f['type']}"]["rows"] == frames
    assert e["/labels/image"]["rows"] >= 10 and e["/labels/image"]["t"][0] >= 5.0  # labels come 5 s late
    assert e["/world/voxel_cost"]["rows"] >= 3 and e["/world/lidar"]["rows"] == 10 * TINY["duration_s"]
    assert e["/world/lidar"]["t"][1] <= TINY["duration_s"] + 1e-9 and e["/world/terrain"]["static"]


ALL_FAULTS = [("frozen_frame", 2, 4), ("mud", 4, 6), ("heavy_noise", 6, 8), ("glare", 8, 10), ("motion_blur", 10, 12),
              ("water_droplets", 12, 14), ("camera_dropout", 14, 16), ("lidar_dropout", 3, 6), ("dead_rings", 6, 9),
              ("range_noise", 9, 12), ("dust", 12, 14), ("scan_delay", 14, 16), ("odometry_drift", 4, 8),
              ("odometry_jump", 10, 12)]


def test_every_fault_in_one_run_crashes_nothing(tmp_path):
    raw = dict(TINY, name="all_faults", duration_s=18,
               evaluation=[{"start_s": 2, "end_s": 10}, {"start_s": 10, "end_s": 18}],
               faults=[{"type": k, "start_s": a, "end_s": b, "severity": 0.7} for k, a, b in ALL_FAULTS])
    path = tmp_path / "all.yaml"
    path.write_text(yaml.safe_dump(raw))
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert len(metrics["faults"]["windows"]) == len(ALL_FAULTS)
    for name, m in metrics["methods"].items():
        assert m["frames"] > 10 and m["miou_h"] is not None and 0 <= m["miou_h"] <= 1, name
        assert [w["start_s"] for w in m["windows"]] == [2, 10], name
        assert sum(w["frames"] for w in m["windows"]) == m["frames"], name


def test_switches_count_frames_into_the_fault_and_seconds_after_it():
    t = [10.0, 10.7, 11.4, 12.1, 12.9, 13.6, 14.3, 15.0, 15.7]
    tl = Timeline(t=t, source={"alter": ["head 0", "head 0", "head 0", "lidar", "lidar", "lidar", "lidar", "head 1",
                                         "head 1"],
                               "alter_no_ms": ["head 0"] * 9,
                               "alter_no_adapt": ["head 0"] * 2 + ["lidar"] * 7})
    got = RunScoring.switches(SimpleNamespace(timeline=tl), 11.0, 14.0)
    assert got["alter"] == {"lidar_from_frame": 2, "visual_head_after_s": 1.0}
    assert got["alter_no_ms"] == {"lidar_from_frame": None, "visual_head_after_s": 0.3}
    assert got["alter_no_adapt"] == {"lidar_from_frame": 1, "visual_head_after_s": None}
