"""The one interface every training objective implements (``conf/loss/<name>.yaml`` builds it with ``_target_``).

A loss is given the batch and what the network returned, and gives the weighted total and what to log::

    loss = hydra.utils.instantiate(cfg.loss)     # e.g. SupervisedLoss(weights="multistage")
    loss.bind(net)                               # checks the network and the stage weights, before any work
    out = net.cascade(batch.img1, batch.img2, batch.pose_input, return_warps=loss.needs_warps)
    result = loss(batch, out)                    # result.total, result.logs

A new loss is one file with a subclass of :class:`Loss` (``stage_losses``, and the class attributes below) and
one config naming it; the LightningModule does not change.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

from torch import Tensor, nn

from posenet_lab.models import CascadeOutput

from .charbonnier import ALPHA, EPSILON
from .multistage import stage_weights, weighted_sum


@dataclass
class TrainingBatch:
    """A batch as the training step sees it (after the bidirectional augmentation).

    Attributes:
        img1, img2: ``(B, 1, H, W)`` in [0, 1].
        homo8_true: ``(B, 8)`` ground truth camera 1 -> camera 2 (labels, where a data set has them).
        pose_input: ``(B, 8)`` what the network is given: the attitude and the initial translation (zeros or a
            prior).

    Example:
        >>> import torch
        >>> images = torch.zeros(2, 1, 4, 6)
        >>> len(TrainingBatch(images, images, torch.zeros(2, 8), torch.zeros(2, 8)))
        2
    """

    img1: Tensor
    img2: Tensor
    homo8_true: Tensor
    pose_input: Tensor

    def __len__(self) -> int:
        return len(self.img1)


@dataclass
class LossOutput:
    """What a loss returns.

    Attributes:
        total: the scalar tensor to minimise.
        logs: named scalar tensors, logged as ``train/<name>``.

    Example:
        >>> import torch
        >>> LossOutput(torch.tensor(0.5)).logs
        {}
    """

    total: Tensor
    logs: dict[str, Tensor] = field(default_factory=dict)


class Loss(ABC):
    """A multi-stage training objective.

    Class attributes a subclass sets:
        name: a short label (reports, ``metrics.json``).
        trains: the network output it trains, one of the network's ``output_names`` (``t``, ``tilt``...).
        needs_warps: the loss reads image 2 warped by every stage (``CascadeOutput.img2_warped``).

    Args:
        weights: ``multistage`` (the paper's per-block weights), ``endpoint`` (last block only) or one number per
            block.
        alpha, epsilon: the Charbonnier penalty's (the published values 0.5 and 1e-9).

    Example:
        >>> import torch
        >>> from posenet_lab.geometry import homo8_translation
        >>> class MeanAbsolute(Loss):
        ...     name = "mean_absolute"
        ...     def stage_losses(self, batch, out):
        ...         return [(t - homo8_translation(batch.homo8_true)).abs().mean() for t in out.t_cam2]
        >>> images = torch.zeros(2, 1, 4, 6)
        >>> batch = TrainingBatch(images, images, torch.zeros(2, 8), torch.zeros(2, 8))
        >>> out = CascadeOutput(t_cam2=[torch.ones(2, 3), torch.zeros(2, 3)])  # two blocks
        >>> result = MeanAbsolute(weights=[0.5, 0.5])(batch, out)
        >>> result.total.item(), sorted(result.logs)
        (0.5, ['loss_block1', 'loss_block2'])
    """

    name: ClassVar[str] = "loss"
    trains: ClassVar[str] = "t"
    needs_warps: ClassVar[bool] = False

    def __init__(self, weights: str | Sequence[float] = "multistage", alpha: float = ALPHA,
                 epsilon: float = EPSILON) -> None:
        if isinstance(weights, str) and weights not in ("multistage", "endpoint"):
            raise ValueError(f"loss.weights={weights!r}: use multistage, endpoint or a list of numbers")
        self.weights = weights if isinstance(weights, str) else [float(w) for w in weights]
        self.alpha, self.epsilon = float(alpha), float(epsilon)
        self._stage_weights: list[float] | None = None

    def bind(self, net: nn.Module) -> None:
        """Check that this loss fits ``net`` (its outputs, its number of stages); raises ``ValueError`` naming
        the setting, before any data is read.

        Args:
            net: the network, with ``output_names`` and ``blocks`` (its stages).

        Example:
            >>> from types import SimpleNamespace
            >>> from posenet_lab.losses import TiltLoss
            >>> TiltLoss().bind(SimpleNamespace(name="posenet", output_names=("t",), blocks=[None]))
            Traceback (most recent call last):
                ...
            ValueError: loss=tilt trains the network output 'tilt', but model 'posenet' outputs ['t']; ...
        """
        outputs = tuple(getattr(net, "output_names", ()))
        if self.trains not in outputs:
            raise ValueError(
                f"loss={self.name} trains the network output {self.trains!r}, but model "
                f"{getattr(net, 'name', type(net).__name__)!r} outputs {list(outputs)}; choose a loss that trains "
                "one of them (translation networks: supervised, photometric...; tilt networks: tilt)"
            )
        self._stage_weights = self.block_weights(len(net.blocks))

    def block_weights(self, num_blocks: int) -> list[float]:
        """This loss's weight of each of ``num_blocks`` stages (:func:`~posenet_lab.losses.stage_weights`).

        Args:
            num_blocks: the network's number of blocks.

        Returns:
            ``num_blocks`` weights (``ValueError`` naming ``loss.weights`` when they do not fit).

        Example:
            >>> from posenet_lab.losses import SupervisedLoss
            >>> SupervisedLoss().block_weights(3), SupervisedLoss(weights="endpoint").block_weights(3)
            ([0.2, 0.3, 0.5], [0.0, 0.0, 1.0])
        """
        try:
            return stage_weights(num_blocks, self.weights)
        except ValueError as error:
            raise ValueError(f"loss.weights: {error}") from None

    @property
    def follows_progress(self) -> bool:
        """Whether this loss changes over training, so the training step must call :meth:`set_progress`."""
        return False

    def set_progress(self, pairs_seen: int) -> None:
        """Told before every training step how many training pairs the run has stepped over (``global_step`` x
        the global batch), for a loss whose form changes over training (``loss=photometric_ssim``'s SSIM share);
        the default ignores it.

        Args:
            pairs_seen: pairs of the optimizer steps already taken (0 at the first step).
        """

    @abstractmethod
    def stage_losses(self, batch: TrainingBatch, out: CascadeOutput) -> list[Tensor]:
        """One scalar loss per stage (block) of the network.

        Args:
            batch: the training batch.
            out: what the network returned (:class:`~posenet_lab.models.CascadeOutput`).

        Returns:
            one scalar tensor per stage, first block first.
        """

    def __call__(self, batch: TrainingBatch, out: CascadeOutput) -> LossOutput:
        """The weighted total of :meth:`stage_losses` and each stage's loss (``loss_block<k>``) to log.

        Args:
            batch: the training batch.
            out: what the network returned.

        Returns:
            the :class:`LossOutput`.
        """
        stages = self.stage_losses(batch, out)
        weights = self._stage_weights or self.block_weights(len(stages))
        total = weighted_sum(stages, weights) if len(stages) > 1 else stages[0]
        logs = {f"loss_block{k + 1}": stage for k, stage in enumerate(stages)}
        return LossOutput(total, logs)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(weights={self.weights!r}, alpha={self.alpha}, epsilon={self.epsilon})"
