"""Validation only from a given epoch on (``callbacks=[...,validation_start]``): a schedule fixed before the run.

MLPerf Training's time-to-quality rules let a benchmark start evaluating at a set offset (its ResNet runs evaluate
from a given epoch on): validations long before the target could be reached only spend time. This callback turns
validation off during the epochs before ``first_epoch`` (zero-based) and on again from there, at the trainer's own
``val_check_interval``; the sanity check before training and every later validation, checkpoint and early stop are
untouched. The logs then have no val/* rows before that epoch.

It works through the trainer's ``limit_val_batches`` (0 disables validation; Lightning reads it before every
validation check, and counts the validation batches once, in the sanity check or at the first validation, with the
configured value), set at the start of training (a run resumed mid-epoch starts there) and of every epoch, and
restored when training ends or fails, so that a later ``trainer.validate`` sees the configured value.
"""

from __future__ import annotations

import lightning as L
from lightning.pytorch.callbacks import Callback


class ValidationStart(Callback):
    """No validation in epochs ``0 .. first_epoch - 1``.

    Args:
        first_epoch: the first (zero-based) epoch whose validations run; 0 validates as without the callback.
        max_epochs: the trainer's ``max_epochs`` (the config passes ``${trainer.max_epochs}``): a schedule that
            would never validate fails here, before any data is generated.
    """

    def __init__(self, first_epoch: int, max_epochs: int | None = None) -> None:
        if isinstance(first_epoch, bool) or not isinstance(first_epoch, int) or first_epoch < 0:
            raise ValueError(f"callbacks.validation_start.first_epoch={first_epoch!r} must be a whole number >= 0")
        if max_epochs is not None and max_epochs >= 0 and first_epoch >= max_epochs:
            raise ValueError(
                f"callbacks.validation_start.first_epoch={first_epoch} with trainer.max_epochs={max_epochs}: no epoch "
                f"would be validated (epochs are counted from 0); use at most {max_epochs - 1}"
            )
        self.first_epoch = first_epoch
        self._configured: int | float | None = None

    def on_train_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self._configured = trainer.limit_val_batches
        self._apply(trainer)  # a run resumed mid-epoch starts without on_train_epoch_start

    def on_train_epoch_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self._apply(trainer)

    def on_train_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self._restore(trainer)

    def on_exception(self, trainer: L.Trainer, pl_module: L.LightningModule, exception: BaseException) -> None:
        self._restore(trainer)

    def _apply(self, trainer: L.Trainer) -> None:
        if self._configured is not None:
            trainer.limit_val_batches = 0 if trainer.current_epoch < self.first_epoch else self._configured

    def _restore(self, trainer: L.Trainer) -> None:
        if self._configured is not None:
            trainer.limit_val_batches = self._configured
