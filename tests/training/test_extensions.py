"""The extension points: homo8 accessors, losses (one defined outside the package among them), per-output
validation metrics, runs, hyper-parameters beside the final metrics (optimizers, schedulers, warm-up and
augmentation from config: test_optimizers.py)."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf

from posenet_lab.configs import compose
from posenet_lab.geometry import (
    homo8_attitude,
    homo8_rotation,
    homo8_tilt,
    homo8_translation,
    invert_homo8,
    make_homo8,
    with_translation,
    without_prior,
)
from posenet_lab.losses import Loss, PhotometricLoss, SupervisedLoss, TiltLoss, TrainingBatch
from posenet_lab.losses.photometric_ssim import PhotometricSSIMLoss, ssim_l1
from posenet_lab.models import CascadeOutput
from posenet_lab.runs import Run, RunError, find_runs, is_run, loss_name, run_config
from posenet_lab.train import train
from posenet_lab.training import PoseNetModule
from posenet_lab.training.loggers import run_hparams
from posenet_lab.training.validation import OUTPUT_METRICS, TiltMetrics, TranslationMetrics, metrics_for

from ..helpers import make_cfg, short


# ---------------------------------------------------------------------------------------------------------------
# homo8 accessors


def test_homo8_accessors_name_the_parts_and_round_trip():
    tilt, rotation, translation = torch.rand(4, 2), torch.rand(4, 3), torch.rand(4, 3)
    homo8 = make_homo8(tilt, rotation, translation)
    assert homo8.shape == (4, 8)
    assert torch.equal(homo8_tilt(homo8), tilt) and torch.equal(homo8_rotation(homo8), rotation)
    assert torch.equal(homo8_translation(homo8), translation)
    assert torch.equal(homo8_attitude(homo8), torch.cat([tilt, rotation], dim=-1))
    assert torch.equal(homo8_translation(make_homo8(tilt, rotation)), torch.zeros(4, 3))


def test_without_prior_and_with_translation_copy_and_keep_the_attitude():
    homo8 = torch.rand(3, 8)
    before = homo8.clone()
    zero = without_prior(homo8)
    assert torch.equal(homo8, before), "the input must not be changed"
    assert torch.equal(homo8_attitude(zero), homo8_attitude(homo8)) and not homo8_translation(zero).any()
    prior = with_translation(homo8, torch.tensor([0.1, -0.2, 0.3]))  # one prior broadcast to the batch
    assert torch.equal(homo8_translation(prior), torch.tensor([0.1, -0.2, 0.3]).expand(3, 3))
    # The geometry that uses them still inverts a pair exactly.
    torch.testing.assert_close(invert_homo8(invert_homo8(homo8.double())), homo8.double())


def test_accessors_refuse_a_vector_of_the_wrong_length():
    with pytest.raises(ValueError, match=r"homo8 must have shape \(\.\.\., 8\), got \(2, 7\)"):
        homo8_translation(torch.zeros(2, 7))


# ---------------------------------------------------------------------------------------------------------------
# Losses


def batch_and_output(stages: int = 3, batch: int = 2, hw=(32, 48)) -> tuple[TrainingBatch, CascadeOutput]:
    generator = torch.Generator().manual_seed(0)
    img1 = torch.rand(batch, 1, *hw, generator=generator)
    homo8 = torch.rand(batch, 8, generator=generator) * 0.1
    out = CascadeOutput(t_cam2=[homo8_translation(homo8) + 0.1 / (k + 1) for k in range(stages)],
                        tilt=homo8_tilt(homo8) + 0.05)
    for k in range(stages + 1):
        out.add_warp(img1 + 0.1 / (k + 1), torch.ones(batch, 1, *hw))
    return TrainingBatch(img1, img1.clone(), homo8, without_prior(homo8)), out


@pytest.mark.parametrize("name", ["supervised", "photometric", "photometric_ssim", "tilt", "supervised_endpoint",
                                  "supervised_tails"])
def test_every_loss_config_builds_a_loss(name):
    loss = instantiate(compose("train", [f"loss={name}"]).loss)
    assert isinstance(loss, Loss)
    data, out = batch_and_output()
    net = instantiate(compose("train", ["model=table4_row1" if name == "tilt" else "model=icstn3"]).model)
    loss.bind(net)
    result = loss(data, out)
    assert result.total.ndim == 0 and result.total > 0
    assert set(result.logs) == {f"loss_block{k + 1}" for k in range(len(net.blocks))}


def test_the_quadratic_tail_takes_over_beyond_the_crossover():
    from posenet_lab.losses.supervised_tails import SupervisedTailsLoss

    homo8 = torch.zeros(3, 8)
    errors = torch.tensor([[0.01, 0.0, 0.0], [0.05, 0.0, 0.0], [-0.4, 0.0, 0.0]], requires_grad=True)
    batch = TrainingBatch(torch.zeros(3, 1, 4, 4), torch.zeros(3, 1, 4, 4), homo8, without_prior(homo8))
    loss = SupervisedTailsLoss(crossover=0.05, weights="endpoint")
    loss(batch, CascadeOutput(t_cam2=[errors])).total.backward()
    # per component: d/de [sqrt(e^2 + eps^2) + e^2 / (2 c)] = sign(e) + e / c, over the mean of 9 components
    expected = torch.tensor([1 + 0.01 / 0.05, 1 + 1.0, -(1 + 0.4 / 0.05)]) / 9
    torch.testing.assert_close(errors.grad[:, 0], expected, rtol=1e-4, atol=1e-6)
    with pytest.raises(ValueError, match="loss.crossover must be > 0"):
        SupervisedTailsLoss(crossover=0)


def test_stage_weights_give_the_total():
    data, out = batch_and_output(stages=3)
    loss = SupervisedLoss(weights=[0.0, 0.0, 1.0])
    result = loss(data, out)
    torch.testing.assert_close(result.total, result.logs["loss_block3"])
    multistage = SupervisedLoss()(data, out)
    expected = sum(w * multistage.logs[f"loss_block{k + 1}"] for k, w in enumerate([0.2, 0.3, 0.5]))
    torch.testing.assert_close(multistage.total, expected)


def test_a_loss_that_does_not_fit_the_network_is_refused_with_its_outputs():
    tilt_net = instantiate(compose("train", ["model=table4_row1"]).model)
    with pytest.raises(ValueError, match=r"loss=supervised trains the network output 't'.*outputs \['tilt'\]"):
        SupervisedLoss().bind(tilt_net)
    icstn = instantiate(compose("train", ["model=icstn3"]).model)
    with pytest.raises(ValueError, match=r"loss.weights: loss weights \[1.0\] must have one entry per block \(3\)"):
        PhotometricLoss(weights=[1.0]).bind(icstn)
    with pytest.raises(ValueError, match="loss.weights='every'"):
        TiltLoss(weights="every")


def test_ssim_l1_is_zero_for_identical_images_and_ignores_invalid_pixels():
    img = torch.rand(2, 1, 24, 40, generator=torch.Generator().manual_seed(1))
    valid = torch.ones_like(img)
    assert float(ssim_l1(img, img, valid)) == pytest.approx(0.0, abs=1e-6)
    other = img.clone()
    other[..., :, :20] = torch.rand(2, 1, 24, 20)
    valid_right = valid.clone()
    valid_right[..., :, :20] = 0
    # Only the right half counts (its SSIM windows must not reach into the changed half): zero error.
    assert float(ssim_l1(img, other, valid_right)) == pytest.approx(0.0, abs=1e-6)
    assert float(ssim_l1(img, other, valid)) > 0.05
    with pytest.raises(ValueError, match="loss.window_size=4"):
        PhotometricSSIMLoss(window_size=4)


def test_ssim_loss_gains_nothing_by_warping_image_2_out_of_view():
    """The degenerate minimum of a masked mean: a stage whose warp is invalid everywhere must score the error the
    pair had before the cascade, not zero; a stage that aligns the pair scores less than that."""
    generator = torch.Generator().manual_seed(0)
    img1 = torch.rand(2, 1, 24, 40, generator=generator)
    derotated = torch.rand(2, 1, 24, 40, generator=generator)
    ones = torch.ones_like(img1)
    out = CascadeOutput(t_cam2=[torch.zeros(2, 3), torch.zeros(2, 3)])
    out.add_warp(derotated, ones)                      # before the cascade
    out.add_warp(torch.zeros_like(img1), torch.zeros_like(img1))   # stage 1: everything out of view
    out.add_warp(img1.clone(), ones)                   # stage 2: aligned
    batch = TrainingBatch(img1, derotated, torch.zeros(2, 8), torch.zeros(2, 8))
    out_of_view, aligned = PhotometricSSIMLoss(weights=[0.5, 0.5]).stage_losses(batch, out)
    before = ssim_l1(img1, derotated, ones)
    torch.testing.assert_close(out_of_view, before)
    assert float(aligned) < 1e-6 < float(before)


class EndpointL1(Loss):
    """A loss defined outside the package, as a user would: one class, named by ``loss._target_``."""

    name = "endpoint_l1"
    trains = "t"

    def stage_losses(self, batch, out):
        return [(out.t_cam2[-1] - homo8_translation(batch.homo8_true)).abs().mean() for _ in out.t_cam2]


def test_a_new_loss_trains_through_its_target_alone(tmp_path, tiny_data):
    cfg = make_cfg(tmp_path, tiny_data, "model=table1_row8", "debug=fdr", "loss=supervised",
                   f"loss._target_={__name__}.EndpointL1")
    result = train(cfg)
    assert result["loss"] == "endpoint_l1" and result["global_step"] == 1


# ---------------------------------------------------------------------------------------------------------------
# Validation metrics follow the network's declared outputs


def test_validation_metrics_follow_the_declared_outputs():
    tilt_net = instantiate(compose("train", ["model=table4_row1"]).model)
    icstn = instantiate(compose("train", ["model=icstn3"]).model)
    assert set(OUTPUT_METRICS.available()) >= {"t", "tilt"}
    assert {k: type(v) for k, v in metrics_for(tilt_net).items()} == {"tilt": TiltMetrics}
    assert {k: type(v) for k, v in metrics_for(icstn).items()} == {"t": TranslationMetrics}

    class WithExtraOutput(torch.nn.Module):
        output_names = ("t", "something_new")

    assert set(metrics_for(WithExtraOutput())) == {"t"}  # an output without metrics is simply not measured



def test_a_module_outside_a_trainer_gathers_its_own_rows(tmp_path, tiny_data):
    """One process, or none attached (a notebook computing an epoch's metrics by hand): the rows as they are."""
    from posenet_lab.train import build_module

    cfg = make_cfg(tmp_path, tiny_data, "model=table1_row8")
    module = build_module(cfg, instantiate(cfg.model), tmp_path / "figures")
    rows = module._gathered([torch.ones(2, 3), torch.zeros(1, 3)])
    assert torch.equal(rows, torch.tensor([[1.0] * 3, [1.0] * 3, [0.0] * 3]))

def _translation_metrics(predict) -> tuple[TranslationMetrics, dict[str, float]]:
    """TranslationMetrics over 4 batches whose predictions are ``predict(true translations)``."""
    metrics = TranslationMetrics()
    for k in range(4):
        batch, out = batch_and_output(stages=2, batch=8)
        homo8 = torch.rand(8, 8, generator=torch.Generator().manual_seed(k)) * 0.2 - 0.1
        batch = TrainingBatch(batch.img1, batch.img2, homo8, without_prior(homo8))
        out.t_cam2[-1] = predict(homo8_translation(homo8))
        metrics.update(batch, out)
    return metrics, metrics.compute("val", torch.cat)


def test_a_collapsed_network_is_told_by_the_spread_of_its_predictions():
    good, numbers = _translation_metrics(lambda t: t + 0.01 * torch.randn(t.shape, generator=torch.Generator()))
    assert 0.9 < numbers["val/t_spread"] < 1.1 and good.diagnose("val", numbers) == []
    # One answer for every pair (with float noise): val/epe as zero's, and the log says what happened and what to do.
    collapsed, numbers = _translation_metrics(lambda t: torch.full_like(t, 0.02) + 1e-5 * torch.rand(t.shape))
    assert numbers["val/t_spread"] < 1e-3
    (message,) = collapsed.diagnose("val", numbers)
    assert "val/t_spread" in message and "collapsed" in message and "optimizer.warmup_pairs" in message
    assert f"{numbers['val/zero_epe']:.4g}" in message
    # Not measurable from one pair: no number, no warning.
    single = TranslationMetrics()
    batch, out = batch_and_output(stages=2, batch=1)
    single.update(batch, out)
    assert "val/t_spread" not in single.compute("val", torch.cat) and single.diagnose("val", {}) == []


def test_training_logs_the_warning_for_a_collapsed_network(tmp_path, tiny_data, caplog, monkeypatch):
    """The module passes every output metric's warnings to the log after each validation (not the sanity check)."""
    monkeypatch.setattr(TranslationMetrics, "diagnose", lambda self, stage, metrics: [f"{stage} looked at"])
    cfg = make_cfg(tmp_path, tiny_data, "model=table1_row8", "loss=supervised", *short(), "test=false",
                   "export=false")
    with caplog.at_level("WARNING", logger="posenet_lab.training.module"):
        train(cfg)
    warnings = [r.getMessage() for r in caplog.records if r.name == "posenet_lab.training.module"]
    assert warnings.count("val looked at") == cfg.trainer.max_epochs


def test_tilt_network_cascade_returns_the_tilt_and_its_warp():
    net = instantiate(compose("train", ["model=table4_row1"]).model).eval()
    from posenet_lab.models.deploy import example_inputs

    img1, img2, pose = example_inputs(net, batch=2)
    with torch.no_grad():
        out = net.cascade(img1, img2, pose, return_warps=True)
        assert out.tilt.shape == (2, 2) and len(out.img2_warped) == 1
        torch.testing.assert_close(out.final("tilt"), net(img1, img2, pose))


def test_validation_metrics_are_float32_under_bf16_autocast(tmp_path, tiny_data):
    from posenet_lab.data import PairDataset
    from posenet_lab.metrics import epe_world
    from posenet_lab.train import build_module

    cfg = make_cfg(tmp_path, tiny_data, "model=table2_row6")
    module = build_module(cfg, instantiate(cfg.model), tmp_path / "figures").eval()
    dataset = PairDataset(tiny_data / "val")
    batch = torch.utils.data.default_collate([dataset[i] for i in range(4)])
    data = PoseNetModule.training_batch(batch)
    with torch.no_grad(), torch.autocast("cpu", dtype=torch.bfloat16):  # as trainer.precision=bf16-mixed runs it
        module._evaluate(batch, 1, "val")
        out = module.run_net(data, True)
    with torch.no_grad():
        expected = epe_world(out.final("t").float(), data.homo8_true)
    got = module.output_metrics["t"].rows["epe"][0]
    torch.testing.assert_close(got, expected, rtol=1e-6, atol=1e-7)  # bf16 matmuls would round them to ~1e-3


# ---------------------------------------------------------------------------------------------------------------
# Runs


def test_train_writes_the_run_config_and_run_reads_it(tmp_path, tiny_data):
    cfg = make_cfg(tmp_path, tiny_data, "model=table1_row8", *short("export=false", "test=false"))
    result = train(cfg)
    run = Run(result["run_dir"])
    assert (run.path / "config.yaml").exists() and is_run(run.path)
    assert run.config.model.name == "table1_row8" and "hydra" not in run.config
    assert run.checkpoint("best").exists() and run.checkpoint("last").name == "last.ckpt"
    net, _ = run.network()
    assert len(net.blocks) == 4
    assert run.metrics()["global_step"] == 2 and find_runs([run.path]) == [run.path]
    assert loss_name(run.config.loss) == "photometric"


def test_runs_of_older_versions_are_read_from_their_hydra_config(tmp_path):
    old = tmp_path / "old_run"
    (old / ".hydra").mkdir(parents=True)
    legacy = compose("train", ["model=table1_row8"])
    legacy_dict = OmegaConf.to_container(legacy, resolve=False)
    legacy_dict["loss"] = {"name": "supervised", "weights": "multistage", "alpha": 0.5, "epsilon": 1e-9}
    OmegaConf.save(OmegaConf.create(legacy_dict), old / ".hydra" / "config.yaml")
    assert is_run(old) and run_config(old).model.name == "table1_row8"
    assert loss_name(run_config(old).loss) == "supervised"
    with pytest.raises(RunError, match="not a training run folder"):
        run_config(tmp_path)
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "config.yaml").write_text("model:\n  name: table1_row8\n  blocks: [unclosed\nloss: {}\n")
    with pytest.raises(RunError, match=r"broken/config\.yaml, line \d+: the run's config is not valid YAML"):
        run_config(broken)


