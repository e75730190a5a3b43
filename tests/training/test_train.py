"""The training platform, LHT style, in process: composed configs in tmp_path, fast dev runs, the export round
trip, resume, what is refused before any work, and the training settings (stop at a target, bf16, init_from and
train_only, space-to-depth, torch.compile, channels-last). The command line, sweeps and launchers:
test_train_cli.py."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf

from posenet_lab.configs import compose
from posenet_lab.models.deploy import example_inputs, onnx_session, run_onnx
from posenet_lab.models.paper import ALIASES
from posenet_lab.summary import model_names
from posenet_lab.train import ConfigError, train
from posenet_lab.training import NonFiniteLossError
from posenet_lab.runs import RunError, load_network

from ..helpers import RECORDED_GRAPHS, make_cfg, recording_backend, short


def test_train_config_composes_with_every_group():
    cfg = compose("train", ["model=pyramid4", "loss=photometric"])
    assert set(cfg) >= {"data", "model", "loss", "optimizer", "trainer", "callbacks", "logger", "paths"}
    # experiment=default, the laptop recipe: Adam at 1e-3 with a two-epoch ramp, cosine over 16 epochs
    assert cfg.optimizer.lr == 1e-3 and list(cfg.optimizer.betas) == [0.9, 0.999] and cfg.optimizer.warmup_pairs == 2048
    assert cfg.scheduler.T_max == cfg.trainer.max_epochs == 16 and cfg.data.num_pairs.train == 1024
    assert cfg.data.batch_size == 16 and cfg.bidirectional
    paper = compose("train", ["experiment=paper/table3_row4_selfsup"])  # the paper's protocol, as published
    assert paper.optimizer.lr == 2e-4 and paper.optimizer.warmup_pairs == 0 and paper.data.num_pairs is None
    assert list(paper.scheduler.milestones) == [5, 10, 15, 20] and paper.trainer.max_epochs == 25
    assert paper.model.name == "table2_row4" and paper.loss.levels == 1 and paper.data.batch_size == 16


CASES = [(m, "tilt") if m.startswith("table4") else (m, loss)
         for m in model_names() if m not in ALIASES for loss in ("photometric", "supervised")]
CASES = sorted(set(CASES))


@pytest.mark.parametrize("model,loss", CASES)
def test_fast_dev_run(model, loss, tmp_path, tiny_data):
    cfg = make_cfg(tmp_path, tiny_data, f"model={model}", f"loss={loss}", "debug=fdr")
    result = train(cfg)
    assert result["global_step"] == 1
    assert result["metrics"]["train/loss"] > 0 and result["metrics"]["val/epe"] > 0


def test_train_test_export_round_trip(tmp_path, tiny_data):
    cfg = make_cfg(tmp_path, tiny_data, "model=table1_row8", "loss=supervised", *short())
    result = train(cfg)
    run = Path(result["run_dir"])
    assert (run / "checkpoints" / "last.ckpt").exists()
    metrics = json.loads((run / "metrics.json").read_text())
    assert {"val/epe", "test/epe", "test/epe_std_x", "test/zero_epe", "val/epe_worst_share",
            "test/epe_without_worst"} <= set(metrics["metrics"])
    # With few validation pairs the worst 1 % is one pair: a share of the squared error, and the rest's RMSE below.
    assert 0 < metrics["metrics"]["test/epe_worst_share"] <= 1
    assert metrics["metrics"]["test/epe_without_worst"] <= metrics["metrics"]["test/epe"]
    assert metrics["export"]["onnx"] <= 1e-4
    for name in ("model.onnx", "model.pt2", "model.torchscript.pt", "README.md", "io.json"):
        assert (run / "export" / name).exists(), name
    # Rebuilt from the config train() saved in the run: four blocks of table1_row8, not the default icstn3.
    assert (run / "config.yaml").exists()
    net, checkpoint = load_network(run)
    assert len(net.blocks) == 4 and checkpoint.suffix == ".ckpt"
    inputs = example_inputs(net, batch=3)
    with torch.no_grad():
        eager = net(*inputs).numpy()
    onnx_out = run_onnx(onnx_session(run / "export" / "model.onnx"), *inputs)
    assert abs(onnx_out - eager).max() <= 1e-4
    program = torch.export.load(str(run / "export" / "model.pt2")).module()
    assert torch.allclose(program(*inputs), torch.from_numpy(eager), atol=1e-5)

def test_resume_continues_the_global_step(tmp_path, tiny_data):
    first = train(make_cfg(tmp_path / "a", tiny_data, "model=table1_row8", *short("export=false", "test=false")))
    last = Path(first["run_dir"]) / "checkpoints" / "last.ckpt"
    assert first["global_step"] == 2
    resumed = train(make_cfg(tmp_path / "b", tiny_data, "model=table1_row8", f"ckpt_path={last}",
                             *short("trainer.max_epochs=2", "export=false", "test=false")))
    assert resumed["global_step"] == 4 and resumed["epochs"] == 2


def test_missing_and_corrupt_checkpoints_are_named(tmp_path, tiny_data):
    with pytest.raises(RunError, match="nothing.ckpt"):
        train(make_cfg(tmp_path, tiny_data, f"ckpt_path={tmp_path / 'nothing.ckpt'}", *short()))
    corrupt = tmp_path / "corrupt.ckpt"
    corrupt.write_bytes(b"not a checkpoint")
    with pytest.raises(RunError, match="corrupt.ckpt"):
        train(make_cfg(tmp_path, tiny_data, f"ckpt_path={corrupt}", *short()))
    with pytest.raises(RunError, match="not a training run folder"):
        load_network(tmp_path)


def test_nan_loss_stops_and_keeps_the_last_good_checkpoint(tmp_path, tiny_data):
    first = train(make_cfg(tmp_path / "a", tiny_data, "model=table1_row8", *short("export=false", "test=false")))
    last = Path(first["run_dir"]) / "checkpoints" / "last.ckpt"
    before = last.read_bytes()
    cfg = make_cfg(tmp_path / "a", tiny_data, "model=table1_row8", "loss.epsilon=nan", f"ckpt_path={last}",
                   *short("trainer.max_epochs=2", "export=false", "test=false"))
    with pytest.raises(NonFiniteLossError, match="training loss is nan"):
        train(cfg)
    assert last.read_bytes() == before


def test_image_size_mismatch_fails_before_any_work(tmp_path):
    cfg = make_cfg(tmp_path, tmp_path / "never_generated", "model.image_size=[112,160]", *short())
    with pytest.raises(ConfigError, match="images of 224x320 but model 'icstn3' is built for 112x160"):
        train(cfg)
    assert not (tmp_path / "never_generated").exists()


def test_loss_that_does_not_fit_the_model_fails_early(tmp_path):
    cfg = make_cfg(tmp_path, tmp_path / "never", "model=table4_row1", "loss=photometric", *short())
    with pytest.raises(ConfigError, match="loss=photometric trains the network output 't'.*outputs \\['tilt'\\]"):
        train(cfg)


def test_missing_real_data_names_the_path(tmp_path):
    cfg = make_cfg(tmp_path, tmp_path / "no_such_data", "data=native", *short())
    with pytest.raises(FileNotFoundError, match="no_such_data/train"):
        train(cfg)


def test_unknown_config_name_is_refused():
    with pytest.raises(Exception, match="resnet50"):
        compose("train", ["model=resnet50"])


def test_quickstart_loss_decreases(tmp_path, tiny_data):
    cfg = make_cfg(tmp_path, tiny_data, "experiment=quickstart", f"data.root={tiny_data}",
                   "trainer.max_epochs=10", "trainer.limit_val_batches=1", "trainer.log_every_n_steps=1",
                   "data.batch_size=4", "test=false", "export=false", "figure_every_n_epochs=2",
                   "optimizer.warmup_pairs=64",  # the recipe's ramp is sized for its 1,024 pairs; these are 24
                   "data.generate_overrides=null")  # the shared tiny set has the preset's render counts
    train(cfg)
    with open(next((tmp_path / "run" / "csv").glob("version_*/metrics.csv"))) as f:
        losses = [float(row["train/loss"]) for row in csv.DictReader(f) if row.get("train/loss")]
    assert len(losses) >= 20
    assert sum(losses[-6:]) / 6 < 0.8 * sum(losses[:6]) / 6
    assert (tmp_path / "run" / "figures" / "epoch_0000.png").exists()

def test_stop_at_target_ends_training_at_the_first_validation_that_reaches_it(tmp_path, tiny_data):
    settings = ["model=table1_row8", "callbacks=[no_progress,stop_at_target]", "trainer.max_epochs=3",
                "trainer.limit_train_batches=2", "trainer.limit_val_batches=1", "trainer.limit_test_batches=1",
                "export=false"]
    reached = train(make_cfg(tmp_path / "a", tiny_data, *settings, "callbacks.stop_at_target.stopping_threshold=10"))
    assert reached["global_step"] == 2  # every val/epe is below 10: stopped after the first epoch, not 3
    assert "test/epe" in reached["metrics"]  # the best checkpoint (with the callback's state) is tested as usual
    never = train(make_cfg(tmp_path / "b", tiny_data, *settings, "test=false",
                           "callbacks.stop_at_target.stopping_threshold=0"))
    assert never["global_step"] == 6  # not reached: every epoch runs
    assert compose("train", ["experiment=cpu_fast"]).callbacks.stop_at_target.stopping_threshold == 0.0177


def test_stop_at_target_without_a_threshold_fails_before_any_work(tmp_path, tiny_data):
    cfg = make_cfg(tmp_path, tiny_data, "model=table1_row8", "callbacks=[no_progress,stop_at_target]", *short())
    with pytest.raises(Exception, match="stopping_threshold"):
        train(cfg)
    assert not (Path(cfg.paths.output_dir) / "config.yaml").exists()


def test_bf16_autocast_trains(tmp_path, tiny_data):
    cfg = make_cfg(tmp_path, tiny_data, "model=pyramid4", "trainer.precision=bf16-mixed", "debug=fdr")
    result = train(cfg)
    assert torch.isfinite(torch.tensor(result["metrics"]["train/loss"]))


def test_posenet_planar_folders_train(tmp_path, planar_fixture_root):
    root = tmp_path / "planar"
    root.mkdir()
    for split in ("train", "val", "test"):
        (root / split).symlink_to(planar_fixture_root / "train", target_is_directory=True)
    cfg = make_cfg(tmp_path, root, "data=planar", "model=table1_row8", "loss=photometric", "debug=fdr")
    result = train(cfg)
    assert result["global_step"] == 1 and result["metrics"]["val/epe"] > 0


def test_a_folder_that_holds_a_run_is_not_trained_into_again(tmp_path, tiny_data):
    first = train(make_cfg(tmp_path, tiny_data, "model=table1_row8", *short("export=false", "test=false")))
    run = Path(first["run_dir"])
    config_before = (run / "config.yaml").read_text()
    machine_before = json.loads((run / "machine.json").read_text())
    checkpoints_before = sorted(p.name for p in (run / "checkpoints").iterdir())
    with pytest.raises(ConfigError, match="already holds a run.*ckpt_path=<RUN_DIR>/checkpoints/last.ckpt"):
        train(make_cfg(tmp_path, tiny_data, "model=table2_row6", *short("export=false", "test=false")))
    assert (run / "config.yaml").read_text() == config_before  # nothing of the first run was touched
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == checkpoints_before
    # Resuming the run from its own checkpoint is what the folder is for.
    resumed = train(make_cfg(tmp_path, tiny_data, "model=table1_row8", f"ckpt_path={run / 'checkpoints' / 'last.ckpt'}",
                             *short("trainer.max_epochs=2", "export=false", "test=false")))
    assert resumed["global_step"] == 4
    machines = json.loads((run / "machine.json").read_text())  # one entry per start; the refused one added none
    assert len(machine_before) == 1 and len(machines) == 2 and machines[0] == machine_before[0]

def test_resuming_from_another_models_checkpoint_names_both_models(tmp_path, tiny_data):
    first = Path(train(make_cfg(tmp_path / "first", tiny_data, "model=table1_row8",
                                *short("export=false", "test=false")))["run_dir"])
    checkpoint = first / "checkpoints" / "last.ckpt"
    other = tmp_path / "other"
    with pytest.raises(RunError, match=r"was made by model 'table1_row8', not by model 'table1_row1': \d+ weight"):
        train(make_cfg(other, tiny_data, "model=table1_row1", "debug=fdr", f"ckpt_path={checkpoint}"))
    assert not (other / "run" / "checkpoints").exists()

def test_an_uncertainty_head_is_fitted_on_a_trained_run_without_changing_it(tmp_path, tiny_data):
    """init_from loads a run's weights into a model with a head (the head keeps its initial values), train_only
    trains the head alone: every other weight, and so every translation, stays the trained run's."""
    first = make_cfg(tmp_path / "a", tiny_data, *short("model=table1_row8", "test=false", "export=false"))
    train(first)
    trained, _ = load_network(tmp_path / "a" / "run")
    cfg = make_cfg(tmp_path / "b", tiny_data, *short("model=table1_row8", "model.uncertainty=gaussian",
                                                     "loss=supervised_nll", f"init_from={tmp_path / 'a' / 'run'}",
                                                     "train_only=[scale_head]", "test=false", "export=false"))
    train(cfg)
    fitted, _ = load_network(tmp_path / "b" / "run")
    for name, value in trained.state_dict().items():
        torch.testing.assert_close(fitted.state_dict()[name], value, rtol=0, atol=0, msg=name)
    assert fitted.scale_head.fc.weight.abs().sum() > 0  # the head moved from its zero start
    with pytest.raises(ConfigError, match=r"train_only=\['head'\] names no parameter"):
        train(make_cfg(tmp_path / "c", tiny_data, *short("model=table1_row8", "train_only=[head]")))
    with pytest.raises(ConfigError, match="does not fit this model: size mismatch"):
        train(make_cfg(tmp_path / "d", tiny_data, *short("model=table1_row1", f"init_from={tmp_path / 'a' / 'run'}")))
    with pytest.raises(ConfigError, match=r"1 weight\(s\)|2 weight\(s\) missing outside train_only=\[\]"):
        train(make_cfg(tmp_path / "e", tiny_data, *short("model=table1_row8", "model.uncertainty=gaussian",
                                                          f"init_from={tmp_path / 'a' / 'run'}")))


