"""A recorded drive is a sensor log that ``alter`` replays to the very labels a live run makes, and that
pretraining reads; broken logs are refused with a message naming the file."""

from __future__ import annotations

import json
import shutil

import cv2
import numpy as np
import pytest

from alter.learner import LearnerConfig
from alter.log import LogError, SensorLog, labelled_frames
from alter.model.buffers import BufferConfig
from alter.model.encoder import FrozenEncoder
from alter.model.frame_cache import FrameCache, ModelInput
from alter.model.trainer import TrainConfig
from alter.pretrain import pretrain
from scenarios.cli import main
from scenarios.closed_loop import run_drive
from sim.drive import DriveSpec
from sim.recording import record_drive
from sim.sensors.camera import CameraSpec
from sim.vehicle.driver import DriverSpec

SECONDS = 9.0
SPEC = DriveSpec(camera_hz=2.0, camera=CameraSpec(native_width=256, native_height=188, width=128, height=96),
                 driver=DriverSpec(target_speed_mps=8.0), seed=4)


@pytest.fixture(scope="module")
def live_and_log(small_world, tmp_path_factory):
    labels: list = []
    live = run_drive(small_world, SECONDS, {}, SPEC, on_labels=labels.extend)
    path = record_drive(small_world, SPEC, SECONDS, tmp_path_factory.mktemp("logs") / "forest")[0]
    return live, labels, SensorLog(path)


def test_replayed_log_gives_the_live_labels_bit_for_bit(live_and_log):
    live, labels, log = live_and_log
    replayed = list(labelled_frames(log))
    assert len(labels) >= 6 and len(replayed) == len(labels)
    for (image, label), (r_image, r_cost) in zip(labels, replayed, strict=True):
        assert r_image.t == image.t
        assert np.array_equal(r_image.image, image.image)
        assert np.array_equal(r_cost, label.cost, equal_nan=True)
    assert np.isfinite(replayed[-1][1]).mean() > 0.05


def test_log_holds_every_stream_and_the_truth(live_and_log):
    live, _, log = live_and_log
    assert len(log.camera["t"]) == len(live.frames)
    assert np.array_equal(log.camera["T_world_camera"][3], live.frames[3].image.pose_camera_in_world)
    assert len(log.lidar["t_end"]) == round(SECONDS * 10) and len(log.odometry["t"]) == round(SECONDS * 100)
    with np.load(log.path / "truth" / "000003.npz") as truth:
        assert np.array_equal(truth["cost"], live.frames[3].truth.cost, equal_nan=True)
    assert log.meta["classes"]["surface"]["0"] == "trail" and log.meta["truth"]


def test_pretraining_reads_a_log(live_and_log):
    *_, log = live_and_log
    config = LearnerConfig(train=TrainConfig(steps_per_cycle=2), buffers=BufferConfig(period_s=2.0, train_frames=3,
                                                                                      val_frames=1))
    heads = pretrain([labelled_frames(log)], FrameCache(FrozenEncoder(), ModelInput(128, 128)), config)
    assert len(heads) >= 1


def test_broken_logs_are_refused(live_and_log, tmp_path):
    *_, log = live_and_log
    with pytest.raises(LogError, match="no log.json"):
        SensorLog(tmp_path)
    bad = tmp_path / "bad"
    shutil.copytree(log.path, bad, ignore=shutil.ignore_patterns("sweeps", "images", "truth"))
    meta = json.loads((bad / "log.json").read_text())
    (bad / "log.json").write_text(json.dumps(dict(meta, version=9)))
    with pytest.raises(LogError, match="version 9"):
        SensorLog(bad)
    (bad / "log.json").write_text(json.dumps(dict(meta, counts=dict(meta["counts"], lidar=3))))
    with pytest.raises(LogError, match="lidar.npz: t_start has 90 entries, log.json counts 3"):
        SensorLog(bad)
    (bad / "log.json").write_text(json.dumps(meta))
    with pytest.raises(LogError, match="000000.npz: unreadable sweep"):
        next(m for m in SensorLog(bad).messages() if not hasattr(m, "pose_base_in_world"))