def test_final_metrics_are_logged_with_the_hyper_parameters(tmp_path, tiny_data):
    from tensorboard.backend.event_processing.event_file_loader import EventFileLoader

    cfg = make_cfg(tmp_path, tiny_data, "model=table1_row8", "logger=default", "optimizer.lr=0.0007",
                   *short("export=false"))
    train(cfg)
    events = sorted(Path(tmp_path / "run" / "tensorboard").rglob("events.out.tfevents.*"))
    assert events
    tags, plugin_data = set(), b""
    for path in events:
        for event in EventFileLoader(str(path)).Load():
            for value in event.summary.value:
                tags.add(value.tag)
                if value.tag == "_hparams_/session_start_info":
                    plugin_data += value.metadata.plugin_data.content
    assert {"_hparams_/experiment", "_hparams_/session_start_info", "val/epe", "test/epe"} <= tags
    assert b"optimizer.lr" in plugin_data and b"model" in plugin_data


def test_run_hparams_are_flat_scalars():
    config = OmegaConf.to_container(compose("train", ["experiment=paper/table2_row6"]), resolve=False)
    flat = run_hparams(config)
    assert flat["model"] == "table2_row6" and flat["optimizer.lr"] == 2e-4
    assert flat["loss._target_"] == "posenet_lab.losses.SupervisedLoss"
    assert flat["scheduler.milestones"] == "[5, 10, 15, 20]"
    assert all(isinstance(v, bool | int | float | str) for v in flat.values())


