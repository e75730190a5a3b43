"""The data module's splits: generated on first use, only those a stage reads, refused before any work when
their settings are wrong."""

from __future__ import annotations

import pytest


def test_a_cached_split_of_other_sizes_gives_advice_that_works_for_train(tmp_path):
    from posenet_lab.data import ensure_generated
    from posenet_lab.data.store import DatasetError

    ensure_generated("quick", tmp_path / "train", "train", seed=0, workers=1, num_pairs=4)
    before = sorted(p.name for p in (tmp_path / "train").rglob("*"))
    with pytest.raises(DatasetError, match="num_pairs=6\\); point data.root at another folder, or delete"):
        ensure_generated("quick", tmp_path / "train", "train", seed=0, workers=1, num_pairs=6)
    assert sorted(p.name for p in (tmp_path / "train").rglob("*")) == before  # the cached set is left as it was


def test_generate_overrides_change_only_the_split_they_name(tmp_path):
    from posenet_lab.data import PairDataModule
    from posenet_lab.data.store import open_native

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
    from posenet_lab.data import PairDataModule, ensure_generated
    from posenet_lab.data.store import DatasetError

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
