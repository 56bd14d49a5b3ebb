"""``alter-sim record --rerun``: one recording holds the world, the ATV, the camera with its truth, every sweep and
every odometry sample on the sim_time timeline, read back with Rerun's own reader (the run's streams are
checked in tests/test_run_scenario.py, beside the proof that logging changes no metric)."""

from __future__ import annotations

import numpy as np

from scenarios.cli import main
from scenarios.rerun_log import world_points
from sim.drive import Drive, DriveSpec
from sim.sensors.camera import CameraSpec
from sim.world.classes import Surface
from tests.rrd_reading import entities

SECONDS = 3.0


def test_record_writes_every_stream_of_the_drive(tmp_path, capsys):
    path = tmp_path / "drive.rrd"
    assert main(["record", "--biome", "forest", "--seconds", str(SECONDS), "--hz", "2", "--width", "128",
                 "--height", "96", "--rerun", str(path), "--quiet"]) == 0
    assert "ms per simulated second" in capsys.readouterr().out
    e = entities(path)
    for static in ("/world/terrain", "/world/objects", "/world/vehicle/body", "/"):
        assert e[static]["static"], static
    assert {"Mesh3D"} <= e["/world/terrain"]["components"] and "AnnotationContext" in e["/"]["components"]
    counts = {"/world/vehicle": 100 * SECONDS, "/world/lidar": 10 * SECONDS, "/world/camera/image": 2 * SECONDS,
              "/world/camera/truth": 2 * SECONDS}
    for entity, n in counts.items():
        assert e[entity]["rows"] == n, entity
        assert 0 < e[entity]["t"][0] <= e[entity]["t"][1] <= SECONDS + 1e-9, entity
    assert {"Points3D"} <= e["/world/lidar"]["components"] and "Pinhole" in e["/world/camera"]["components"]
    # --overwrite replaces only a recording alter-sim wrote
    assert main(["record", "--biome", "forest", "--seconds", "1", "--rerun", str(path), "--quiet"]) == 2
    other = tmp_path / "other.rrd"
    other.write_bytes(b"RRF2 someone else's recording")
    assert main(["record", "--biome", "forest", "--seconds", "1", "--rerun", str(other), "--overwrite",
                 "--quiet"]) == 2
    assert "not written by alter-sim" in capsys.readouterr().err


def test_sweep_points_land_where_the_world_was_hit(small_world):
    """World-frame points of a real sweep lie on the world's surfaces: the ray caster finds a surface within a few
    centimetres of each, looking down from just above it."""
    drive = Drive(small_world, DriveSpec(camera=CameraSpec(native_width=128, native_height=96, width=128,
                                                           height=96), truth=False, seed=1))
    try:
        scan = next(m for m in drive.run(1.0) if m.sensor == "lidar" and len(m.points_lidar) > 1000)
    finally:
        drive.close()
    pts = world_points(scan)[::50].astype(np.float64)
    ground = scan.truth_surface[::50] == Surface.TRAIL  # bare ground (grass returns lie in its blades)
    origins = pts[ground] + [0.0, 0.0, 0.5]
    t, *_ = small_world.cast(origins, np.tile([0.0, 0.0, -1.0], (len(origins), 1)))
    assert np.median(np.abs(t - 0.5)) < 0.05
