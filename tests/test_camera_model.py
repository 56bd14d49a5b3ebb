"""The camera after the lens and the sun's shade: exposure follows the scene with its lag, noise and the colour
cast come from the camera's generator, the motion field points the right way, profiles are checked as data,
and a drive through the ``atv`` profile draws shade where the ``ideal`` framebuffer has none."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from scenarios.schema import ScenarioError, load_scenario
from scenarios.world_setup import drive_spec_for
from sim.drive import Drive, DriveSpec
from sim.sensors.camera import CameraSpec
from sim.sensors.camera_isp import CameraIsp, motion_flow
from sim.sensors.camera_profile import CameraProfileError, bundled_profiles, load_profile, profile_path

ATV = load_profile("atv")
EXPOSURE_ONLY = ATV.model_copy(update=dict(
    shadows=None, white_balance=None, vignetting=0.0, lens_blur_px=0.0, shutter_s=0.0, read_noise=0.0,
    shot_noise=0.0, jpeg_quality=0))


def _grey(level: int) -> np.ndarray:
    return np.full((48, 64, 3), level, np.uint8)


def test_exposure_brings_the_scene_to_its_target_and_lags_behind_a_change():
    isp = CameraIsp(EXPOSURE_ONLY, np.random.default_rng(0))
    bright = [isp.process(_grey(200), t).mean() for t in (0.0, 0.7, 1.4)]
    target = EXPOSURE_ONLY.exposure.target ** (1 / 2.2) * 255
    assert bright[0] == pytest.approx(target, abs=3)  # a camera that was running meets its first frame converged
    dark = [isp.process(_grey(60), t).mean() for t in (2.1, 2.8, 3.5, 8.0, 8.7)]  # into the shade
    assert dark[0] < dark[1] < dark[2] < target  # under-exposed, then catching up frame by frame
    assert dark[-1] == pytest.approx(target, abs=3)


def test_exposure_stays_within_its_range():
    isp = CameraIsp(EXPOSURE_ONLY, np.random.default_rng(0))
    lo, hi = EXPOSURE_ONLY.exposure.ev_range
    out = isp.process(_grey(2), 0.0)
    assert isp.log_gain == pytest.approx(hi * np.log(2))
    assert out.mean() < 20  # night stays dark: the gain is capped


def test_noise_and_cast_are_the_generators_and_only_theirs():
    a = CameraIsp(ATV, np.random.default_rng(5)).process(_grey(120), 0.0)
    b = CameraIsp(ATV, np.random.default_rng(5)).process(_grey(120), 0.0)
    c = CameraIsp(ATV, np.random.default_rng(6)).process(_grey(120), 0.0)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert a.std() > 0.5  # noise and vignetting make a flat grey render vary


def test_the_motion_field_streams_out_from_ahead_and_sideways_when_turning():
    K = np.array([[100.0, 0, 32], [0, 100.0, 24], [0, 0, 1]])
    depth = np.full((48, 64), 10.0, np.float32)
    forward = motion_flow(depth, K, np.array([0, 0, 10.0]), np.zeros(3), 0.01)
    assert forward[24, 60, 0] > 0 and forward[24, 2, 0] < 0 and forward[46, 32, 1] > 0
    assert np.abs(forward[24, 32]).max() < 0.05  # the focus of expansion does not move
    turning = motion_flow(np.full((48, 64), np.inf, np.float32), K, np.zeros(3), np.array([0, 1.0, 0]), 0.01)
    assert turning[24, 32, 0] == pytest.approx(-1.0, rel=0.01)  # yawing right (+y down axis) moves the sky left


def test_bundled_profiles_load_and_a_bad_one_names_its_field(tmp_path):
    assert {"ideal", "atv"} <= set(bundled_profiles())
    assert not load_profile("ideal").processes and load_profile("ideal").shadows is None
    raw = yaml.safe_load(profile_path("atv").read_text())
    raw["exposure"]["ev_range"] = [3.0, -1.0]
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(raw))
    with pytest.raises(CameraProfileError, match="bad.yaml.*ev_range"):
        load_profile(str(bad))
    scenario = tmp_path / "s.yaml"
    scenario.write_text("name: s\nroute: [{biome: forest, length_m: 200}]\nevaluation: [{start_s: 0, end_s: 10}]\n"
                        "camera: {profile: atv}\n")
    assert drive_spec_for(load_scenario(scenario)).camera.profile == "atv"
    with pytest.raises(ScenarioError, match="camera.profile.*nope"):
        load_scenario(scenario, overrides={"camera": {"profile": "nope"}})


@pytest.fixture(scope="module")
def two_renders(small_world):
    """The same view of the small world through the ideal framebuffer and the atv camera."""
    out = {}
    for name in ("ideal", "atv"):
        drive = Drive(small_world, DriveSpec(camera=CameraSpec.for_output(256, 192, name), lidar=None, truth=False,
                                             camera_hz=1.0))
        try:
            for _ in drive.run(3.0):
                pass
            out[name] = (drive.camera.render().image, drive.camera.render().image)
        finally:
            drive.close()
    return out


def test_the_atv_camera_differs_from_the_framebuffer_and_is_noisy_frame_to_frame(two_renders):
    ideal, atv = two_renders["ideal"], two_renders["atv"]
    assert np.array_equal(ideal[0], ideal[1])  # the framebuffer is the same twice
    assert not np.array_equal(atv[0], atv[1])  # a real sensor's noise is not
    assert np.abs(atv[0].astype(int) - ideal[0]).mean() > 3