def test_space_to_depth_setting_chooses_the_first_layers_training_pass(tmp_path, tiny_data, monkeypatch):
    """``space_to_depth: false`` trains the strided first layers as plain convolutions (faster on AVX-512 CPUs);
    true (the default) through space-to-depth. A value that is not a boolean fails before the run folder is written."""
    from posenet_lab.models import layers

    calls = []
    original = layers.space_to_depth_conv2d
    monkeypatch.setattr(layers, "space_to_depth_conv2d", lambda *args: calls.append(1) or original(*args))
    train(make_cfg(tmp_path / "on", tiny_data, "model=table1_row6", "debug=fdr"))
    assert calls  # table1_row6's blocks start with a 7x7 stride-4 convolution of 2 channels
    calls.clear()
    train(make_cfg(tmp_path / "off", tiny_data, "model=table1_row6", "debug=fdr", "space_to_depth=false"))
    assert not calls
    assert layers._space_to_depth["enabled"]  # the setting holds for the run only
    cfg = make_cfg(tmp_path / "bad", tiny_data, "model=table1_row6", "debug=fdr", "space_to_depth=maybe")
    with pytest.raises(ConfigError, match="space_to_depth='maybe' must be true or false"):
        train(cfg)
    assert not (Path(cfg.paths.output_dir) / "config.yaml").exists()


