"""Fault injection for tests of what survives a crash (never in a real run's config).

``+callbacks.kill._target_=posenet_lab.training.faults.KillAtStep +callbacks.kill.step=N`` SIGKILLs the training
process once ``global_step`` reaches ``N``: no ``finally``, no checkpoint on exit, as after ``kill -9`` or the
out-of-memory killer.
"""

from __future__ import annotations

import os
import signal

from lightning.pytorch.callbacks import Callback


class KillAtStep(Callback):
    """SIGKILL this process after the optimizer step that makes ``trainer.global_step == step``."""

    def __init__(self, step: int) -> None:
        if int(step) < 1:
            raise ValueError(f"callbacks.kill.step={step} must be >= 1")
        self.step = int(step)

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx) -> None:
        if trainer.global_step >= self.step:
            os.kill(os.getpid(), signal.SIGKILL)
