"""Optimizers, schedulers, warm-up, learning-rate scaling and augmentation: built from config, at any global
batch, and bad settings refused before any work."""

from __future__ import annotations

import pytest
import torch
from hydra.utils import instantiate

from posenet_lab.data.augment import AUGMENTATIONS, build_augmentation
from posenet_lab.train import ConfigError, train

from ..helpers import make_cfg, short


# ---------------------------------------------------------------------------------------------------------------
# Optimizers, schedulers, augmentation: from config, checked before any work


@pytest.mark.parametrize("overrides", [
    ["loss=photometric_ssim"],
    ["optimizer=adamw", "scheduler=cosine"],
    ["optimizer.fused=true"],
    ["data.augment=camera"],
    ["~scheduler"],
])
def test_extension_settings_train(tmp_path, tiny_data, overrides):
    result = train(make_cfg(tmp_path, tiny_data, "model=table1_row8", "debug=fdr", *overrides))
    assert result["global_step"] == 1 and result["metrics"]["train/loss"] > 0


def test_optimizer_and_scheduler_are_the_configured_classes(tmp_path, tiny_data):
    cfg = make_cfg(tmp_path, tiny_data, "model=table1_row8", "optimizer=adamw", "optimizer.lr=0.003",
                   "scheduler=cosine", "trainer.max_epochs=7")
    from posenet_lab.train import build_module

    module = build_module(cfg, instantiate(cfg.model), tmp_path / "figures")
    configured = module.configure_optimizers()
    assert isinstance(configured["optimizer"], torch.optim.AdamW)
    assert configured["optimizer"].param_groups[0]["lr"] == 0.003
    scheduler = configured["lr_scheduler"]["scheduler"]
    assert isinstance(scheduler, torch.optim.lr_scheduler.CosineAnnealingLR) and scheduler.T_max == 7
    default = build_module(make_cfg(tmp_path, tiny_data), instantiate(cfg.model), tmp_path).configure_optimizers()
    assert isinstance(default["optimizer"], torch.optim.Adam)  # experiment=default: Adam at 1e-3, cosine over 12
    assert default["optimizer"].param_groups[0]["initial_lr"] == 1e-3
    assert isinstance(default["lr_scheduler"]["scheduler"], torch.optim.lr_scheduler.CosineAnnealingLR)
    assert default["optimizer"].defaults["fused"] is None  # torch's choice unless optimizer.fused says otherwise
    fused = make_cfg(tmp_path, tiny_data, "optimizer.fused=true")
    assert build_module(fused, instantiate(cfg.model), tmp_path).configure_optimizers()["optimizer"].defaults["fused"]
    paper = make_cfg(tmp_path, tiny_data, "experiment=paper/table1_row8")  # the paper's Adam + halving
    paper_optim = build_module(paper, instantiate(paper.model), tmp_path).configure_optimizers()
    assert paper_optim["optimizer"].param_groups[0]["initial_lr"] == 2e-4
    assert paper_optim["lr_scheduler"]["scheduler"].milestones == {5: 1, 10: 1, 15: 1, 20: 1}


def test_warmup_scales_the_first_steps_and_leaves_the_schedule_alone(tmp_path, tiny_data):
    from types import SimpleNamespace

    from posenet_lab.train import build_module

    cfg = make_cfg(tmp_path, tiny_data, "model=table1_row8", "optimizer.lr=0.01", "optimizer.warmup_steps=4",
                   "optimizer.warmup_pairs=0")
    module = build_module(cfg, instantiate(cfg.model), tmp_path / "figures")
    weight = torch.nn.Parameter(torch.zeros(5))
    optimizer = module.optimizer_factory([weight])

    def closure():
        optimizer.zero_grad()
        (weight * torch.arange(1.0, 6.0)).sum().backward()  # a constant gradient: Adam's step is lr * factor
        return None

    moves = []
    for step in (0, 1, 9):
        module.trainer = SimpleNamespace(global_step=step)
        before = weight.detach().clone()
        module.optimizer_step(0, step, optimizer, closure)
        moves.append(float((before - weight.detach()).mean()))
        assert optimizer.param_groups[0]["lr"] == 0.01  # the scheduled rate is restored after each step
    assert moves == pytest.approx([0.01 / 4, 0.01 * 2 / 4, 0.01], rel=1e-3)


