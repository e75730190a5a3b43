"""An exponential moving average of the weights for training (``callbacks=[...,ema]``, ``conf/callbacks/ema.yaml``).

Lightning's :class:`~lightning.pytorch.callbacks.EMAWeightAveraging` keeps the average (torch's ``AveragedModel``),
validates it, writes it into the checkpoints' ``state_dict`` (the current weights under ``current_model_state``) and
leaves it in the network when training ends. Loading a checkpoint after the fit, as ``trainer.test(ckpt_path=best)``
does, it would put the current weights back, so the test would score other weights than the validation that chose
the checkpoint. Here that restore happens only when a fit resumes; testing, validating and predicting from a
checkpoint keep its ``state_dict``: the average.
"""

from __future__ import annotations

from typing import Any

import lightning as L
from lightning.pytorch.callbacks import EMAWeightAveraging as LightningEMA
from lightning.pytorch.trainer.states import TrainerFn


class EMAWeightAveraging(LightningEMA):
    """Lightning's EMA callback whose test (and validate, predict) from a checkpoint scores the average.

    Args:
        decay: ``avg <- decay * avg + (1 - decay) * weights`` after every ``update_every_n_steps`` optimizer steps;
            in [0, 1) (the average spans about ``1 / (1 - decay)`` updates).
        kwargs: Lightning's (``update_every_n_steps``, ``update_starting_at_step``, ``device``, ...).
    """

    def __init__(self, decay: float = 0.999, **kwargs: Any) -> None:
        if isinstance(decay, bool) or not isinstance(decay, (int, float)) or not 0.0 <= decay < 1.0:
            raise ValueError(f"callbacks.ema.decay={decay!r} must be a number in [0, 1): the weight of the average so "
                             "far in each update (0.999 averages about the last 1,000 steps)")
        every = kwargs.get("update_every_n_steps", 1)
        if isinstance(every, bool) or not isinstance(every, int) or every < 1:
            raise ValueError(f"callbacks.ema.update_every_n_steps={every!r} must be a whole number of at least 1")
        super().__init__(decay=float(decay), **kwargs)

    def on_load_checkpoint(self, trainer: L.Trainer, pl_module: L.LightningModule, checkpoint: dict[str, Any]) -> None:
        if trainer.state.fn == TrainerFn.FITTING:
            super().on_load_checkpoint(trainer, pl_module, checkpoint)