def test_compile_setting_trains_the_network_and_loss_through_torch_compile(tmp_path, tiny_data):
    """``compile.enabled: true`` runs the training step's cascade and loss as graphs captured by torch.compile (here
    with a backend that records them and runs them as captured): the step's loss and the network it leaves are those
    of the eager run. Bad values fail before the run folder is written, naming the setting."""
    backend = recording_backend()
    overrides = ["model=table1_row6", "debug=fdr", "test=false", "export=false"]
    eager = train(make_cfg(tmp_path / "eager", tiny_data, *overrides))
    RECORDED_GRAPHS.clear()
    compiled = train(make_cfg(tmp_path / "compiled", tiny_data, *overrides, "compile.enabled=true",
                              f"compile.backend={backend}"))
    assert any("grid_sample" in code for code in RECORDED_GRAPHS)  # the cascade's warps were captured
    assert any("hypot" in code for code in RECORDED_GRAPHS)  # and the photometric loss's Charbonnier
    assert compiled["metrics"]["train/loss"] == eager["metrics"]["train/loss"]
    assert compiled["metrics"]["val/epe"] == pytest.approx(eager["metrics"]["val/epe"], rel=1e-5)

    for setting, message in [("compile.enabled=maybe", "compile.enabled='maybe' must be true or false"),
                             ("compile.enabled=true compile.backend=nope",
                              "compile.backend='nope' is not a torch.compile backend"),
                             ("compile.mode=fast", "compile.mode='fast' must be null or one of"),
                             ("compile.enabled=true compile.mode=reduce-overhead compile.backend=eager",
                              "is a mode of the inductor backend"),
                             ("compile=true", "compile is a group of settings, e.g. compile.enabled=true")]:
        cfg = make_cfg(tmp_path / "bad", tiny_data, *overrides, *setting.split())
        with pytest.raises(ConfigError, match=message):
            train(cfg)
        assert not (Path(cfg.paths.output_dir) / "config.yaml").exists()


