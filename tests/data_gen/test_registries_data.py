"""The data side's registries: data set formats, texture sources and procedural texture kinds."""

from __future__ import annotations

import numpy as np
import pytest

from data_gen.datasets import DATA_FORMATS, FORMATS, NativePairs, PlanarPairs, open_pairs
from data_gen.generate import generate
from data_gen.textures import PROCEDURAL_KINDS, TEXTURE_SOURCES, EmbeddedTextures, FolderTextures, build_texture_source
from posenet_lab.configs import compose
from posenet_lab.registry import UnknownEntryError


def test_formats_are_derived_from_the_registry():
    assert DATA_FORMATS.available() == ["native", "posenet_planar"]
    assert FORMATS == ("native", "posenet_planar") and tuple(FORMATS) == tuple(DATA_FORMATS.available())
    assert "native" in FORMATS and "hdf5" not in FORMATS
    assert f"{FORMATS}" == "('native', 'posenet_planar')"
    assert DATA_FORMATS.get("native") is NativePairs and DATA_FORMATS.get("posenet_planar") is PlanarPairs


def test_a_format_registered_later_is_listed_and_opened(tmp_path):
    @DATA_FORMATS.register("empty")
    class EmptyPairs:
        chunk_size = 1

        def __init__(self, root):
            self.root = root

        def __len__(self) -> int:
            return 0

    try:
        assert "empty" in FORMATS and FORMATS[-1] == "empty"
        assert len(open_pairs(tmp_path, "empty")) == 0
    finally:
        DATA_FORMATS.remove("empty")
    assert "empty" not in FORMATS


def test_unknown_format_names_the_setting_and_the_formats(tmp_path):
    with pytest.raises(UnknownEntryError, match=r"data\.format='hdf5' is unknown; expected one of "
                                                r"\['native', 'posenet_planar'\]"):
        open_pairs(tmp_path, "hdf5")
    with pytest.raises(ValueError, match=r"format='hdf5' is unknown"):  # another command's setting
        open_pairs(tmp_path, "hdf5", where="format")


def test_both_readers_give_the_same_pairs(tmp_path):
    from data_gen.export_planar import export

    native = tmp_path / "native"
    generate(compose("generate", [f"out={native}", "progress=false", "workers=1", "chunk_size=2", "num_pairs=3",
                                  "data_gen=quick"]))
    export(compose("data_export", [f"root={native}", f"out={tmp_path / 'planar'}", "format=posenet_planar",
                                   "progress=false"]))
    a, b = open_pairs(native, "native"), open_pairs(tmp_path / "planar", "posenet_planar")
    assert len(a) == len(b) == 3 and (a.chunk_size, b.chunk_size) == (2, 1)
    for i in range(3):
        np.testing.assert_array_equal(a.pair(i)[0], b.pair(i)[0])
        np.testing.assert_allclose(a.pair(i)[2], b.pair(i)[2], atol=1e-8)
    # What each pair shows: the generator's texture names in the native set; the published folders do not say.
    assert a.sources() == [str(t) for t in a.group["texture"][:]] and len(a.sources()) == 3
    assert all(s.startswith(("procedural:", "skimage:")) for s in a.sources())
    assert b.sources() is None


def test_texture_sources_are_the_registry():
    assert TEXTURE_SOURCES.available() == ["embedded", "folder"]
    assert TEXTURE_SOURCES.get("embedded") is EmbeddedTextures and TEXTURE_SOURCES.get("folder") is FolderTextures
    source = build_texture_source(compose("generate", []).textures, 0)
    assert isinstance(source, EmbeddedTextures)
    assert list(source.kinds) == PROCEDURAL_KINDS.available() == ["dead_leaves", "fractal_noise", "shapes",
                                                                  "gratings"]


def test_unknown_texture_source_names_the_setting_and_the_sources(tmp_path):
    cfg = compose("generate", ["textures.kind=cloud", "num_pairs=1", "progress=false", f"out={tmp_path / 'never'}"])
    with pytest.raises(UnknownEntryError, match=r"textures\.kind='cloud' is unknown; expected one of "
                                                r"\['embedded', 'folder'\]"):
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


