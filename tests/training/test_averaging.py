"""The weight average (``callbacks=[...,ema]``): validated, checkpointed, tested and resumed as the average."""

from __future__ import annotations

from pathlib import Path

import lightning as L
import pytest
import torch
from torch import nn
from torch.utils.data import DataLoader, TensorDataset

from posenet_lab.configs import compose
from posenet_lab.models.deploy import example_inputs
from posenet_lab.runs import load_network, network_state
from posenet_lab.train import train
from posenet_lab.training.averaging import EMAWeightAveraging

from ..helpers import make_cfg, short


class Regression(L.LightningModule):
    """A linear layer fitted by SGD; its test step records the weights it is scored with."""

    def __init__(self) -> None:
        super().__init__()
        torch.manual_seed(0)
        self.layer = nn.Linear(3, 1)
        self.tested_with: list[torch.Tensor] = []

    def training_step(self, batch, batch_idx):
        x, y = batch
        return (self.layer(x) - y).square().mean()

    def validation_step(self, batch, batch_idx):
        x, y = batch
        self.log("val/loss", (self.layer(x) - y).square().mean())

    def test_step(self, batch, batch_idx):
        self.tested_with.append(self.layer.weight.detach().clone())

    def configure_optimizers(self):
        return torch.optim.SGD(self.parameters(), lr=0.1)


def loader() -> DataLoader:
    generator = torch.Generator().manual_seed(1)
    x = torch.randn(64, 3, generator=generator)
    return DataLoader(TensorDataset(x, x @ torch.tensor([[1.0], [-2.0], [0.5]])), batch_size=8)


class LargeBatchRegression(Regression):
    """The same, saying that each of its steps is a global batch of 32 pairs (as ``PoseNetModule`` does)."""

    def global_batch(self) -> int:
        return 32


def fit(tmp_path: Path, epochs: int, ckpt_path: str | None = None, module: L.LightningModule | None = None,
        average: EMAWeightAveraging | None = None) -> tuple[L.Trainer, Regression]:
    module = module or Regression()
    average = average or EMAWeightAveraging(decay=0.7)
    trainer = L.Trainer(max_epochs=epochs, callbacks=[average], default_root_dir=tmp_path,
                        logger=False, enable_progress_bar=False, enable_model_summary=False, accelerator="cpu",
                        deterministic=True)
    trainer.fit(module, train_dataloaders=loader(), val_dataloaders=loader(), ckpt_path=ckpt_path,
                weights_only=False)
    return trainer, module


def checkpoint(tmp_path: Path) -> tuple[Path, dict]:
    path = next((tmp_path / "checkpoints").glob("*.ckpt"))
    return path, torch.load(path, weights_only=True)


def test_the_checkpoint_holds_the_average_and_the_current_weights(tmp_path):
    trainer, module = fit(tmp_path, epochs=2)
    _, saved = checkpoint(tmp_path)
    average, current = saved["state_dict"]["layer.weight"], saved["current_model_state"]["layer.weight"]
    assert not torch.allclose(average, current)  # after 16 steps at decay 0.7 the average lags the weights
    assert torch.equal(module.layer.weight.detach(), average)  # training ends with the average in the network


def test_a_test_from_the_checkpoint_scores_the_average(tmp_path):
    trainer, module = fit(tmp_path, epochs=2)
    path, saved = checkpoint(tmp_path)
    with torch.no_grad():
        module.layer.weight.zero_()  # whatever the module holds, the checkpoint's weights are tested
    trainer.test(module, dataloaders=loader(), ckpt_path=str(path), weights_only=True, verbose=False)
    assert torch.equal(module.tested_with[0], saved["state_dict"]["layer.weight"])
    assert not torch.equal(module.tested_with[0], saved["current_model_state"]["layer.weight"])


def test_a_resumed_fit_goes_on_with_both_the_weights_and_the_average(tmp_path):
    fit(tmp_path / "whole", epochs=2)
    fit(tmp_path / "first", epochs=1)
    first, _ = checkpoint(tmp_path / "first")
    fit(tmp_path / "resumed", epochs=2, ckpt_path=str(first))
    _, whole = checkpoint(tmp_path / "whole")
    _, resumed = checkpoint(tmp_path / "resumed")
    for part in ("state_dict", "current_model_state"):
        assert torch.equal(whole[part]["layer.weight"], resumed[part]["layer.weight"]), part