def test_channels_last_setting_trains_the_network_in_channels_last_memory_format(tmp_path, tiny_data):
    """``channels_last: true`` (what gpu_paper's recipe sets) trains the convolutions' weights, and so their
    activations, in channels-last layout; the default keeps them contiguous. Not a boolean: it fails before the run
    folder is written."""
    from posenet_lab.runs import load_checkpoint, network_state

    overrides = ["model=table1_row6", "trainer.max_epochs=1", "trainer.limit_train_batches=1",
                 "trainer.limit_val_batches=1", "test=false", "export=false"]

    def conv_weights(run: dict) -> list[torch.Tensor]:
        return [w for w in network_state(load_checkpoint(run["best_checkpoint"])).values() if w.dim() == 4]

    channels_last = conv_weights(train(make_cfg(tmp_path / "cl", tiny_data, *overrides, "channels_last=true")))
    plain = conv_weights(train(make_cfg(tmp_path / "plain", tiny_data, *overrides)))
    assert channels_last and all(w.is_contiguous(memory_format=torch.channels_last) for w in channels_last)
    assert not all(w.is_contiguous(memory_format=torch.channels_last) for w in plain)
    assert compose("train", ["experiment=gpu_paper/table2_row6"]).channels_last is True
    cfg = make_cfg(tmp_path / "bad", tiny_data, *overrides, "channels_last=sometimes")
    with pytest.raises(ConfigError, match="channels_last='sometimes' must be true or false"):
        train(cfg)
    assert not (Path(cfg.paths.output_dir) / "config.yaml").exists()


