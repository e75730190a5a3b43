"""An exponential moving average of the weights for training (``callbacks=[...,ema]``, ``conf/callbacks/ema.yaml``).

Lightning's :class:`~lightning.pytorch.callbacks.EMAWeightAveraging` keeps the average (torch's ``AveragedModel``),
validates it, writes it into the checkpoints' ``state_dict`` (the current weights under ``current_model_state``) and
leaves it in the network when training ends. Loading a checkpoint after the fit, as ``trainer.test(ckpt_path=best)``
does, it would put the current weights back, so the test would score other weights than the validation that chose
the checkpoint. Here that restore happens only when a fit resumes; testing, validating and predicting from a
checkpoint keep its ``state_dict``: the average.

With ``reference_batch_size`` the decay is given for that many pairs per step, and a run at another global batch
uses the decay that averages over the same number of pairs: ``decay ** (global batch / reference_batch_size)``, as
``optimizer.lr_scaling`` and ``optimizer.warmup_pairs`` keep a recipe's learning rate and warm-up in pairs.
"""

from __future__ import annotations

import logging
from typing import Any

import lightning as L
from lightning.pytorch.callbacks import EMAWeightAveraging as LightningEMA
from lightning.pytorch.trainer.states import TrainerFn
from torch.optim.swa_utils import get_ema_avg_fn

from posenet_lab.configs import is_number, is_whole

log = logging.getLogger(__name__)


class EMAWeightAveraging(LightningEMA):
    """Lightning's EMA callback whose test (and validate, predict) from a checkpoint scores the average.

    Args:
        decay: ``avg <- decay * avg + (1 - decay) * weights`` after every ``update_every_n_steps`` optimizer steps;
            in [0, 1) (the average spans about ``1 / (1 - decay)`` updates).
        kwargs: Lightning's (``update_every_n_steps``, ``update_starting_at_step``, ``device``, ...).
    """

    def __init__(self, decay: float = 0.999, reference_batch_size: int | None = None, **kwargs: Any) -> None:
        if not is_number(decay) or not 0.0 <= decay < 1.0:
            raise ValueError(f"callbacks.ema.decay={decay!r} must be a number in [0, 1): the weight of the average so "
                             "far in each update (0.999 averages about the last 1,000 steps)")
        every = kwargs.get("update_every_n_steps", 1)
        if not is_whole(every):
            raise ValueError(f"callbacks.ema.update_every_n_steps={every!r} must be a whole number of at least 1")
        if reference_batch_size is not None and not is_whole(reference_batch_size):
            raise ValueError(f"callbacks.ema.reference_batch_size={reference_batch_size!r} must be null or a whole "
                             "number of pairs of at least 1 (the global batch callbacks.ema.decay is given for)")
        super().__init__(decay=float(decay), **kwargs)
        self.decay = float(decay)
        self.reference_batch_size = reference_batch_size

    def step_decay(self, global_batch: int) -> float:
        """The decay of one update at ``global_batch`` pairs per step (``decay`` itself without a reference)."""
        if self.reference_batch_size is None:
            return self.decay
        return self.decay ** (global_batch / self.reference_batch_size)

    def setup(self, trainer: L.Trainer, pl_module: L.LightningModule, stage: str) -> None:
        if stage == "fit" and self.reference_batch_size is not None:
            if not hasattr(pl_module, "global_batch"):
                raise ValueError(f"callbacks.ema.reference_batch_size={self.reference_batch_size} needs the module's "
                                 f"global batch; {type(pl_module).__name__} has no global_batch(): set it to null")
            global_batch = pl_module.global_batch()
            decay = self.step_decay(global_batch)
            # Lightning keeps the AveragedModel's arguments (its avg_fn among them) until this setup builds it
            self._kwargs["avg_fn"] = get_ema_avg_fn(decay=decay)
            log.info("callbacks.ema: decay %.6g per step of %d pairs (callbacks.ema.decay %.6g is for %d)", decay,
                     global_batch, self.decay, self.reference_batch_size)
        super().setup(trainer, pl_module, stage)

    def on_load_checkpoint(self, trainer: L.Trainer, pl_module: L.LightningModule, checkpoint: dict[str, Any]) -> None:
        if trainer.state.fn == TrainerFn.FITTING:
            super().on_load_checkpoint(trainer, pl_module, checkpoint)