def test_a_cached_split_of_other_sizes_gives_advice_that_works_for_train(tmp_path):
    from data_gen.store import DatasetError
    from posenet_lab.data import ensure_generated

    ensure_generated("quick", tmp_path / "train", "train", seed=0, workers=1, num_pairs=4)
    before = sorted(p.name for p in (tmp_path / "train").rglob("*"))
    with pytest.raises(DatasetError, match="num_pairs=6\\); point data.root at another folder, or delete"):
        ensure_generated("quick", tmp_path / "train", "train", seed=0, workers=1, num_pairs=6)
    assert sorted(p.name for p in (tmp_path / "train").rglob("*")) == before  # the cached set is left as it was


def test_generate_overrides_change_only_the_split_they_name(tmp_path):
    from data_gen.store import open_native
    from posenet_lab.data import PairDataModule

    data = PairDataModule(str(tmp_path), generate="quick", generate_workers=1,
                          num_pairs={"train": 4, "val": 4, "test": 4},
                          generate_overrides={"train": ["data_gen.blur.adaptive=true"]})
    data.prepare_data()
    train = open_native(tmp_path / "train")["renders"][:]
    val = open_native(tmp_path / "val")["renders"][:]
    assert (val == 100).all()  # the preset's 100 renders per exposure
    assert (train < 100).all() and (train >= 2).all()  # adaptive: fewer renders where the motion is small


def test_each_stage_generates_only_the_splits_it_reads(tmp_path):
    from types import SimpleNamespace

    from lightning.pytorch.trainer.states import TrainerFn

    from posenet_lab.data import PairDataModule

    data = PairDataModule(str(tmp_path), generate="quick", generate_workers=1,
                          num_pairs={"train": 4, "val": 4, "test": 4})
    data.prepare_data("fit")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["train", "val"]  # the test split waits for its stage
    # Lightning calls the hook without an argument before trainer.test: the stage comes from the trainer's state.
    data.trainer = SimpleNamespace(state=SimpleNamespace(fn=TrainerFn.TESTING))
    data.prepare_data()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["test", "train", "val"]
    data.setup("test")
    assert len(data.datasets["test"]) == 4
    with pytest.raises(ValueError, match="stage 'training' is unknown"):
        data.prepare_data("training")


def test_a_foreign_test_split_fails_before_the_fit_stage_generates_anything(tmp_path):
    from data_gen.store import DatasetError
    from posenet_lab.data import PairDataModule, ensure_generated

    ensure_generated("quick", tmp_path / "test", "test", seed=0, workers=1, num_pairs=2)
    data = PairDataModule(str(tmp_path), generate="quick", generate_workers=1,
                          num_pairs={"train": 4, "val": 4, "test": 4})
    with pytest.raises(DatasetError, match="holds a test set generated with other settings"):
        data.prepare_data("fit")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["test"]  # neither train nor val was started


def test_a_missing_real_test_folder_fails_before_the_fit_stage(tmp_path):
    from posenet_lab.data import PairDataModule, ensure_generated

    for split in ("train", "val"):
        ensure_generated("quick", tmp_path / split, split, seed=0, workers=1, num_pairs=2)
    data = PairDataModule(str(tmp_path), generate=None)
    with pytest.raises(FileNotFoundError, match="split 'test'"):
        data.prepare_data("fit")


def test_bad_generate_overrides_fail_before_any_data_is_written(tmp_path):
    from posenet_lab.data import PairDataModule

    with pytest.raises(ValueError, match=r"data.generate_overrides has unknown splits \['training'\]"):
        PairDataModule(str(tmp_path), generate="quick", generate_overrides={"training": []})
    with pytest.raises(ValueError, match=r"data.generate_overrides.train=\['data_gen.blur.adaptiv=true'\]"):
        PairDataModule(str(tmp_path), generate="quick", generate_overrides={"train": ["data_gen.blur.adaptiv=true"]})
    with pytest.raises(ValueError, match="needs data.generate"):
        PairDataModule(str(tmp_path), generate=None, generate_overrides={"train": []})
    assert not any(tmp_path.iterdir())