def test_record_command_writes_a_log(tmp_path, capsys):
    out = tmp_path / "hill"
    assert main(["record", "--biome", "hill", "--seconds", "1.5", "--out", str(out), "--width", "64",
                 "--height", "48", "--quiet"]) == 0
    assert "3 images, 15 sweeps" in capsys.readouterr().out
    assert len(SensorLog(out).camera["t"]) == 3 and not (tmp_path / "hill.partial").exists()
    assert main(["record", "--biome", "nowhere", "--seconds", "1", "--out", str(tmp_path / "x"), "--quiet"]) == 2
    assert not (tmp_path / "x").exists()


def test_record_under_a_light_preset(tmp_path, capsys):
    """``--light dusk`` records the same drive darker (through the bare framebuffer: a camera's exposure would
    make up for it), and says so in the log's source; a bad preset is refused before anything is written."""
    means = {}
    for light in (None, "dusk"):
        out = tmp_path / str(light)
        flags = [] if light is None else ["--light", light]
        assert main(["record", "--biome", "hill", "--seconds", "1", "--out", str(out), "--width", "64", "--height",
                     "48", "--no-truth", "--quiet", "--camera", "ideal", *flags]) == 0
        log = SensorLog(out)
        assert log.meta["source"]["light"] == light
        means[light] = np.mean([log.image(i).image.mean() for i in range(len(log.camera["t"]))])
    assert means["dusk"] < 0.6 * means[None]
    assert main(["record", "--biome", "hill", "--seconds", "1", "--out", str(tmp_path / "x"), "--light", "noon",
                 "--quiet"]) == 2
    assert "--light 'noon': neither a bundled preset" in capsys.readouterr().err
    assert main(["record", "--biome", "hill", "--seconds", "1", "--out", str(tmp_path / "x"), "--camera", "nope",
                 "--quiet"]) == 2
    assert "--camera: " in capsys.readouterr().err and not (tmp_path / "x").exists()
    assert not (tmp_path / "x").exists()


def test_distances_tell_a_log_from_its_blacked_out_copy(live_and_log, tmp_path, capsys):
    """Model selection's view of two logs: a log's windows lie close to its own bank, a black camera far past
    CD_LiDAR, so it would fall back; the JSON holds the same table."""
    *_, log = live_and_log
    black = tmp_path / "black"
    shutil.copytree(log.path, black, ignore=shutil.ignore_patterns("sweeps", "truth"))
    for png in (black / "images").glob("*.png"):
        cv2.imwrite(str(png), np.zeros((96, 128, 3), np.uint8))
    out = tmp_path / "d.json"
    assert main(["distances", str(log.path), str(black), "--window", "4", "--step", "2", "--width", "128",
                 "--height", "128", "--json", str(out), "--quiet"]) == 0
    assert "| forest | " in capsys.readouterr().out
    table = json.loads(out.read_text())["distances"]
    assert table["forest"]["forest"]["max"] < 0.2
    assert table["black"]["forest"]["min"] > 0.75 and table["forest"]["black"]["min"] > 0.75
    assert table["black"]["black"]["max"] < 1e-5
    assert main(["distances", str(tmp_path / "nowhere"), "--quiet"]) == 2


def test_distances_plot_the_matrix(live_and_log, tmp_path, capsys):
    """``--plot`` draws the matrix; it is replaced only with --overwrite, and a PNG alter-sim did not write
    never."""
    *_, log = live_and_log
    plot = tmp_path / "m.png"
    argv = ["distances", str(log.path), "--window", "4", "--width", "128", "--height", "128", "--quiet", "--plot",
            str(plot)]
    assert main(argv) == 0
    image = cv2.imread(str(plot))
    assert image is not None and image.shape[0] > 150 and image.std() > 10
    assert main(argv) == 2 and "--overwrite" in capsys.readouterr().err
    assert main([*argv, "--overwrite"]) == 0
    cv2.imwrite(str(plot), image)  # the same picture, written by someone else
    assert main([*argv, "--overwrite"]) == 2 and "not written by alter-sim" in capsys.readouterr().err
