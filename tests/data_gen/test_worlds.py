"""Texture-poor indoor floors (textures=indoor) and the world= group that bundles floor, light and sensor."""

from __future__ import annotations

import numpy as np
import pytest

from data_gen.pairs import mean_gradient
from data_gen.pipeline import generate
from data_gen.textures import EmbeddedTextures, build_texture_source
from data_gen.textures.indoor import INDOOR_FLOORS, IndoorTextures
from posenet_lab.configs import compose

from .helpers import read_all


def _draws(source, count=12, hw=(224, 320)):
    return [source.draw(np.random.default_rng(k), k, 0, hw) for k in range(count)]


def test_indoor_floors_give_sift_fewer_corners_than_the_embedded_textures():
    import cv2

    sift = cv2.SIFT_create()

    def corners(source):
        return np.median([len(sift.detect(np.clip(t.image, 0, 255).astype(np.uint8), None)) for t in _draws(source)])

    assert corners(IndoorTextures(markings_per_mpx=0.0)) < 0.5 * corners(EmbeddedTextures())
    assert set(INDOOR_FLOORS.available()) == {"concrete", "mats", "tiles"}


@pytest.mark.parametrize("floor", ["concrete", "mats", "tiles"])
def test_contrast_scales_a_floors_pattern_and_markings_add_sparse_full_contrast_features(floor):
    def texture(contrast, markings, seed=3):
        return IndoorTextures(floors=(floor,), contrast=contrast, markings_per_mpx=markings).draw(
            np.random.default_rng(seed), 0, 0, (256, 256)).image

    faint, strong = texture(0.1, 0.0), texture(1.0, 0.0)
    assert strong.std() > 3 * faint.std() > 0
    plain = np.mean([mean_gradient(texture(0.5, 0.0, seed)) for seed in range(6)])
    marked = np.mean([mean_gradient(texture(0.5, 400.0, seed)) for seed in range(6)])
    assert marked > 1.3 * plain  # the tape adds edges where the floor has few


@pytest.mark.parametrize("setting, message", [
    ({"floors": ("carpet",)}, r"textures.floors=\['carpet'\]: expected some of"),
    ({"contrast": 0.0}, r"textures.contrast=0.0 must lie in \(0, 1\]"),
    ({"markings_per_mpx": -1.0}, "textures.markings_per_mpx=-1.0 must be >= 0"),
])
def test_bad_indoor_settings_name_themselves(setting, message):
    with pytest.raises(ValueError, match=message):
        IndoorTextures(**setting)


def test_world_arena_bundles_the_floor_the_light_and_the_sensor_for_pairs_and_flights():
    for app, extra in (("generate", []), ("fly", ["out=unused"])):
        arena = compose(app, ["world=arena", *extra])
        assert arena.textures.kind == "indoor" and arena.sensor.name == "mynteye_d1000"
        assert arena.sensor.light == 0.45 and arena.textures.contrast == 0.5
        default, plain = compose(app, ["world=default", *extra]), compose(app, extra)
        assert default.textures == plain.textures and default.sensor == plain.sensor
    assert compose("fly", ["out=unused"]).camera_timing.exposure_s == 0.02  # the paper's flights' exposure


def test_arena_pairs_are_darker_noisier_and_poorer_in_texture_than_the_default_worlds(generate_cfg, tmp_path):
    generate(generate_cfg("world=arena", "data_gen=quick", out=tmp_path / "arena"))
    generate(generate_cfg("data_gen=quick", out=tmp_path / "default"))
    arena, default = read_all(tmp_path / "arena"), read_all(tmp_path / "default")
    assert arena["img1"].mean() < default["img1"].mean()
    gradient = [np.median([mean_gradient(image) for image in data["img1"]]) for data in (arena, default)]
    assert gradient[0] < gradient[1]
    assert all(name.startswith("indoor:") for name in arena["texture"])
    assert build_texture_source(compose("generate", ["world=arena"]).textures, 0).contrast == 0.5
