"""The generator's registries: texture sources and procedural texture kinds."""

from __future__ import annotations

import numpy as np
import pytest

from data_gen.generate import generate
from data_gen.textures import PROCEDURAL_KINDS, TEXTURE_SOURCES, EmbeddedTextures, FolderTextures, build_texture_source
from posenet_lab.configs import compose
from posenet_lab.registry import UnknownEntryError


def test_texture_sources_are_the_registry():
    assert TEXTURE_SOURCES.available() == ["embedded", "folder", "indoor"]
    assert TEXTURE_SOURCES.get("embedded") is EmbeddedTextures and TEXTURE_SOURCES.get("folder") is FolderTextures
    source = build_texture_source(compose("generate", []).textures, 0)
    assert isinstance(source, EmbeddedTextures)
    assert list(source.kinds) == PROCEDURAL_KINDS.available() == ["dead_leaves", "fractal_noise", "shapes",
                                                                  "gratings"]


def test_unknown_texture_source_names_the_setting_and_the_sources(tmp_path):
    cfg = compose("generate", ["textures.kind=cloud", "num_pairs=1", "progress=false", f"out={tmp_path / 'never'}"])
    with pytest.raises(UnknownEntryError, match=r"textures\.kind='cloud' is unknown; expected one of "
                                                r"\['embedded', 'folder', 'indoor'\]"):
        generate(cfg)
    assert not (tmp_path / "never").exists()  # before any work


def test_unknown_procedural_kind_names_the_setting_and_the_kinds():
    cfg = compose("generate", ["textures.procedural_kinds=[shapes,plasma]"])
    with pytest.raises(ValueError, match=r"textures\.procedural_kinds: unknown kind\(s\) \['plasma'\]; expected "
                                         r"some of \['dead_leaves', 'fractal_noise', 'shapes', 'gratings'\]"):
        build_texture_source(cfg.textures, 0)


def test_every_procedural_kind_draws_a_grey_image():
    for name in PROCEDURAL_KINDS.available():
        image = PROCEDURAL_KINDS.get(name)(np.random.default_rng(0), 40, 60)
        assert image.shape == (40, 60) and image.dtype == np.float32, name
        assert 0 <= image.min() and image.max() <= 255 and image.std() > 0, name
