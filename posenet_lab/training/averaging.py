"""An exponential moving average of the weights for training (``callbacks=[...,ema]``, ``conf/callbacks/ema.yaml``).

Lightning's :class:`~lightning.pytorch.callbacks.WeightAveraging` keeps the average (torch's ``AveragedModel``, here
updated with torch's ``get_ema_avg_fn``), validates it, writes it into the checkpoints' ``state_dict`` (the current
weights under ``current_model_state``) and leaves it in the network when training ends. Loading a checkpoint after the
fit, as ``trainer.test(ckpt_path=best)`` does, it would put the current weights back, so the test would score other
weights than the validation that chose the checkpoint. Here that restore happens only when a fit resumes; testing,
validating and predicting from a checkpoint keep its ``state_dict``: the average.

With ``reference_batch_size`` the decay is given for that many pairs per step, and a run at another global batch
uses the decay that averages over the same number of pairs: ``decay ** (global batch / reference_batch_size)``, as
``optimizer.lr_scaling`` and ``optimizer.warmup_pairs`` keep a recipe's learning rate and warm-up in pairs.
"""

from __future__ import annotations

import logging
from typing import Any

import lightning as L
import torch
from lightning.pytorch.callbacks import WeightAveraging
from lightning.pytorch.trainer.states import TrainerFn
from torch.optim.swa_utils import get_ema_avg_fn

from posenet_lab.configs import is_number, is_whole

log = logging.getLogger(__name__)


class EMAWeightAveraging(WeightAveraging):
    """An exponential moving average of the weights whose test (and validate, predict) from a checkpoint scores it.

    Lightning's ``WeightAveraging`` with torch's EMA update, updated as Lightning's ``EMAWeightAveraging`` is; the
    update's decay is fixed when fit begins, once the global batch is known (``reference_batch_size``).

    Args:
        decay: ``avg <- decay * avg + (1 - decay) * weights`` after every ``update_every_n_steps`` optimizer steps;
            in [0, 1) (the average spans about ``1 / (1 - decay)`` updates).
        reference_batch_size: the global batch ``decay`` is given for; null: ``decay`` at any batch.
        update_every_n_steps: optimizer steps between updates.
        update_starting_at_step: the first optimizer step (zero-based) that updates the average; null: the first.
        device: where the average is kept (Lightning's ``WeightAveraging``); null: with the network.
        use_buffers: average the buffers too (batch-norm statistics), as Lightning does by default.
    """

    def __init__(self, decay: float = 0.999, reference_batch_size: int | None = None, update_every_n_steps: int = 1,
                 update_starting_at_step: int | None = None, device: str | None = None,
                 use_buffers: bool = True) -> None:
        if not is_number(decay) or not 0.0 <= decay < 1.0:
            raise ValueError(f"callbacks.ema.decay={decay!r} must be a number in [0, 1): the weight of the average so "
                             "far in each update (0.999 averages about the last 1,000 steps)")
        if not is_whole(update_every_n_steps):
            raise ValueError(f"callbacks.ema.update_every_n_steps={update_every_n_steps!r} must be a whole number of "
                             "at least 1")
        if update_starting_at_step is not None and not is_whole(update_starting_at_step, minimum=0):
            raise ValueError(f"callbacks.ema.update_starting_at_step={update_starting_at_step!r} must be null or a "
                             "whole number of at least 0 (the first optimizer step that updates the average)")
        if reference_batch_size is not None and not is_whole(reference_batch_size):
            raise ValueError(f"callbacks.ema.reference_batch_size={reference_batch_size!r} must be null or a whole "
                             "number of pairs of at least 1 (the global batch callbacks.ema.decay is given for)")
        # the AveragedModel, built when fit begins, calls this object's update; its decay is set in setup
        super().__init__(device=device, use_buffers=use_buffers, avg_fn=self._update)
        self.decay = float(decay)
        self.reference_batch_size = reference_batch_size
        self.update_every_n_steps = int(update_every_n_steps)
        self.update_starting_at_step = update_starting_at_step
        self._ema = get_ema_avg_fn(decay=self.decay)

    def step_decay(self, global_batch: int) -> float:
        """The decay of one update at ``global_batch`` pairs per step (``decay`` itself without a reference)."""
        if self.reference_batch_size is None:
            return self.decay
        return self.decay ** (global_batch / self.reference_batch_size)

    def _update(self, averaged: torch.Tensor, current: torch.Tensor, num_averaged: torch.Tensor) -> torch.Tensor:
        return self._ema(averaged, current, num_averaged)

    def should_update(self, step_idx: int | None = None, epoch_idx: int | None = None) -> bool:
        """After every ``update_every_n_steps`` optimizer steps from ``update_starting_at_step`` on; not per epoch."""
        if step_idx is None:
            return False
        started = self.update_starting_at_step is None or step_idx >= self.update_starting_at_step
        return started and step_idx % self.update_every_n_steps == 0

    def setup(self, trainer: L.Trainer, pl_module: L.LightningModule, stage: str) -> None:
        if stage == "fit" and self.reference_batch_size is not None:
            if not hasattr(pl_module, "global_batch"):
                raise ValueError(f"callbacks.ema.reference_batch_size={self.reference_batch_size} needs the module's "
                                 f"global batch; {type(pl_module).__name__} has no global_batch(): set it to null")
            global_batch = pl_module.global_batch()
            decay = self.step_decay(global_batch)
            self._ema = get_ema_avg_fn(decay=decay)
            log.info("callbacks.ema: decay %.6g per step of %d pairs (callbacks.ema.decay %.6g is for %d)", decay,
                     global_batch, self.decay, self.reference_batch_size)
        super().setup(trainer, pl_module, stage)

    def on_load_checkpoint(self, trainer: L.Trainer, pl_module: L.LightningModule, checkpoint: dict[str, Any]) -> None:
        if trainer.state.fn == TrainerFn.FITTING:
            super().on_load_checkpoint(trainer, pl_module, checkpoint)
