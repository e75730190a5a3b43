"""The camera sensor model (data_gen/sensor.py): the ideal sensor changes nothing, a real one adds the light, noise,
response and vignetting it says, and the pair generator and the flight simulator both go through it."""

from __future__ import annotations

import numpy as np
import pytest

from data_gen import render
from data_gen.config import identity
from data_gen.pipeline import generate
from data_gen.sensor import Sensor, SensorSpec
from posenet_lab.configs import ConfigError, compose

from .helpers import read_all
from .test_fly_sim import file_digests, tiny_cfg


def test_the_ideal_sensor_is_the_render_rounded_and_leaves_a_data_sets_identity_alone(generate_cfg):
    radiance = np.random.default_rng(0).uniform(-3.0, 258.0, (37, 53))
    np.testing.assert_array_equal(Sensor().capture(radiance, 0.01, 1.0, None), render.to_uint8(radiance))
    assert Sensor().exposure_and_gain(0.0137) == (0.0137, 1.0)  # the preset's exposure, untouched
    with_ideal = generate_cfg("sensor=ideal")
    without = generate_cfg("~sensor")
    assert "sensor" in with_ideal and "sensor" not in without
    assert identity(with_ideal, 8) == identity(without, 8)  # data sets made before the sensor model still match
    assert identity(generate_cfg("sensor=mynteye_d1000"), 8)[1] != identity(with_ideal, 8)[1]


def test_shot_and_read_noise_have_the_poisson_gaussian_variance():
    full_well, read_noise = 5000.0, 12.0
    sensor = Sensor(full_well_e=full_well, read_noise_e=read_noise)
    frame = sensor.capture(np.full((400, 400), 102.0), 0.01, 1.0, np.random.default_rng(1)).astype(np.float64)
    electrons = 102.0 / 255.0 * full_well
    expected_std = np.sqrt(electrons + read_noise ** 2) / full_well * 255.0  # grey levels, before rounding
    assert frame.mean() == pytest.approx(102.0, abs=0.1)
    assert frame.std() == pytest.approx(np.sqrt(expected_std ** 2 + 1 / 12), rel=0.03)  # + quantisation


def test_light_exposure_gain_response_and_vignetting_act_as_the_model_says():
    flat = np.full((21, 31), 100.0)
    assert Sensor(light=0.5).capture(flat, 0.01, 1.0, None).mean() == 50   # half the light, half the level
    assert Sensor(light=0.5).capture(flat, 0.02, 1.0, None).mean() == 100  # twice the exposure makes up for it
    assert Sensor(light=0.5).capture(flat, 0.01, 2.0, None).mean() == 100  # so does twice the gain
    assert Sensor(gamma=2.0).capture(flat, 0.01, 1.0, None).mean() == round(255 * (100 / 255) ** 0.5)
    assert Sensor(light=1.0).capture(np.full((3, 3), 400.0), 0.01, 1.0, None).max() == 255  # the ADC clips
    vignetted = Sensor(vignetting=0.5).capture(flat, 0.01, 1.0, None)
    assert vignetted[10, 15] == 100 and vignetted[0, 0] == 50 and vignetted[0, 15] > vignetted[0, 0]
    auto = [Sensor(light=light, exposure="auto", max_exposure_s=0.02, max_gain=8.0).exposure_and_gain(0.01)
            for light in (2.0, 1.0, 0.5, 0.25, 0.01)]
    exposures, gains = zip(*auto)
    assert exposures == (0.005, 0.01, 0.02, 0.02, 0.02)  # darker: longer, up to the maximum (more blur) ...
    assert gains == (1.0, 1.0, 1.0, 2.0, 8.0)            # ... then more gain (more noise), up to its maximum


def test_a_random_sensor_draws_per_pair_from_its_own_stream(generate_cfg, tmp_path):
    generate(generate_cfg("sensor=random", "data_gen=quick", out=tmp_path / "a"))
    generate(generate_cfg("sensor=random", "data_gen=quick", out=tmp_path / "b"))
    generate(generate_cfg("data_gen=quick", out=tmp_path / "ideal"))
    a, b, ideal = (read_all(tmp_path / name) for name in ("a", "b", "ideal"))
    np.testing.assert_array_equal(a["img1"], b["img1"])  # the same command, the same bytes
    # the sensor's draws have a stream of their own: the pairs are the same draws of motion and texture, but for
    # the few whose longer, auto-set exposure changed a texture check
    assert (a["seed_key"] == ideal["seed_key"]).all(axis=1).mean() >= 0.75
    means = a["img1"].reshape(len(a["img1"]), -1).mean(axis=1) / ideal["img1"].reshape(len(a["img1"]), -1).mean(axis=1)
    assert 0.6 < means.min() and means.std() > 0.02  # auto-exposed: near the same level, differing per pair
    assert not np.array_equal(a["img1"], ideal["img1"])