@pytest.mark.parametrize("batch,world,accumulate,steps", [(16, 1, 1, 16), (64, 1, 1, 4), (32, 2, 1, 4), (48, 1, 2, 3)])
def test_warmup_in_pairs_ramps_over_the_same_data_at_any_global_batch(tmp_path, tiny_data, batch, world, accumulate,
                                                                      steps):
    from types import SimpleNamespace

    from posenet_lab.train import build_module

    cfg = make_cfg(tmp_path, tiny_data, "model=table1_row8", "optimizer.warmup_pairs=256")
    module = build_module(cfg, instantiate(cfg.model), tmp_path / "figures")
    factors = []
    for step in range(steps + 2):
        module.trainer = SimpleNamespace(global_step=step, datamodule=SimpleNamespace(batch_size=batch),
                                         world_size=world, accumulate_grad_batches=accumulate)
        factors.append(module.warmup_factor(step))
    assert module.warmup_length() == steps  # 256 pairs over the global batch, rounded up (96 pairs: 2.67 -> 3)
    assert factors == pytest.approx([(k + 1) / steps for k in range(steps)] + [1.0, 1.0])
    if batch * world * accumulate == 16:  # at the batch it was written for, a ramp in pairs is the ramp in steps
        by_steps = build_module(make_cfg(tmp_path, tiny_data, "model=table1_row8", "optimizer.warmup_steps=16",
                                        "optimizer.warmup_pairs=0"),
                                instantiate(cfg.model), tmp_path / "figures")
        assert factors == pytest.approx([by_steps.warmup_factor(step) for step in range(steps + 2)])


def test_a_warmup_in_pairs_without_a_data_module_names_what_it_needs(tmp_path, tiny_data):
    from types import SimpleNamespace

    from posenet_lab.train import build_module

    cfg = make_cfg(tmp_path, tiny_data, "model=table1_row8", "optimizer.warmup_pairs=256")
    module = build_module(cfg, instantiate(cfg.model), tmp_path / "figures")
    module.trainer = SimpleNamespace(global_step=0, datamodule=None, world_size=1, accumulate_grad_batches=1)
    with pytest.raises(ValueError, match="optimizer.warmup_pairs count the pairs .* datamodule="):
        module.warmup_factor(0)  # trainer.fit(module, train_dataloaders=...) leaves trainer.datamodule None


def _configured_for(module, batch_size: int, world_size: int = 1, accumulate: int = 1, **trainer):
    """``configure_optimizers`` as Lightning calls it: with a trainer that knows the data and the run's length."""
    from types import SimpleNamespace

    module.trainer = SimpleNamespace(datamodule=SimpleNamespace(batch_size=batch_size), world_size=world_size,
                                     accumulate_grad_batches=accumulate, **trainer)
    return module.configure_optimizers()


def test_a_run_length_schedule_spans_the_run_at_any_batch(tmp_path, tiny_data):
    from posenet_lab.train import build_module

    cfg = make_cfg(tmp_path, tiny_data, "model=table1_row8", "scheduler=cosine_steps")
    module = build_module(cfg, instantiate(cfg.model), tmp_path / "figures")
    for steps in (40, 625):  # what Lightning estimates from the data, the batch and max_epochs (or max_steps)
        scheduler = _configured_for(module, 16, estimated_stepping_batches=steps)["lr_scheduler"]
        assert scheduler["interval"] == "step" and scheduler["scheduler"].T_max == steps
    cfg = make_cfg(tmp_path, tiny_data, "model=table1_row8", "scheduler=cosine", "~scheduler.T_max",
                   "+scheduler.run_length=T_max", "trainer.max_epochs=9")
    module = build_module(cfg, instantiate(cfg.model), tmp_path / "figures")
    assert _configured_for(module, 16, max_epochs=9)["lr_scheduler"]["scheduler"].T_max == 9  # epochs when per epoch


@pytest.mark.parametrize("rule,batch,world,accumulate,factor", [
    ("none", 256, 1, 1, 1.0), ("linear", 64, 1, 1, 4.0), ("linear", 64, 2, 2, 16.0), ("sqrt", 256, 1, 1, 4.0),
])
def test_lr_scaling_follows_the_global_batch(tmp_path, tiny_data, rule, batch, world, accumulate, factor):
    from posenet_lab.train import build_module

    cfg = make_cfg(tmp_path, tiny_data, "model=table1_row8", "optimizer.lr=0.001", f"optimizer.lr_scaling={rule}")
    module = build_module(cfg, instantiate(cfg.model), tmp_path / "figures")
    configured = _configured_for(module, batch, world, accumulate)
    assert configured["optimizer"].param_groups[0]["lr"] == pytest.approx(0.001 * factor)