def test_the_best_validation_is_reported_beside_the_last_and_is_the_sweep_objective(tmp_path, tiny_data):
    from posenet_lab.train import objective, optimized_metric

    cfg = make_cfg(tmp_path, tiny_data, "model=table1_row8", "loss=supervised", "trainer.max_epochs=3",
                   "trainer.limit_train_batches=2", "trainer.limit_val_batches=1", "test=false", "export=false",
                   "optimizer.lr=0.05")  # a rate that makes validation move between epochs
    result = train(cfg)
    metrics = json.loads((Path(result["run_dir"]) / "metrics.json").read_text())["metrics"]
    best = torch.load(result["best_checkpoint"], weights_only=False)
    scores = [state["best_model_score"] for name, state in best["callbacks"].items()
              if "ModelCheckpoint" in name and state.get("best_model_score") is not None]
    assert metrics["val/epe_best"] == pytest.approx(float(scores[0]))  # the tested and exported network's
    assert metrics["val/epe_best"] <= metrics["val/epe"]  # the last validation's, kept beside it
    assert objective(metrics, optimized_metric(cfg)) == metrics["val/epe_best"]
    assert objective(metrics, "test/epe") is None  # not logged (test=false): no objective, and no error
    with pytest.raises(ConfigError, match="optimized_metric=3 must name a logged metric"):
        optimized_metric(OmegaConf.create({"optimized_metric": 3}))