@pytest.mark.parametrize("override, message", [
    ("sensor.read_noise_e=-1", "sensor.read_noise_e=-1.0 must be >= 0"),
    ("sensor.light=[1.0,0.2]", "sensor.light=[1.0, 0.2] must be a number or [low, high] with low <= high"),
    ("sensor.exposure=manual", "sensor.exposure='manual' is unknown"),
    ("+sensor.iso=100", "sensor.iso is not a sensor setting"),
    ("sensor.vignetting=1.5", "sensor.vignetting=1.5 must be below 1"),
])
def test_bad_sensor_settings_fail_before_any_work_naming_the_setting(generate_cfg, tmp_path, override, message):
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("]", r"\]")):
        generate(generate_cfg(override, out=tmp_path / "never"))
    assert not (tmp_path / "never").exists()
    from data_gen.flights.settings import validate

    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("]", r"\]")):
        validate(tiny_cfg(tmp_path / "flight", override))


def test_a_flight_through_a_real_sensor_is_darker_and_noisier_and_keeps_its_other_files(tmp_path):
    from data_gen import simulate
    from posenet_lab.sequences import open_sequence

    simulate.fly(tiny_cfg(tmp_path / "ideal", "flight=shuttle"))
    simulate.fly(tiny_cfg(tmp_path / "mynt", "flight=shuttle", "sensor=mynteye_d1000"))
    ideal, mynt = file_digests(tmp_path / "ideal"), file_digests(tmp_path / "mynt")
    frames = {name for name in ideal if name.startswith("mav0/cam0/data/")}
    assert frames and all(ideal[name] != mynt[name] for name in frames)
    same = {name for name in ideal if name not in frames and name != "provenance.yaml"}
    assert all(ideal[name] == mynt[name] for name in same)  # IMU, ground truth, range, calibration: untouched
    a, b = (open_sequence(tmp_path / name) for name in ("ideal", "mynt"))
    image_ideal, image_mynt = a.frames[3].astype(float), b.frames[3].astype(float)
    assert image_mynt.mean() / image_ideal.mean() == pytest.approx(0.9 * (1 - 0.3 / 3), rel=0.1)  # mean r^2: 1/3
    noise = np.diff(image_mynt, axis=1).std() / np.diff(image_ideal * image_mynt.mean() / image_ideal.mean(),
                                                          axis=1).std()
    assert noise > 1.0  # shot and read noise on top of the scaled image's own texture
    assert "sensor" not in (tmp_path / "ideal" / "provenance.yaml").read_text()
    assert "mynteye_d1000" in (tmp_path / "mynt" / "provenance.yaml").read_text()


def test_the_sensor_presets_are_valid():
    for name in ("ideal", "mynteye_d1000", "random"):
        spec = SensorSpec.from_config(compose("generate", [f"sensor={name}"]).sensor)
        assert spec.name == name and spec.is_ideal == (name == "ideal") and spec.varies == (name == "random")


def test_the_conventions_check_sees_through_sensor_noise(tmp_path, monkeypatch):
    """A noisy sensor over rich textures: the conventions are right, and the check, comparing smoothed frames,
    says so; compared pixel for pixel, the noise alone lifts the ground-truth warp's error."""
    import functools

    from data_gen import simulate
    from posenet_lab.flight import conventions, replay
    from posenet_lab.fly import fly as fly_eval

    out = tmp_path / "sim"
    simulate.fly(tiny_cfg(out, "flight=flight3", "sensor=mynteye_d1000", "sensor.light=0.1",
                            "sensor.read_noise_e=30"))

    def ratio(name):
        settings = [f"sequence={out}", f"out={tmp_path / name}", "prior=truth", "plots=false",
                    "+attitude_settings.gyro_bias=none"]
        return fly_eval(compose("fly_eval", settings))["conventions"]

    smoothed = ratio("smoothed")
    monkeypatch.setattr(replay, "ConventionCheck", functools.partial(conventions.ConventionCheck, smooth_px=0.0))
    raw = ratio("raw")
    assert smoothed["passed"] is True and raw["ratio"] > 1.5 * smoothed["ratio"]
