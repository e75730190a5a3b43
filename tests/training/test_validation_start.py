"""Validation from a given epoch on (``callbacks=[...,validation_start]``), with the configs' own checkpoint and
stop-at-target callbacks."""

from __future__ import annotations

import csv
from pathlib import Path

import lightning as L
import pytest
import torch
from lightning.pytorch.callbacks import ModelCheckpoint

from posenet_lab.configs import compose
from posenet_lab.train import _instantiate_group, train

from ..helpers import make_cfg, short
from .test_averaging import Regression, loader


class RecordsValidations(Regression):
    """Records the (epoch, step) of every validation outside the sanity check, and at the start of every epoch the
    step of ``last.ckpt`` in ``last_dir``."""

    def __init__(self, last_dir: Path | None = None) -> None:
        super().__init__()
        self.validated_at: list[tuple[int, int]] = []
        self.last_dir = last_dir
        self.last_step_at_epoch_start: list[int | None] = []

    def validation_step(self, batch, batch_idx):
        if batch_idx == 0 and not self.trainer.sanity_checking:
            self.validated_at.append((self.current_epoch, self.global_step))
        super().validation_step(batch, batch_idx)

    def on_train_epoch_start(self) -> None:
        if self.last_dir is not None:
            last = self.last_dir / "last.ckpt"
            step = torch.load(last, weights_only=False)["global_step"] if last.exists() else None
            self.last_step_at_epoch_start.append(step)


def configured_callbacks(tmp_path: Path, first_epoch: int, threshold: float) -> list:
    """The callbacks of ``conf/callbacks`` (the best and last checkpoints, stop_at_target, validation_start)."""
    cfg = compose("train", ["callbacks=[no_progress,stop_at_target,validation_start]", "trainer.max_epochs=4",
                            f"callbacks.validation_start.first_epoch={first_epoch}",
                            f"callbacks.stop_at_target.stopping_threshold={threshold}",
                            f"paths.output_dir={tmp_path}"])
    cfg.callbacks.stop_at_target.monitor = "val/loss"
    cfg.callbacks.model_checkpoint.monitor = "val/loss"
    cfg.callbacks.learning_rate_monitor = None  # these trainers have no logger
    return _instantiate_group(cfg.callbacks)  # as train() builds them


@pytest.mark.parametrize("interval", [1.0, 0.5])
def test_validation_runs_only_from_the_first_epoch_on(tmp_path, interval):
    module = RecordsValidations(last_dir=tmp_path / "checkpoints")
    trainer = L.Trainer(max_epochs=4, val_check_interval=interval, logger=False, enable_model_summary=False,
                        callbacks=configured_callbacks(tmp_path, 2, threshold=0.0))  # a threshold never reached
    trainer.fit(module, loader(), loader())
    steps = 8  # per epoch: 64 samples in batches of 8
    expected = [(2, 3 * steps), (3, 4 * steps)] if interval == 1.0 else \
        [(2, 2 * steps + steps // 2), (2, 3 * steps), (3, 3 * steps + steps // 2), (3, 4 * steps)]
    assert module.validated_at == expected
    assert trainer.limit_val_batches == 1.0  # restored: a later trainer.validate validates
    best = trainer.checkpoint_callback.best_model_path
    assert Path(best).name == "epoch_003.ckpt"  # the best by val/loss, from the validated epochs only
    # last.ckpt is the end of every epoch, validated or not (a run killed in epoch 1 resumes from epoch 0's end)
    assert module.last_step_at_epoch_start == [None, steps, 2 * steps, 3 * steps]


def test_a_resume_in_the_middle_of_an_unvalidated_epoch_does_not_validate_it(tmp_path):
    steps = 8
    every_4 = ModelCheckpoint(dirpath=tmp_path / "steps", filename="{step}", every_n_train_steps=4, save_top_k=-1)
    L.Trainer(max_epochs=2, logger=False, enable_model_summary=False,
              callbacks=[every_4, *configured_callbacks(tmp_path / "a", 2, threshold=0.0)]).fit(
        RecordsValidations(), loader(), loader())
    middle_of_epoch_1 = tmp_path / "steps" / f"step={steps + steps // 2}.ckpt"
    module = RecordsValidations()
    trainer = L.Trainer(max_epochs=4, logger=False, enable_model_summary=False,
                        callbacks=configured_callbacks(tmp_path / "b", 2, threshold=0.0))
    trainer.fit(module, loader(), loader(), ckpt_path=middle_of_epoch_1, weights_only=False)
    assert module.validated_at == [(2, 3 * steps), (3, 4 * steps)]


def test_the_target_stops_at_the_first_validation_after_the_start(tmp_path):
    module = RecordsValidations()
    trainer = L.Trainer(max_epochs=4, logger=False, enable_model_summary=False,
                        callbacks=configured_callbacks(tmp_path, 1, threshold=1e9))  # reached by any validation
    trainer.fit(module, loader(), loader())
    assert module.validated_at == [(1, 16)]
    assert trainer.current_epoch == 2  # stopped after the second epoch, its first validation


def test_train_logs_validations_only_from_the_first_epoch(tmp_path, tiny_data):
    cfg = make_cfg(tmp_path, tiny_data, "model=table1_row8", "callbacks=[no_progress,validation_start]",
                   "callbacks.validation_start.first_epoch=1", "test=false", "export=false",
                   *short("trainer.max_epochs=2"))
    result = train(cfg)
    assert result["global_step"] == 4 and "val/epe" in result["metrics"]
    metrics_csv = next(Path(cfg.paths.output_dir).rglob("metrics.csv"))
    val_epochs = [int(row["epoch"]) for row in csv.DictReader(metrics_csv.open()) if row.get("val/epe")]
    assert val_epochs == [1]


@pytest.mark.parametrize("setting, message", [
    ("callbacks.validation_start.first_epoch=2", "no epoch would be validated"),
    ("callbacks.validation_start.first_epoch=-1", "must be a whole number"),
    ("callbacks.validation_start.first_epoch=1.5", "must be a whole number"),
])
def test_a_schedule_that_cannot_validate_fails_before_any_work(tmp_path, tiny_data, setting, message):
    cfg = make_cfg(tmp_path, tiny_data, "callbacks=[no_progress,validation_start]", setting,
                   *short("trainer.max_epochs=2"))
    with pytest.raises(Exception, match=f"(?s){setting.split('=')[0]}.*{message}"):
        train(cfg)
    assert not (Path(cfg.paths.output_dir) / "config.yaml").exists()