@pytest.mark.parametrize("override,message", [
    ("optimizer.lr_scaling=cubic", "optimizer.lr_scaling='cubic' must be one of"),
    ("optimizer.lr_scaling=sqrt ~optimizer.lr", "optimizer.lr_scaling='sqrt' needs optimizer.lr to scale"),
    ("scheduler=multistep +scheduler.run_length=T_max",
     "scheduler.run_length='T_max' is not an argument of the scheduler"),
    ("scheduler=cosine_steps +scheduler.T_max=30", "scheduler.run_length='T_max' must name .*drop scheduler.T_max"),
    ("optimizer.warmup_steps=-3", "optimizer.warmup_steps=-3 must be a whole number"),
    ("optimizer.warmup_pairs=1.5", "optimizer.warmup_pairs=1.5 must be a whole number"),
    ("optimizer.warmup_steps=5 optimizer.warmup_pairs=80",
     "optimizer.warmup_steps=5 and optimizer.warmup_pairs=80: give the warm-up's length one way"),
    ("+optimizer.momentum=0.9", "optimizer: .*momentum"),
    ("+scheduler.step_size=3", "scheduler: .*step_size.* drop it with '~scheduler.step_size'"),
    ("scheduler.interval=batch", "scheduler.interval='batch' must be epoch or step"),
    ("loss.weights=every", "loss.weights='every'"),
    ("data.augment=fog", "data.augment='fog' is unknown; expected one of \\['camera'\\]"),
    ("data.augment=camera +data.augment_settings={gamma:[2.0,1.0]}",
     r"data\.augment_settings\.gamma=\[2\.0, 1\.0\] must be \[low, high\] with low <= high, both above 0$"),
    ("data.augment=camera +data.augment_settings={noise_std:-1}",
     r"data\.augment_settings\.noise_std=-1 must be a number >= 0$"),
    ("data.augment=camera +data.augment_settings={p:2}",
     r"data\.augment_settings\.p=2 must be a number within \[0, 1\]$"),
])
def test_bad_extension_settings_fail_before_any_work(tmp_path, override, message):
    cfg = make_cfg(tmp_path, tmp_path / "never_generated", *short(), *override.split())
    with pytest.raises((ConfigError, ValueError), match=message):
        train(cfg)
    assert not (tmp_path / "never_generated").exists()


def test_camera_augmentation_changes_intensities_only_and_shares_the_pair_draw():
    assert "camera" in AUGMENTATIONS.available()
    torch.manual_seed(0)
    augment = build_augmentation("camera", {"p": 1.0, "noise_std": 0.0})
    img = torch.rand(8, 1, 40, 60) * 0.6 + 0.2
    out1, out2 = augment(img, img.clone())
    assert out1.shape == img.shape and 0 <= float(out1.min()) and float(out1.max()) <= 1
    assert float((out1 - img).abs().mean()) > 1e-3  # it did something
    torch.testing.assert_close(out1, out2)  # the same draw for both images of a pair (no noise here)
    noisy1, noisy2 = build_augmentation("camera", {"p": 1.0, "noise_std": 0.02})(img, img.clone())
    assert float((noisy1 - noisy2).abs().mean()) > 1e-3  # sensor noise is independent per image
    assert build_augmentation(None) is None
    with pytest.raises(ValueError, match="data.augment_settings for data.augment='camera'.*gama"):
        build_augmentation("camera", {"gama": [1, 2]})


def test_augmentation_runs_on_training_batches_only(tmp_path, tiny_data):
    cfg = make_cfg(tmp_path, tiny_data, "data.augment=camera", "+data.augment_settings={p: 1.0}")
    datamodule = instantiate(cfg.data)
    batch = {"img1": torch.full((2, 1, 8, 8), 0.5), "img2": torch.full((2, 1, 8, 8), 0.5)}

    class Trainer:
        training = False

    datamodule.trainer = Trainer()
    assert datamodule.on_after_batch_transfer(batch, 0) is batch  # validation and test: untouched
    Trainer.training = True
    augmented = datamodule.on_after_batch_transfer(batch, 0)
    assert not torch.equal(augmented["img1"], batch["img1"])
