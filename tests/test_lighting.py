"""Light and weather as timeline events: the schedule's arithmetic, the checks of its inputs, and the camera
rendering under it (darker at dusk, fogged in fog, the same bit for bit when no event changes the light)."""

from __future__ import annotations

import numpy as np
import pytest

from scenarios.schema import ScenarioError, load_scenario
from scenarios.world_setup import drive_spec_for
from sim.drive import Drive, DriveSpec
from sim.mjscene import sky_gradient_weights
from sim.sensors.camera import CameraSpec
from sim.world.biome import load_biome
from sim.world.lighting import LightEvent, LightSchedule, bundled_presets, load_preset, validate_light_spec

FOREST_SKY = load_biome("forest").sky
SMALL_CAMERA = CameraSpec.for_output(128, 96, "ideal")
"""The bare framebuffer: what the light does, without a camera's exposure making up for it."""


def test_schedule_ramps_from_the_light_of_its_start():
    dusk = load_preset("dusk")
    s = LightSchedule(FOREST_SKY, (LightEvent(10.0, 10.0, "dusk"), LightEvent(30.0, 0.0, "base")))
    assert s.at(0.0) == FOREST_SKY and s.at(9.99) == FOREST_SKY
    mid = s.at(15.0)
    assert mid.sun_elevation_deg == pytest.approx((FOREST_SKY.sun_elevation_deg + dusk["sun_elevation_deg"]) / 2)
    assert mid.sun_color == pytest.approx(tuple((np.array(FOREST_SKY.sun_color) + dusk["sun_color"]) / 2))
    assert s.at(25.0).sun_elevation_deg == dusk["sun_elevation_deg"]
    assert s.at(25.0).sun_azimuth_deg == FOREST_SKY.sun_azimuth_deg  # a field the preset leaves alone
    assert s.at(30.0) == FOREST_SKY  # "base" returns to the drive's starting light


def test_an_event_during_a_ramp_starts_from_the_light_of_that_moment():
    s = LightSchedule(FOREST_SKY, (LightEvent(0.0, 10.0, None, (("sun_elevation_deg", 10.0),)),
                                   LightEvent(5.0, 5.0, None, (("sun_elevation_deg", 80.0),))))
    start = (FOREST_SKY.sun_elevation_deg + 10.0) / 2  # halfway down when the second event starts
    assert s.at(5.0).sun_elevation_deg == pytest.approx(start)
    assert s.at(7.5).sun_elevation_deg == pytest.approx((start + 80.0) / 2)
    assert s.at(100.0).sun_elevation_deg == 80.0


@pytest.mark.parametrize("spec, message", [
    ({"at_s": 1}, "names neither a preset nor a sky field"),
    ({"at_s": 1, "preset": "dawn"}, "neither a bundled preset"),
    ({"at_s": 1, "preset": "fog", "colour": 1}, "unknown field 'colour'"),
    ({"at_s": -1, "preset": "fog"}, r"light\[0\].at_s: must be a finite number >= 0"),
    ({"at_s": 1, "preset": "fog", "ramp_s": float("nan")}, "ramp_s"),
    ("fog", "must be a dict"),
])
def test_bad_light_events_name_the_field(spec, message):
    with pytest.raises(ValueError, match=message):
        LightSchedule.from_specs(FOREST_SKY, [spec])


def test_a_sky_out_of_range_names_the_event_and_field():
    with pytest.raises(ValueError, match=r"light\[1\]: the sky it makes at 2 s: haze_end_m must exceed"):
        LightSchedule.from_specs(FOREST_SKY, [{"at_s": 5, "preset": "fog"}, {"at_s": 2, "haze_end_m": 10}])
    with pytest.raises(ValueError, match=r"sun_color.0"):
        LightSchedule.from_specs(FOREST_SKY, [{"at_s": 0, "sun_color": [2, 0, 0]}])


def test_every_bundled_preset_makes_a_valid_sky():
    for name in bundled_presets():
        LightSchedule(FOREST_SKY, (validate_light_spec({"at_s": 0, "preset": name}),)).at(1.0)


def test_scenario_light_events_reach_the_drive(tmp_path):
    path = tmp_path / "light.yaml"
    path.write_text("name: light\nroute: [{biome: forest, length_m: 200}]\nevaluation: [{start_s: 0, end_s: 10}]\n"
                    "light: [{at_s: 5, ramp_s: 2, preset: dusk}, {at_s: 8, haze_end_m: 90}]\n")
    spec = drive_spec_for(load_scenario(path))
    assert [(e.at_s, e.preset) for e in spec.light] == [(5.0, "dusk"), (8.0, None)]
    with pytest.raises(ScenarioError, match=r"light\[0\]: starts at 50.0 s, after the run's"):
        load_scenario(path, overrides={"light": [{"at_s": 50, "preset": "fog"}]})
    with pytest.raises(ScenarioError, match=r"light\[0\].preset 'noon'"):
        load_scenario(path, overrides={"light": [{"at_s": 1, "preset": "noon"}]})


def _frame(world, light=()) -> np.ndarray:
    drive = Drive(world, DriveSpec(camera=SMALL_CAMERA, lidar=None, truth=False, light=light))
    try:
        return drive.observe_now()[1].frame.image.astype(np.float32)
    finally:
        drive.close()


def test_the_camera_renders_under_the_light_of_the_moment(small_world):
    plain = _frame(small_world)
    assert np.array_equal(plain, _frame(small_world, (LightEvent(50.0, 0.0, "fog"),)))  # not yet: the same bits
    dusk = _frame(small_world, (LightEvent(0.0, 0.0, "dusk"),))
    assert dusk.mean() < 0.6 * plain.mean()
    fog = _frame(small_world, (LightEvent(0.0, 0.0, "fog"),))
    fog_rgb = np.array(load_preset("fog")["haze_color"]) * 255
    top = slice(0, SMALL_CAMERA.height // 3)  # the far part of the view
    assert np.abs(fog[top] - fog_rgb).mean() < 0.5 * np.abs(plain[top] - fog_rgb).mean()


def test_the_light_follows_the_drive_and_returns_after_reset(small_world):
    drive = Drive(small_world, DriveSpec(camera_hz=2.0, camera=SMALL_CAMERA, lidar=None, truth=False,
                                         light=(LightEvent(1.0, 0.0, "dusk"),)))
    try:
        frames = [m.frame.image.mean() for m in drive.run(2.0) if m.sensor == "camera"]
        drive.reset(0)
        again = drive.observe_now()[1].frame.image.mean()
    finally:
        drive.close()
    assert frames[0] > 1.5 * frames[-1]  # 0.5 s under the forest sky, 2 s at dusk
    assert again == pytest.approx(frames[0], rel=0.1)


def test_sky_gradient_weights_reproduce_mujocos_gradient(small_world):
    from sim.simulator import Simulator

    model = Simulator(small_world, render_width=64, render_height=48).model
    import mujoco

    tex = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXTURE, "sky")
    w = sky_gradient_weights()
    start = model.tex_adr[tex]
    compiled = model.tex_data[start:start + w.size * 3].reshape(-1, 3).astype(np.float32)
    sky = small_world.start_sky
    ours = (w * np.array(sky.zenith) + (1 - w) * np.array(sky.horizon)) * 255
    assert np.abs(ours - compiled).max() <= 1.5