def test_a_reference_batch_keeps_the_average_span_in_pairs(tmp_path):
    # decay 0.7 for steps of 8 pairs; the module's steps are of 32: the average uses 0.7 ** 4 per step
    fit(tmp_path / "reference", epochs=2, module=LargeBatchRegression(),
        average=EMAWeightAveraging(decay=0.7, reference_batch_size=8))
    fit(tmp_path / "direct", epochs=2, average=EMAWeightAveraging(decay=0.7**4))
    fit(tmp_path / "unscaled", epochs=2, average=EMAWeightAveraging(decay=0.7))
    _, reference = checkpoint(tmp_path / "reference")
    _, direct = checkpoint(tmp_path / "direct")
    _, unscaled = checkpoint(tmp_path / "unscaled")
    assert torch.equal(reference["state_dict"]["layer.weight"], direct["state_dict"]["layer.weight"])
    assert not torch.allclose(reference["state_dict"]["layer.weight"], unscaled["state_dict"]["layer.weight"])
    assert EMAWeightAveraging(decay=0.999, reference_batch_size=16).step_decay(16) == 0.999  # the recipe's batch
    assert EMAWeightAveraging(decay=0.999).step_decay(128) == 0.999  # no reference: as given


class RecordWeights(L.Callback):
    """The weights after every optimizer step, by the zero-based index of that step."""

    def __init__(self) -> None:
        self.after_step: list[torch.Tensor] = []

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx):
        self.after_step.append(pl_module.layer.weight.detach().clone())


def test_the_average_is_the_moving_average_of_the_steps_it_is_updated_at(tmp_path):
    # updated after steps 4, 6, ..., 14 (every 2nd from step 3 on; 16 steps in 2 epochs): the first update copies
    record, module = RecordWeights(), Regression()
    average = EMAWeightAveraging(decay=0.6, update_every_n_steps=2, update_starting_at_step=3)
    trainer = L.Trainer(max_epochs=2, callbacks=[record, average], default_root_dir=tmp_path, logger=False,
                        enable_progress_bar=False, enable_model_summary=False, accelerator="cpu", deterministic=True)
    trainer.fit(module, train_dataloaders=loader(), val_dataloaders=loader(), weights_only=False)
    assert len(record.after_step) == 16
    expected = record.after_step[4]
    for step in range(6, 16, 2):
        expected = 0.6 * expected + 0.4 * record.after_step[step]
    assert torch.allclose(module.layer.weight.detach(), expected, rtol=0, atol=1e-6)
    assert not torch.allclose(module.layer.weight.detach(), record.after_step[-1])
    assert [average.should_update(step_idx=i) for i in range(2, 7)] == [False, False, True, False, True]
    assert not average.should_update(epoch_idx=1)  # never per epoch


def test_a_reference_batch_needs_a_module_that_knows_its_global_batch(tmp_path):
    with pytest.raises(ValueError, match="callbacks.ema.reference_batch_size=8.*Regression has no global_batch"):
        fit(tmp_path, epochs=1, average=EMAWeightAveraging(decay=0.7, reference_batch_size=8))


def test_training_with_ema_tests_and_exports_the_average(tmp_path, tiny_data):
    cfg = make_cfg(tmp_path, tiny_data, "model=table1_row8", "callbacks=[no_progress,ema]", "callbacks.ema.decay=0.5",
                   *short("trainer.limit_train_batches=3"))
    result = train(cfg)
    saved = torch.load(result["best_checkpoint"], weights_only=True)
    average = network_state(saved)
    current = network_state({"state_dict": saved["current_model_state"]})
    assert any(not torch.equal(average[k], current[k]) for k in average)
    assert "test/epe" in result["metrics"]
    run = Path(result["run_dir"])
    net, _ = load_network(run)  # what evaluate, fly and export load: the average
    for key, value in net.state_dict().items():
        assert torch.equal(value, average[key]), key
    inputs = example_inputs(net, batch=2)
    program = torch.export.load(str(run / "export" / "model.pt2")).module()  # the export is the average too
    with torch.no_grad():
        assert torch.allclose(program(*inputs), net(*inputs), atol=1e-5)
    assert compose("train", ["callbacks=ema"]).callbacks.ema.decay == 0.999
    assert compose("train", ["callbacks=ema"]).callbacks.ema.reference_batch_size == 16
    fast = compose("train", ["experiment=cpu_fast"])  # the time-to-quality recipe validates the average
    assert fast.callbacks.ema.decay == 0.999 and fast.trainer.val_check_interval == 0.5


@pytest.mark.parametrize("setting", ["callbacks.ema.decay=1.5", "callbacks.ema.decay=-0.1", "callbacks.ema.decay=1",
                                     "callbacks.ema.update_every_n_steps=0", "callbacks.ema.reference_batch_size=0",
                                     "callbacks.ema.reference_batch_size=2.5",
                                     "callbacks.ema.update_every_n_steps=true", "callbacks.ema.decay=false",
                                     "callbacks.ema.decay=nan", "callbacks.ema.update_starting_at_step=-1"])
def test_a_bad_average_setting_fails_before_any_work(tmp_path, tiny_data, setting):
    cfg = make_cfg(tmp_path, tiny_data, "callbacks=[no_progress,ema]", setting, *short())
    with pytest.raises(Exception, match=setting.split("=")[0]):
        train(cfg)
    assert not (Path(cfg.paths.output_dir) / "config.yaml").exists()