def test_module_names_no_model_type_or_loss():
    import inspect

    import posenet_lab.training.module as module

    source = inspect.getsource(module)
    for word in ("TiltNet", "PoseNet(", "isinstance", '"photometric"', '"supervised"', '"tilt"', "[:, 5:]"):
        assert word not in source, word
    data = PoseNetModule.training_batch({"img1": torch.zeros(1), "img2": torch.zeros(1), "homo8": torch.ones(1, 8)})
    assert not homo8_translation(data.pose_input).any() and homo8_attitude(data.pose_input).all()


def test_overfit_tool_trains_the_configured_loss_on_one_batch(tiny_data, tmp_path):
    from benchmarks.overfit import main as overfit

    result = overfit(["--data", str(tiny_data / "train"), "--pairs", "2", "--steps", "2", "--every", "1",
                      "model=table1_row8", "loss=photometric_ssim", "optimizer.warmup_steps=2"])
    assert [h["step"] for h in result["history"]] == [0, 1, 2] and result["samples"] == 4  # both directions
    assert all(h["loss"] > 0 and h["epe"] > 0 for h in result["history"]) and result["zero_epe"] > 0
    assert result["history"][1]["epe"] != result["history"][0]["epe"]  # the optimizer stepped
    first, last = result["history"][0], result["history"][-1]
    assert len(first["block_t_px"]) == len(first["block_grad_norm"]) == 4  # table1_row8: four blocks
    assert all(g > 0 for g in first["block_grad_norm"]) and "block_grad_norm" not in last  # no step after the last
    with pytest.raises(SystemExit, match="--data .* is not a native data set"):
        overfit(["--data", str(tmp_path / "nothing")])
